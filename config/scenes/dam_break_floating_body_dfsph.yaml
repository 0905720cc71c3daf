# The node's default scene: the dam break of dam_break_floating_body.yaml (a 0.4 m x
# 0.5 m x 0.3 m column in a 1.2 m x 0.5 m x 0.6 m tank; a 10 cm box of density 500 on
# the dry floor downstream, which the surge lifts, floats and throws against the far
# wall) solved by DFSPH with particles 3.3 cm wide (1,232 fluid particles, three across
# the box), steps of up to 5 ms: 2.5x faster than real time on 2 cores (README, "Solvers").
name: dam_break_floating_body_dfsph
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [1.2, 0.5, 0.6]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.4, 0.5, 0.3]
solver:
  method: dfsph
  particle_radius_m: 0.016667
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto          # under DFSPH it only scales the artificial viscosity
  viscosity_alpha: 0.02
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl                  # DFSPH: the velocity condition, 0.2 h
  dt_min_s: 1.0e-7
  dt_max_s: 5.0e-3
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
  - name: box
    kind: body_state
    body: box
    rate_hz: 200
  - name: stats
    kind: fluid_stats
    rate_hz: 50
