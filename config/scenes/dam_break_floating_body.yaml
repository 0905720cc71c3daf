# A dam break that carries a floating body: a 0.4 m x 0.5 m x 0.3 m column in a
# 1.2 m x 0.5 m x 0.6 m tank, and a 10 cm box of density 500 resting on the dry floor
# downstream, which the surge lifts, floats and throws against the far wall. 3,840
# fluid particles 2.5 cm wide; used by `fluidrig bench stepping`.
name: dam_break_floating_body
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [1.2, 0.5, 0.6]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.4, 0.5, 0.3]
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
duration_s: 0.8
seed: 1
bodies:
  - name: box
    shape: { type: box, size_m: [0.1, 0.1, 0.1] }
    density_kg_m3: 500.0
    position_m: [0.75, 0.25, 0.051]
    dynamic: true
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 200
  - name: height_upstream
    kind: water_height
    xy_m: [0.2, 0.25]
    rate_hz: 200
  - name: height_downstream
    kind: water_height
    xy_m: [1.0, 0.1]
    rate_hz: 200
  - name: box
    kind: body_state
    body: box
    rate_hz: 200
  - name: stats
    kind: fluid_stats
    rate_hz: 50
