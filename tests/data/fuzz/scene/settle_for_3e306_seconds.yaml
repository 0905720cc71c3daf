# Found by `fluidrig bench fuzz` (issue 22): a settling run of 3.6e306 s was accepted and
# never ended (`check` passed it; `simulate` and the node would have hung building it).
# It must be refused naming settle.duration_s.
name: fuzz
container: { size_m: [0.18, 0.21, 0.24] }
fluid_blocks: [{ min_m: [0.009, 0.014, 0.016], max_m: [0.083, 0.062, 0.096] }]
solver: { particle_radius_m: 0.0144, method: wcsph }
time_stepping: { mode: constant, dt_s: 0.00023 }
duration_s: 0.09
settle: { duration_s: 3.595386269724631e306, damping_time_s: 0.0147 }
