# Found by `fluidrig bench fuzz` (issue 22): 100,000 relaxation iterations of the
# boundary samples were accepted and took minutes (a hang to the node); at most 1000.
name: fuzz
gravity_m_s2:
- 0.0
- 0.0
- -11.598519463129342
container:
  size_m:
  - 0.2855139125138521
  - 0.1263120085000992
  - 0.25573229175060985
  open_top: true
fluid_blocks:
- min_m:
  - 0.013109943413076884
  - 0.009130079671478624
  - 0.01675059996300325
  max_m:
  - 0.09713163023508967
  - 0.06269268054386325
  - 0.09038973148404778
  velocity_m_s:
  - 0.6143567267805338
  - 0.10242862187325955
  - 0.07017336152493954
solver:
  particle_radius_m: 0.01305379154533148
  method: dfsph
  dfsph:
    max_density_error: 0.0005683152239769698
    max_divergence_error: 0.0011847627602517606
    warm_start: 0.6676872905343771
    max_iterations: 7
  rest_density_kg_m3: 856.3592776656151
  viscosity_alpha: 0.01435161517560482
  boundary_friction: 0.7284143883734941
time_stepping:
  mode: global_cfl
  dt_min_s: 8.847649753093719e-8
  dt_max_s: 0.0029120270028710365
  lambda_f: 0.3325652411207557
duration_s: 0.08152275152504444
seed: 1034542657757
settle:
  duration_s: 0.01722027176618576
  damping_time_s: 0.012824624866247176
boundary_sampling:
  radius_factor: 1.106946592591703
  e: 1.3234412498772143
  f: 1.014182624965906
  k: 30
  iterations: 100000
  relaxation: density_gradient
bodies:
- name: b01
  urdf: ../../urdf/flap_gate.urdf
  position_m:
  - 0.12660284988582135
  - 0.039187487028539185
  - 0.10839157514274121
  dynamic: false
- name: b13
  urdf: ../../urdf/flap_gate.urdf
  position_m:
  - 0.12857163228094579
  - 0.059941127635538584
  - 0.10234806537628174
  dynamic: true
probes:
- kind: surge_front
  rate_hz: 108.97881850600241
  axis: x
  min_neighbours: 6
- kind: surge_front
  rate_hz: 99.65235315263271
  axis: x
  min_neighbours: 10
