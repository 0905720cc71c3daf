# Koshizuka & Oka (1996): a column L = 0.146 m wide and 2L high in a tank 4L long.
# Known answer: the surge front Z/L against T = t sqrt(2 g / L), in
# ../shared/data/dam_break/koshizuka_oka_1996_experiment_front.csv. Quasi-2D slab six
# particles deep between frictionless side walls. Small variant for tests (4,800 fluid
# particles, L/20 spacing); dam_break_koshizuka_oka_fine.yaml is 3D at L/40.
name: dam_break_koshizuka_oka
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.584, 0.0438, 0.438]        # 4L long, 6 spacings deep, 3L high
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.146, 0.0438, 0.292]
solver:
  particle_radius_m: 0.00365            # spacing L/20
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
duration_s: 0.28                         # T = 3.25
seed: 1
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 1000
  - name: height_at_2L
    kind: water_height
    xy_m: [0.292, 0.0219]
    rate_hz: 500
  - name: stats
    kind: fluid_stats
    rate_hz: 200
