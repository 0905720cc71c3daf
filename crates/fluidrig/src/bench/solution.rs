//! `fluidrig bench solution`: time to solution. A dam break (by default the 100k
//! column, `config/scenes/dam_break_column_r10.yaml`) under WCSPH and DFSPH settings,
//! in rounds whose order alternates (forward, then backward), so that each setting
//! meets the machine's spells as the others do: wall seconds per simulated second,
//! steps, pressure iterations, mean compression and the surge front, and each
//! setting's speed against WCSPH's in the same round.

use super::loads::LoadsOption;
use anyhow::Context;
use fluidrig_sim::probes::ProbeValues;
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::dfsph::DfsphParams;
use fluidrig_sph::time::{Cfl, Stepper};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// A solver setting of the benchmark (`--settings` names them in kebab case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolutionSetting {
    /// WCSPH with its default CFL numbers, the acoustic limit included: as shipped.
    Wcsph,
    /// WCSPH without the acoustic limit (the paper's CFL rule).
    WcsphNoAcoustic,
    /// DFSPH at its defaults (0.05 % mean density error), the scene's step bounds.
    Dfsph,
    /// DFSPH with Chebyshev's extrapolation at 0.9 and 8e-4 ([`LoadsOption::CHEBYSHEV`]):
    /// under 0.1 % mean compression.
    DfsphChebyshev,
    /// DFSPH at WCSPH's compression: Chebyshev at 0.9 and 0.14 % with one smoothing
    /// iteration ([`FLOW`]), steps of 0.3 h over the fastest speed (0.6 particle
    /// diameters) up to twice the scene's `dt_max_s`.
    DfsphFlow,
}

/// [`SolutionSetting::DfsphFlow`]'s solver settings.
pub const FLOW: DfsphParams =
    DfsphParams { chebyshev: 0.9, max_density_error: 1.4e-3, smoothing_iterations: 1, ..DfsphParams::DEFAULT };

/// [`SolutionSetting::DfsphFlow`]'s velocity condition (of h).
pub const FLOW_LAMBDA_V: f64 = 0.3;

impl SolutionSetting {
    pub const ALL: [SolutionSetting; 5] = [
        SolutionSetting::Wcsph,
        SolutionSetting::WcsphNoAcoustic,
        SolutionSetting::Dfsph,
        SolutionSetting::DfsphChebyshev,
        SolutionSetting::DfsphFlow,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SolutionSetting::Wcsph => "wcsph",
            SolutionSetting::WcsphNoAcoustic => "wcsph, no acoustic limit",
            SolutionSetting::Dfsph => LoadsOption::Dfsph.name(),
            SolutionSetting::DfsphChebyshev => LoadsOption::DfsphChebyshev.name(),
            SolutionSetting::DfsphFlow => "dfsph flow: chebyshev 0.9 at 1.4e-3, lambda_v 0.3, 2x dt_max",
        }
    }

    /// `scene` under this setting (its step bounds kept, except where the setting
    /// changes them).
    pub fn apply(self, scene: &Scene) -> Scene {
        let cfl = |s: &Scene| match s.time_stepping {
            Stepper::GlobalCfl(c) | Stepper::Individual(c) => Some(c),
            Stepper::Constant { .. } => None,
        };
        match self {
            SolutionSetting::Wcsph => scene.with_method(Method::Wcsph),
            SolutionSetting::WcsphNoAcoustic => {
                let mut s = scene.with_method(Method::Wcsph);
                if let Some(c) = cfl(&s) {
                    s.time_stepping = Stepper::GlobalCfl(Cfl { lambda_c: f64::INFINITY, ..c });
                }
                s
            }
            SolutionSetting::Dfsph => LoadsOption::Dfsph.apply(scene),
            SolutionSetting::DfsphChebyshev => LoadsOption::DfsphChebyshev.apply(scene),
            SolutionSetting::DfsphFlow => {
                let mut s = scene.with_method(Method::Dfsph(FLOW));
                if let Some(c) = cfl(&s) {
                    s.time_stepping = Stepper::GlobalCfl(Cfl { lambda_v: FLOW_LAMBDA_V, dt_max: 2.0 * c.dt_max, ..c });
                }
                s
            }
        }
    }
}

/// One run of one setting.
#[derive(Debug, Clone, Serialize)]
pub struct SolutionRow {
    pub setting: String,
    pub round: usize,
    pub fluid_particles: usize,
    pub simulated_s: f64,
    pub wall_s: f64,
    pub wall_s_per_simulated_s: f64,
    pub steps: u64,
    /// DFSPH: density and divergence-free iterations per step.
    pub density_iterations: Option<f64>,
    pub divergence_iterations: Option<f64>,
    /// Mean over the `fluid_stats` samples of the mean compression (fraction).
    pub mean_compression: f64,
    /// The `surge_front` probe's last value, m.
    pub front_m: f64,
    /// The same round's WCSPH wall time over this run's (where `wcsph` ran).
    pub speedup_vs_wcsph: Option<f64>,
}

