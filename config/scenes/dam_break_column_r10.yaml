# Time to solution at about 100,000 particles: a water column 0.6 m long and 0.6 m
# high across a 2.22 m wide tank 2.4 m long, particles of radius 0.01 m (99,900 of
# them), released at t = 0 (issue 19's time-to-solution scene). A benchmark, not a
# test: 30-240 s of wall time per simulated second on 2 cores depending on the solver,
# its settings and the machine's speed that day (README, "Solvers"). For WCSPH, set
# `method: wcsph` and `dt_max_s: 1.0e-3`
name: dam_break_column_r10
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [2.4, 2.22, 0.9]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.6, 2.22, 0.6]
solver:
  method: dfsph
  particle_radius_m: 0.01
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.02
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 2.0e-3                  # about 0.03 h / sqrt(g h): the column's first steps
duration_s: 0.5
seed: 1
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 100
  - name: stats
    kind: fluid_stats
    rate_hz: 100
