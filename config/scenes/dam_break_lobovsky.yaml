# Lobovsky et al. (2014), "Experimental investigation of dynamic pressure loads during
# dam break", J. Fluids Struct. 48: the H = 300 mm case. A tank 1.61 m long, 0.15 m
# wide and 0.6 m high; a column 0.6 m long and 0.3 m high against the upstream wall,
# released at t = 0. Pressure sensors on the downstream wall's centre line, S1 at
# z = 3 mm and S3 at z = 30 mm; the experiment's percentile bands (about 100 repeats)
# are in ../shared/data/dam_break_pressure/, against T = t sqrt(g / H).
# 27,000 fluid particles 10 mm apart (H / 30). `fluidrig bench loads` runs it with
# each density option and solver and compares with the bands; tests/loads.rs runs it
# at r = 7.5 mm (8,000 particles).
name: dam_break_lobovsky
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [1.61, 0.15, 0.6]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.6, 0.15, 0.3]
solver:
  particle_radius_m: 0.005
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.02
  boundary_friction: 0.1            # the tank is glass: see README, "Loads"
time_stepping:
  mode: global_cfl
  lambda_v: 0.1
  lambda_f: 0.05
  lambda_c: 0.2
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 1.2241                  # T = 7
seed: 1
probes:
  - name: S1
    kind: pressure_sensor
    point_m: [1.61, 0.075, 0.003]
    diameter_m: 0.004               # see README, "Loads": narrower than the spacing here
    rate_hz: 1000
  - name: S3
    kind: pressure_sensor
    point_m: [1.61, 0.075, 0.03]
    diameter_m: 0.004
    rate_hz: 1000
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 500
  - name: stats
    kind: fluid_stats
    rate_hz: 100
