# The paper's Figure 8 idea: a dam break hits a heavy sculpture described by a URDF
# with a mesh (urdf/sculpture.urdf: a granite torus on a plinth, 16.6 kg). At this size
# the 40 kg of water pushes it about 7 mm along the floor; it does not topple.
name: dam_break_sculpture
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [1.0, 0.3, 0.6]
  open_top: false                    # a lid keeps the splash off the impact in the tank
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.3, 0.3, 0.45]
solver:
  particle_radius_m: 0.00625
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.05
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.6                      # the surge reaches the sculpture at about 0.25 s
seed: 1
package_paths: [../../urdf]
bodies:
  - name: sculpture
    urdf: ../../urdf/sculpture.urdf
    position_m: [0.7, 0.15, 0.0]
    rpy_rad: [0.0, 0.0, 1.5707963]     # the torus faces the flow
probes:
  - { name: sculpture, kind: body_state, body: sculpture, rate_hz: 100 }
  - { name: front, kind: surge_front, axis: x, rate_hz: 100 }
  - { name: stats, kind: fluid_stats, rate_hz: 20 }
