//! The JSON report of an offline run. Everything outside `timing` depends only on the
//! scene, its seed and the code, so two runs give identical reports apart from it.

use crate::probes::ProbeSeries;
use crate::sim::{Phase, Simulation};
use fluidrig_sph::wcsph::Density;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub scene: String,
    pub particles: Counts,
    pub(crate) solver: SolverSummary,
    pub steps: u64,
    /// Steps of the damped run before t = 0 (`settle` in the scene).
    pub(crate) settle_steps: u64,
    pub simulated_s: f64,
    pub dt_s: DtSummary,
    /// How many steps each condition set (`constant`, `velocity`, `force`, `acoustic`,
    /// `dt_max`, `dt_min`).
    pub(crate) dt_limits: BTreeMap<String, u64>,
    /// `constant`, `global_cfl` or `individual`.
    pub(crate) time_stepping: String,
    /// Mean fraction of fluid particles active per step (1 unless individual).
    pub(crate) active_fraction: f64,
    /// Steps an adaptive mode halved to keep a particle under the speed and CFL bounds.
    pub(crate) dt_reductions: u64,
    /// Work skipped for bodies away from the fluid: body-steps whose boundary particles
    /// were neither moved nor re-sorted, and those particles' moves (absent without
    /// bodies).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) skipped_body_updates: Option<BTreeMap<String, u64>>,
    /// DFSPH's pressure solves (absent under WCSPH).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pressure_solves: Option<SolveSummary>,
    /// FNV-1a of the final particle ids, positions and velocities, as hex.
    pub(crate) state_hash: String,
    pub(crate) probes: Vec<ProbeSeries>,
    pub timing: Timing,
}

#[derive(Debug, Clone, Serialize)]
pub struct Counts {
    pub(crate) fluid_initial: usize,
    pub fluid: usize,
    pub boundary: usize,
    pub escaped: u64,
}

/// Iterations and final errors of DFSPH's two solves over the run's steps; errors are
/// fractions of the rest density (the density solve's mean predicted compression, the
/// divergence-free solve's mean compression rate times dt).
#[derive(Debug, Clone, Serialize)]
pub struct SolveSummary {
    pub density_iterations_mean: f64,
    pub density_iterations_max: u32,
    pub divergence_iterations_mean: f64,
    pub divergence_iterations_max: u32,
    pub density_error_mean: f64,
    pub divergence_error_mean: f64,
    /// Steps where a solve stopped at `max_iterations` short of its tolerance.
    pub unconverged_steps: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_unconverged: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    /// `wcsph` or `dfsph`.
    pub(crate) method: &'static str,
    /// WCSPH's densities: `summation` or `continuity`.
    pub(crate) density: &'static str,
    /// delta of the density diffusion, under continuity density.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) density_diffusion: Option<f64>,
    pub(crate) particle_radius_m: f64,
    pub(crate) support_radius_m: f64,
    pub(crate) particle_mass_kg: f64,
    pub(crate) speed_of_sound_m_s: f64,
    pub(crate) stiffness_pa: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct DtSummary {
    pub min: f64,
    pub(crate) mean: f64,
    pub max: f64,
}

/// Wall-clock figures: these differ between runs.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub(crate) threads: usize,
    pub wall_s: f64,
    /// Wall seconds per phase.
    pub(crate) phases_s: BTreeMap<String, f64>,
    /// Microseconds per fluid-particle step over the stepping phases.
    pub us_per_particle_step: f64,
}

impl Report {
    /// The report of `sim` after a run that took `wall_s`.
    pub fn new(sim: &Simulation, wall_s: f64, threads: usize) -> Report {
        let w = &sim.world;
        let st = &sim.dt_stats;
        let steps = sim.steps.max(1) as f64;
        let phases_s: BTreeMap<String, f64> =
            Phase::ALL.iter().map(|p| (p.name().to_string(), sim.phase_times.0[*p as usize])).collect();
        let stepping: f64 =
            Phase::ALL.iter().filter(|p| **p != Phase::Probes).map(|p| sim.phase_times.0[*p as usize]).sum();
        let particles = ((sim.fluid_initial + w.fluid.len()) as f64 / 2.0).max(1.0);
        Report {
            scene: sim.scene.name.clone(),
            particles: Counts {
                fluid_initial: sim.fluid_initial,
                fluid: w.fluid.len(),
                boundary: w.boundary.len(),
                escaped: w.escaped,
            },
            solver: SolverSummary {
                method: sim.scene.solver.method.name(),
                density: match w.params.density {
                    Density::Summation => "summation",
                    Density::Continuity { .. } => "continuity",
                },
                density_diffusion: match w.params.density {
                    Density::Summation => None,
                    Density::Continuity { delta } => Some(delta as f64),
                },
                particle_radius_m: sim.scene.solver.particle_radius,
                support_radius_m: w.params.h as f64,
                particle_mass_kg: w.params.mass as f64,
                speed_of_sound_m_s: w.params.sound_speed as f64,
                stiffness_pa: w.params.stiffness() as f64,
            },
            steps: sim.steps,
            settle_steps: sim.settle_steps,
            simulated_s: sim.t,
            dt_s: DtSummary { min: if sim.steps > 0 { st.min } else { 0.0 }, mean: st.sum / steps, max: st.max },
            dt_limits: st.limits.iter().map(|(l, n)| (l.name().to_string(), *n)).collect(),
            time_stepping: sim.stepper.mode().to_string(),
            active_fraction: sim.active_fraction(),
            dt_reductions: st.reductions,
            skipped_body_updates: sim.coupling.as_ref().map(|c| {
                let (body_steps, particles) = c.skipped();
                BTreeMap::from([("body_steps".to_string(), body_steps), ("particle_moves".to_string(), particles)])
            }),
            pressure_solves: sim.world.dfsph.is_some().then(|| {
                let s = &sim.solve_stats;
                let n = s.steps.max(1) as f64;
                SolveSummary {
                    density_iterations_mean: s.density_iterations as f64 / n,
                    density_iterations_max: s.density_max,
                    divergence_iterations_mean: s.divergence_iterations as f64 / n,
                    divergence_iterations_max: s.divergence_max,
                    density_error_mean: s.density_error_sum / n,
                    divergence_error_mean: s.divergence_error_sum / n,
                    unconverged_steps: s.unconverged,
                    first_unconverged: s.first_unconverged.clone(),
                }
            }),
            state_hash: format!("{:016x}", sim.state_hash()),
            probes: sim.probes.series(),
            timing: Timing { threads, wall_s, phases_s, us_per_particle_step: stepping * 1e6 / (steps * particles) },
        }
    }
}
