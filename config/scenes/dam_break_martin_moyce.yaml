# Martin & Moyce (1952), n^2 = 2: a column of width a = 2.25 in (0.05715 m) and height
# 2a collapses along x. Known answer: the surge front Z = x/a against T = t sqrt(2 g / a),
# in ../shared/data/dam_break/martin_moyce_1952_n2_2_a2.25in.csv. Quasi-2D: a slab six
# particles deep between frictionless side walls. Small variant for tests (4,800 fluid
# particles, a/20 spacing); dam_break_martin_moyce_fine.yaml has a/40.
name: dam_break_martin_moyce
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.3429, 0.017145, 0.17145]   # 6a long, 6 spacings deep, 3a high
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.05715, 0.017145, 0.1143]
solver:
  particle_radius_m: 0.00142875           # spacing a/20
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.02
  boundary_friction: 0.5            # wall viscosity (Akinci's sigma): the floor is no-slip in the experiment
time_stepping:
  mode: global_cfl
  lambda_v: 0.1
  lambda_f: 0.05
  lambda_c: 0.2
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.175                          # T = 3.24
seed: 1
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 1000
  - name: height_at_a
    kind: water_height
    xy_m: [0.05715, 0.0085725]
    rate_hz: 1000
  - name: stats
    kind: fluid_stats
    rate_hz: 200
