# Koshizuka & Oka (1996) dam break in 3D: column L = 0.146 m wide, 2L high, L/4 deep,
# tank 4L long. Fine variant for benchmarks (L/40 spacing: 32,000 fluid particles);
# `fluidrig bench speed` rescales its particle radius to reach 20k..1M particles.
name: dam_break_koshizuka_oka_fine
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.584, 0.0365, 0.438]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.146, 0.0365, 0.292]
solver:
  particle_radius_m: 0.001825           # spacing L/40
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
duration_s: 0.28
seed: 1
probes:
  - name: front
    kind: surge_front
    axis: x
    min_neighbours: 4
    rate_hz: 1000
  - name: stats
    kind: fluid_stats
    rate_hz: 200
