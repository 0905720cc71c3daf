//! The stress suite of `fluidrig bench stability` (quick variant: 10,000 steps at rest)
//! as a test: the cases meant to be stable finish with no NaN and nothing escaped, and
//! the step that is too large is stopped with the step and the cause. Under WCSPH:
//! DFSPH does not hold it yet (README, "Solvers").

mod common;
use common::temp_dir;

#[test]
fn the_stress_suite_holds() {
    let dir = temp_dir("stability");
    // The bench itself fails when a case misbehaves; the JSON is checked here too.
    let run = fluidrig::bench::stability::stability(&dir, true, fluidrig_sim::scene::Method::Wcsph);
    let text = std::fs::read_to_string(dir.join("stability.json")).expect("stability.json");
    let cases: serde_json::Value = serde_json::from_str(&text).expect("json");
    let cases = cases.as_array().expect("a list of cases");
    assert_eq!(cases.len(), 5, "five stress cases");
    for c in cases {
        let name = c["case"].as_str().expect("name");
        assert_eq!(c["nan_count"], 0, "{name}: no NaN");
        if c["meant_stable"] == true {
            assert_eq!(c["completed"], true, "{name}: {}", c["error"]);
            assert_eq!(c["escaped"], 0, "{name}: nothing escaped");
            // Doubled density stops a run (sim::DENSITY_RUNAWAY); a stable case stays
            // well below it.
            assert!(c["max_compression"].as_f64().expect("number") < 0.6, "{name}: {}", c["max_compression"]);
        } else {
            let err = c["error"].as_str().expect("the unstable case stops with an error");
            assert!(err.contains("blow-up at step") && err.contains("too large"), "{name}: {err}");
        }
    }
    run.expect("every case as expected");
    // The long run at rest stays at rest: no energy is gained (viscosity only removes it).
    let rest = cases.iter().find(|c| c["case"] == "tank_at_rest_long").expect("rest case");
    let drift = rest["energy_drift"].as_f64().expect("number");
    // 1 % of the potential energy: the initial lattice settles by a fraction of a spacing.
    assert!(drift < 0.01, "energy drift at rest {drift}");
}