/// Runs `scene` under `setting` for `duration` simulated seconds.
fn run(scene: &Scene, setting: SolutionSetting, round: usize, duration: f64) -> anyhow::Result<SolutionRow> {
    let s = setting.apply(scene);
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", setting.name());
    let start = Instant::now();
    let mut sim = Simulation::new(&s).map_err(|e| err(&e))?;
    sim.run_until(duration, |_| {}).map_err(|e| err(&e))?;
    let wall_s = start.elapsed().as_secs_f64();
    let series = sim.probes.series();
    let mean_compression = super::stats_mean(&series, |s| s.mean_compression).context("no `fluid_stats` sample")?;
    let front = series
        .iter()
        .find(|p| p.kind == "surge_front")
        .and_then(|p| match &p.value {
            ProbeValues::Scalar(v) => v.last().copied(),
            _ => None,
        })
        .context("no `surge_front` sample")?;
    let per_step = |n: u64| n as f64 / sim.steps.max(1) as f64;
    let dfsph = sim.world.dfsph.is_some();
    Ok(SolutionRow {
        setting: setting.name().to_string(),
        round,
        fluid_particles: sim.fluid_initial,
        simulated_s: sim.t,
        wall_s,
        wall_s_per_simulated_s: wall_s / sim.t.max(1e-12),
        steps: sim.steps,
        density_iterations: dfsph.then(|| per_step(sim.solve_stats.density_iterations)),
        divergence_iterations: dfsph.then(|| per_step(sim.solve_stats.divergence_iterations)),
        mean_compression,
        front_m: front,
        speedup_vs_wcsph: None,
    })
}

/// The benchmark: `settings` (all when empty) on `scene` for `duration` simulated
/// seconds (the scene's when `None`), `rounds` times, each round in the other order;
/// `solution.md` and `solution.json` under `out`.
pub fn solution(
    out: &Path,
    scene: &Scene,
    settings: &[SolutionSetting],
    rounds: usize,
    duration: Option<f64>,
) -> anyhow::Result<()> {
    for kind in ["fluid_stats", "surge_front"] {
        if !scene.probes.iter().any(|p| p.kind.kind_name() == kind) {
            return Err(crate::error::input_error(format!(
                "--scene: `{}` has no `{kind}` probe, which the benchmark reads (mean compression, front)",
                scene.name
            )));
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let settings: Vec<SolutionSetting> =
        if settings.is_empty() { SolutionSetting::ALL.to_vec() } else { settings.to_vec() };
    let duration = duration.unwrap_or(scene.duration);
    let mut rows: Vec<SolutionRow> = Vec::new();
    for round in 1..=rounds {
        let mut order = settings.clone();
        if round % 2 == 0 {
            order.reverse();
        }
        let first = rows.len();
        for &setting in &order {
            let row = run(scene, setting, round, duration)?;
            println!(
                "  round {round}: {:<62} {:>7.1} s wall, {:>6.1} s per simulated s, {:>5} steps, compression {:.3} %, front {:.3} m",
                row.setting,
                row.wall_s,
                row.wall_s_per_simulated_s,
                row.steps,
                100.0 * row.mean_compression,
                row.front_m
            );
            rows.push(row);
        }
        let wcsph = rows[first..].iter().find(|r| r.setting == SolutionSetting::Wcsph.name()).map(|r| r.wall_s);
        for r in &mut rows[first..] {
            r.speedup_vs_wcsph = wcsph.map(|w| w / r.wall_s);
        }
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench solution\n\n`{}` ({} fluid particles), {duration} simulated s, {} threads, {rounds} rounds \
         in alternating order. Wall seconds per simulated second: fastest-slowest over the rounds; speedup: \
         WCSPH's wall time over the setting's in the same round (lowest-highest over the rounds).\n\n\
         | setting | s per simulated s | speedup vs wcsph | steps | density + divergence iterations a step | mean compression % | front m |\n\
         |---|---|---|---|---|---|---|",
        scene.name,
        rows.first().map_or(0, |r| r.fluid_particles),
        rayon::current_num_threads()
    );
    for &setting in &settings {
        let of: Vec<&SolutionRow> = rows.iter().filter(|r| r.setting == setting.name()).collect();
        let range = |xs: &mut dyn Iterator<Item = f64>| {
            xs.fold(None, |m: Option<(f64, f64)>, x| Some(m.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x)))))
        };
        let Some((fastest, slowest)) = range(&mut of.iter().map(|r| r.wall_s_per_simulated_s)) else { continue };
        let speedup = match range(&mut of.iter().filter_map(|r| r.speedup_vs_wcsph)) {
            Some((lo, hi)) if setting != SolutionSetting::Wcsph => format!("{lo:.2}-{hi:.2}"),
            _ => "-".into(),
        };
        let r = of[0];
        let iterations = match (r.density_iterations, r.divergence_iterations) {
            (Some(d), Some(v)) => format!("{d:.2} + {v:.2}"),
            _ => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {fastest:.1}-{slowest:.1} | {speedup} | {} | {iterations} | {:.3} | {:.3} |",
            r.setting,
            r.steps,
            100.0 * r.mean_compression,
            r.front_m
        );
    }
    super::write_table(out, "solution", &md, &rows)
}
