# A tank at rest: 0.1 m of water in a 0.1 x 0.05 m tank. Known answer: pressure at
# depth d is rho0 g d (980.7 Pa at the floor), density stays near rho0, nothing moves.
# Small variant for tests (4,000 fluid particles); hydrostatic_fine.yaml is 8x finer.
name: hydrostatic
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.1, 0.05, 0.15]
  origin_m: [0.0, 0.0, 0.0]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.1, 0.05, 0.1]
solver:
  particle_radius_m: 0.0025
  support_radius_factor: 4.0
  rest_density_kg_m3: 1000.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.1
  boundary_friction: 0.5            # wall viscosity (still water stays still without it too: README, "Boundary particles")
  boundary_adhesion: 0.0
time_stepping:
  mode: global_cfl
  lambda_v: 0.1
  lambda_f: 0.05
  lambda_c: 0.2
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.3
seed: 1
probes:
  - name: floor_load                # the floor's load per area under a 4 cm disc
    kind: wall_pressure
    point_m: [0.05, 0.025, 0.0]
    diameter_m: 0.04
    rate_hz: 50
  - name: floor_sensor              # a transducer's 4 mm face at the floor's centre
    kind: pressure_sensor
    point_m: [0.05, 0.025, 0.0]
    diameter_m: 0.004
    rate_hz: 50
  - name: corner_sensor             # one on a side wall, 7.5 mm above the floor
    kind: pressure_sensor
    point_m: [0.1, 0.025, 0.0075]
    diameter_m: 0.004
    rate_hz: 50
  - name: edge_sensor               # and 1.5 mm (0.3 spacings) above the floor: the corner
    kind: pressure_sensor
    point_m: [0.1, 0.025, 0.0015]
    diameter_m: 0.004
    rate_hz: 50
  - name: floor_pressure            # the particles' pressure extrapolated to the floor
    kind: pressure
    point_m: [0.05, 0.025, 0.0]
    rate_hz: 50
  - name: mid_depth_pressure
    kind: pressure
    point_m: [0.05, 0.025, 0.05]
    rate_hz: 50
  - name: water_height
    kind: water_height
    xy_m: [0.05, 0.025]
    rate_hz: 50
  - name: stats
    kind: fluid_stats
    rate_hz: 50
# The lattice start is not an SPH equilibrium: settle it, damped, before t = 0.
settle:
  duration_s: 0.6
  damping_time_s: 0.03
