# A dam break against a flap gate on a hinge (urdf/flap_gate.urdf): the post is pinned
# to the tank, the flap swings about y, and its joint limits (-0.5 .. 0.05 rad) hold.
name: flap_gate
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.4, 0.1, 0.25]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.1, 0.1, 0.15]
solver:
  particle_radius_m: 0.0025
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.05
  boundary_friction: 0.5
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 0.4
seed: 1
bodies:
  - name: gate
    urdf: ../../urdf/flap_gate.urdf
    fixed_root: true
    position_m: [0.25, 0.05, 0.0]
probes:
  - { name: flap, kind: body_state, body: gate/flap, rate_hz: 200 }
  - { name: front, kind: surge_front, axis: x, rate_hz: 200 }
  - { name: stats, kind: fluid_stats, rate_hz: 50 }
