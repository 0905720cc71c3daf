//! Issue 22: generated scenes, URDFs, meshes and service requests through the real path
//! (`fluidrig::fuzz`), a few hundred of each kind, and every case kept under
//! `tests/data/fuzz/` (failures found by `fluidrig bench fuzz`) run again. None may
//! panic, break an invariant or hang (the watchdog ends the binary after 10 s of one
//! case); the long runs are `fluidrig bench fuzz` (README).

mod common;
use common::repo_path;
use fluidrig::fuzz::{self, Kind, Options};
use std::time::Duration;

/// Cases per kind here: about 5-15 s each on 2 cores.
const CASES: u64 = 300;
/// Each simulation's budget: a few tens of thousands of particles.
const BUDGET_MIB: f64 = 64.0;

fn run(kind: Kind) {
    let out = std::env::temp_dir().join(format!("fluidrig-fuzz-test-{}", std::process::id()));
    let opts = Options { cases: CASES, seed: 7, hang: Duration::from_secs(10), budget_mib: BUDGET_MIB, failures: out };
    let t = fuzz::run(kind, &opts);
    println!("{t}");
    for (why, n) in &t.refusals {
        println!("    {n:>5} refused: {why}");
    }
    assert_eq!(t.cases, CASES);
    assert!(t.failures.is_empty(), "{} failures: {:#?}", t.failures.len(), t.failures);
    // The generator must reach the steps, not only the parsers: a generator that only
    // ever produced refusals would test nothing past validation.
    assert!(t.ran >= CASES / 10, "only {} of {CASES} cases ran", t.ran);
    let peak = fluidrig::bench::peak_rss_bytes().unwrap_or(0.0) / (1024.0 * 1024.0);
    // The tests of this binary run side by side: four budgets, plus the process.
    assert!(peak < 4.0 * BUDGET_MIB + 200.0, "peak memory {peak:.0} MiB");
}

#[test]
fn fuzz_scenes() {
    run(Kind::Scene);
}

#[test]
fn fuzz_urdfs() {
    run(Kind::Urdf);
}

#[test]
fn fuzz_meshes() {
    run(Kind::Mesh);
}

#[test]
fn fuzz_service_requests() {
    run(Kind::Service);
}

#[test]
fn fuzz_regressions_stay_fixed() {
    let mut seen = 0;
    for kind in ["scene", "urdf", "mesh", "service"] {
        let Ok(dir) = std::fs::read_dir(repo_path(&format!("tests/data/fuzz/{kind}"))) else { continue };
        let mut files: Vec<_> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in
            files.iter().filter(|f| matches!(f.extension().and_then(|e| e.to_str()), Some("yaml" | "urdf" | "calls")))
        {
            let r = fuzz::replay(f, BUDGET_MIB);
            println!("{}: {r:?}", f.display());
            assert!(r.is_ok(), "{}: {r:?}", f.display());
            seen += 1;
        }
    }
    assert!(seen >= 1, "the regression cases are missing");
}
