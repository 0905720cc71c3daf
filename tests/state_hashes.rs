//! Same results: every shipped scene (and Martin & Moyce under individual steps, under
//! DFSPH and with continuity density) is run
//! for 0.01 simulated seconds, its settle included, and the state hash (every fluid
//! particle's id, position and velocity, bit for bit) must equal the one recorded in
//! `tests/data/state_hashes.txt`. A change meant to leave the physics alone (a move of
//! code, a faster pass that sums in the same order) keeps every hash; a change that
//! alters the physics says so and records the new hashes with its measured effect.

mod common;

use common::repo_path;
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::neighbours::SimdPath;
use fluidrig_sph::wcsph::{Density, DEFAULT_DENSITY_DIFFUSION};
use std::collections::BTreeMap;

/// Simulated seconds each scene runs after its settle: enough for several steps of
/// every scene (25 to 270), short enough for the test suite.
const DURATION: f64 = 0.01;

/// The recorded hashes, by scene name.
fn recorded() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(repo_path("tests/data/state_hashes.txt")).expect("tests/data/state_hashes.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (name, hash) = l.split_once(' ').expect("`scene hash` per line");
            (name.to_string(), hash.trim().to_string())
        })
        .collect()
}

/// The scene named `name`: a shipped file, `dam_break_martin_moyce_individual` (that
/// scene with `mode: individual` and its own lambdas and step bounds),
/// `dam_break_martin_moyce_dfsph` (solved by DFSPH, [`Scene::with_method`]) or
/// `dam_break_martin_moyce_continuity` (continuity density, [`Scene::with_density`]).
fn scene(name: &str) -> Scene {
    if let Some(base) = name.strip_suffix("_continuity").filter(|b| b.ends_with("martin_moyce")) {
        return scene(base).with_density(Density::Continuity { delta: DEFAULT_DENSITY_DIFFUSION as f32 });
    }
    if let Some(base) = name.strip_suffix("_dfsph").filter(|b| b.ends_with("martin_moyce")) {
        return scene(base).with_method(Method::dfsph());
    }
    match name.strip_suffix("_individual") {
        Some(base) => {
            let text = std::fs::read_to_string(repo_path(&format!("config/scenes/{base}.yaml"))).expect("scene");
            assert!(text.contains("mode: global_cfl"), "{base} steps under global_cfl");
            let text = text.replace("mode: global_cfl", "mode: individual");
            Scene::from_yaml(&text, &format!("{name}.yaml"), name).expect("individual variant is valid")
        }
        None => Scene::load(&repo_path(&format!("config/scenes/{name}.yaml"))).expect("shipped scene is valid"),
    }
}

/// Runs the named scenes and returns the ones whose hash differs, as `name: got, recorded`.
fn mismatches(names: &[&str]) -> Vec<String> {
    assert!(
        SimdPath::Auto.wide(),
        "the hashes in tests/data/state_hashes.txt were recorded on the AVX2 path; this CPU has none \
         (the scalar path sums in another order): record a second set for it"
    );
    let want = recorded();
    let mut bad = Vec::new();
    for &name in names {
        let expected = want.get(name).unwrap_or_else(|| panic!("{name}: no recorded hash"));
        let scene = scene(name);
        let mut sim = Simulation::new(&scene).expect("settles");
        sim.run_until(DURATION, |_| {}).expect("runs");
        let got = format!("{:016x}", sim.state_hash());
        if &got != expected {
            bad.push(format!("{name}: {got}, recorded {expected}"));
        }
    }
    bad
}

#[test]
fn every_shipped_scene_is_listed() {
    let want = recorded();
    let mut shipped: Vec<String> = std::fs::read_dir(repo_path("config/scenes"))
        .expect("config/scenes")
        .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".yaml").map(str::to_string))
        .collect();
    shipped.push("dam_break_martin_moyce_individual".into());
    shipped.push("dam_break_martin_moyce_dfsph".into());
    shipped.push("dam_break_martin_moyce_continuity".into());
    shipped.sort();
    assert_eq!(shipped, want.keys().cloned().collect::<Vec<_>>(), "tests/data/state_hashes.txt lists every scene");
}

/// The fine hydrostatic tank settles for 0.6 s at 25k particles: alone, so that the
/// test harness runs it beside the others.
#[test]
fn fine_hydrostatic_keeps_its_state_hash() {
    let bad = mismatches(&["hydrostatic_fine"]);
    assert!(bad.is_empty(), "state hash changed:\n{}", bad.join("\n"));
}

#[test]
fn shipped_scenes_keep_their_state_hashes() {
    let names: Vec<String> = recorded().into_keys().filter(|n| n != "hydrostatic_fine").collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let bad = mismatches(&names);
    assert!(bad.is_empty(), "state hash changed:\n{}", bad.join("\n"));
}
