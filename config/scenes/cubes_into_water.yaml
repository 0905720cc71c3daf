# The paper's Figure 7 idea: 16 wooden cubes (2.4 cm, density 600) dropped from 4 cm
# above a pool of 6 cm of water. Contacts between cubes and with the tank are rapier's.
name: cubes_into_water
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.2, 0.2, 0.2]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.2, 0.2, 0.06]
solver:
  particle_radius_m: 0.003
  speed_of_sound_m_s: 15.0           # the cubes hit at about 1 m/s
  viscosity_alpha: 0.05
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.5
seed: 1
bodies:
  - { name: cube_00, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.04, 0.04, 0.1], rpy_rad: [0.0, 0.0, 0.0] }
  - { name: cube_01, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.04, 0.08, 0.11], rpy_rad: [0.1, 0.07, 0.0] }
  - { name: cube_02, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.04, 0.12, 0.12000000000000001], rpy_rad: [0.2, 0.14, 0.0] }
  - { name: cube_03, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.04, 0.16, 0.1], rpy_rad: [0.30000000000000004, 0.21000000000000002, 0.0] }
  - { name: cube_04, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.08, 0.04, 0.11], rpy_rad: [0.0, 0.28, 0.0] }
  - { name: cube_05, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.08, 0.08, 0.12000000000000001], rpy_rad: [0.1, 0.0, 0.0] }
  - { name: cube_06, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.08, 0.12, 0.1], rpy_rad: [0.2, 0.07, 0.0] }
  - { name: cube_07, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.08, 0.16, 0.11], rpy_rad: [0.30000000000000004, 0.14, 0.0] }
  - { name: cube_08, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.12, 0.04, 0.12000000000000001], rpy_rad: [0.0, 0.21000000000000002, 0.0] }
  - { name: cube_09, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.12, 0.08, 0.1], rpy_rad: [0.1, 0.28, 0.0] }
  - { name: cube_10, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.12, 0.12, 0.11], rpy_rad: [0.2, 0.0, 0.0] }
  - { name: cube_11, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.12, 0.16, 0.12000000000000001], rpy_rad: [0.30000000000000004, 0.07, 0.0] }
  - { name: cube_12, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.16, 0.04, 0.1], rpy_rad: [0.0, 0.14, 0.0] }
  - { name: cube_13, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.16, 0.08, 0.11], rpy_rad: [0.1, 0.21000000000000002, 0.0] }
  - { name: cube_14, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.16, 0.12, 0.12000000000000001], rpy_rad: [0.2, 0.28, 0.0] }
  - { name: cube_15, shape: { type: box, size_m: [0.024, 0.024, 0.024] }, density_kg_m3: 600.0, position_m: [0.16, 0.16, 0.1], rpy_rad: [0.30000000000000004, 0.0, 0.0] }
probes:
  - { name: cube_00, kind: body_state, body: cube_00, rate_hz: 100 }
  - { name: cube_15, kind: body_state, body: cube_15, rate_hz: 100 }
  - { name: stats, kind: fluid_stats, rate_hz: 50 }
