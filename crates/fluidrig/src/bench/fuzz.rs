//! `fluidrig bench fuzz`: many generated cases of each kind ([`crate::fuzz`]), a table
//! of what became of them and `DIR/fuzz.json`; fails when any case failed.

use crate::fuzz::{self, Kind, Options};
use anyhow::Context;
use std::path::Path;
use std::time::Duration;

pub fn fuzz(
    kinds: &[Kind],
    cases: u64,
    seed: u64,
    hang_s: f64,
    budget_mib: f64,
    replay: Option<&Path>,
    out: &Path,
) -> anyhow::Result<()> {
    if let Some(file) = replay {
        return match fuzz::replay(file, budget_mib) {
            Ok(outcome) => {
                println!("{}: {outcome:?}", file.display());
                Ok(())
            }
            Err(why) => Err(anyhow::anyhow!("{}: the case fails: {why}", file.display())),
        };
    }
    let kinds = if kinds.is_empty() { Kind::ALL.to_vec() } else { kinds.to_vec() };
    let opts = Options { cases, seed, hang: Duration::from_secs_f64(hang_s), budget_mib, failures: out.join("fuzz") };
    let mut rows = Vec::new();
    let mut failed = 0;
    for kind in kinds {
        let t = fuzz::run(kind, &opts);
        println!("{t}");
        for (why, n) in &t.refusals {
            println!("    {n:>6}  refused: {why}");
        }
        for f in &t.failures {
            println!("    FAILED case {}: {} ({})", f.case, f.why, f.file.display());
        }
        failed += t.failures.len();
        rows.push(serde_json::json!({
            "kind": kind.name(),
            "cases": t.cases,
            "ran": t.ran,
            "refused": t.refused,
            "failures": t.failures.iter().map(|f| serde_json::json!({
                "case": f.case, "why": f.why, "file": f.file.display().to_string(),
            })).collect::<Vec<_>>(),
            "slowest_case_s": t.slowest_s,
            "wall_s": t.wall_s,
            "refusals": t.refusals,
        }));
    }
    let peak = super::peak_rss_bytes().unwrap_or(0.0) / (1024.0 * 1024.0);
    println!("peak memory of the run: {peak:.0} MiB (budget of each simulation: {budget_mib} MiB)");
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let json = serde_json::json!({ "seed": seed, "budget_mib": budget_mib, "peak_rss_mib": peak, "kinds": rows });
    std::fs::write(out.join("fuzz.json"), serde_json::to_string_pretty(&json)?)?;
    if failed > 0 {
        anyhow::bail!("{failed} fuzz cases failed (written under {})", out.join("fuzz").display());
    }
    Ok(())
}
