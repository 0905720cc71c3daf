# A 6 cm box of density 500 released at the surface of 8 cm of water in a 15 cm tank.
# Known answer (Archimedes): it floats with half its height submerged. A box of density
# 1000 (change density_kg_m3) hovers where it is released.
name: floating_box
gravity_m_s2: [0.0, 0.0, -9.81]
container:
  size_m: [0.15, 0.15, 0.2]
  open_top: true
fluid_blocks:
  - min_m: [0.0, 0.0, 0.0]
    max_m: [0.15, 0.15, 0.078]
solver:
  particle_radius_m: 0.003
  support_radius_factor: 4.0
  speed_of_sound_m_s: auto
  viscosity_alpha: 0.1
  boundary_friction: 0.5            # wall viscosity, as in the hydrostatic tank
time_stepping:
  mode: global_cfl
  dt_min_s: 1.0e-7
  dt_max_s: 1.0e-3
duration_s: 1.5
seed: 1
settle:                             # the fluid settles with the box held above it
  duration_s: 0.4
  damping_time_s: 0.03
bodies:
  - name: box
    shape: { type: box, size_m: [0.06, 0.06, 0.06] }
    density_kg_m3: 500.0
    position_m: [0.075, 0.075, 0.108]
    dynamic: true
probes:
  - name: box
    kind: body_state
    body: box
    rate_hz: 100
  - name: stats
    kind: fluid_stats
    rate_hz: 20
