# The paper's breaking dam with obstacles (its Table 1: 12 m x 12 m x 8 m domain,
# 153,600 fluid particles 0.1 m wide, h = 0.2 m), scaled by 1/10 in length and run
# coarser so that `fluidrig bench stepping` compares its step modes in minutes here:
# a 1.2 m x 1.2 m x 0.8 m tank, a 0.4 m x 1.2 m x 0.3 m column of 9,216 particles
# 2.5 cm wide (h = 5 cm), and three fixed pillars in the surge's path.
name: dam_break_obstacles
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [1.2, 1.2, 0.8]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.4, 1.2, 0.3]
solver:
  particle_radius_m: 0.0125
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.02
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.6
seed: 1
bodies:
  - name: pillar_a
    shape: { type: box, size_m: [0.1, 0.1, 0.4] }
    density_kg_m3: 1000.0
    position_m: [0.7, 0.3, 0.2]
    dynamic: false
  - name: pillar_b
    shape: { type: box, size_m: [0.1, 0.1, 0.4] }
    density_kg_m3: 1000.0
    position_m: [0.7, 0.9, 0.2]
    dynamic: false
  - name: pillar_c
    shape: { type: cylinder, radius_m: 0.06, length_m: 0.4 }
    density_kg_m3: 1000.0
    position_m: [0.95, 0.6, 0.2]
    dynamic: false
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 200
  - name: height_upstream
    kind: water_height
    xy_m: [0.2, 0.6]
    rate_hz: 200
  - name: height_between
    kind: water_height
    xy_m: [0.7, 0.6]
    rate_hz: 200
  - name: height_behind
    kind: water_height
    xy_m: [1.1, 0.3]
    rate_hz: 200
  - name: stats
    kind: fluid_stats
    rate_hz: 50
