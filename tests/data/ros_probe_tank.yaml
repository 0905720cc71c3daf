# ros_test_tank with one probe of every kind, for tests/ros/probe_test.sh (issue 21: a
# probe topic's values are the report's series of the same run).
name: ros_probe_tank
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
duration_s: 1.0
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
probes:
  - { name: floor, kind: pressure, point_m: [0.07, 0.1, 0.11], rate_hz: 100 }
  - { name: floor_disc, kind: wall_pressure, point_m: [0.07, 0.1, 0.0], rate_hz: 100 }
  - { name: height, kind: water_height, xy_m: [0.07, 0.1], rate_hz: 100 }
  - { name: front, kind: surge_front, axis: x, rate_hz: 100 }
  - { name: box, kind: body_state, body: box, rate_hz: 50 }
  - { name: stats, kind: fluid_stats, rate_hz: 20 }
