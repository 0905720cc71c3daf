# The ROS node's test scene: small enough to step fast on 2 cores. A block of water
# released 10 cm above the floor of a 30 x 20 x 40 cm tank (it falls under gravity),
# a floating box beside it and a fixed pillar (for /tf_static). Constant steps, so
# that N manual steps advance the clock by exactly N dt.
name: ros_test_tank
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.3, 0.2, 0.4]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.1]
    max_m: [0.14, 0.2, 0.2]
solver:
  particle_radius_m: 0.01
  support_radius_factor: 4.0
  speed_of_sound_m_s: 20.0
  viscosity_alpha: 0.05
  boundary_friction: 0.5
time_stepping:
  mode: constant
  dt_s: 2.0e-4
duration_s: 10.0
seed: 1
bodies:
  - name: box
    shape: { type: box, size_m: [0.06, 0.06, 0.06] }
    density_kg_m3: 500.0
    position_m: [0.22, 0.1, 0.05]
    dynamic: true
  - name: pillar
    shape: { type: cylinder, radius_m: 0.02, length_m: 0.2 }
    density_kg_m3: 1000.0
    position_m: [0.27, 0.16, 0.1]
    dynamic: false
