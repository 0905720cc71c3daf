//! The stress suite of `fluidrig bench stability` (quick variant: 10,000 steps at rest)
//! as a test: the cases meant to be stable finish with no NaN and nothing escaped, and
//! the step that is too large is stopped with the step and the cause; under WCSPH
//! and under DFSPH.

mod common;
use common::temp_dir;
use fluidrig_sim::scene::Method;

#[test]
fn the_stress_suite_holds() {
    stress_suite(Method::Wcsph);
}

/// Under DFSPH. Two of its cases it once lost (README, "Solvers"):
/// - a 5000 kg/m^3 cube entering 15 cm of water at 10 m/s reaches the floor within
///   20 ms, with water still under it: particles in a gap narrower than themselves,
///   which no pressure can bring to rest density. The solve pumped their pressure up
///   every iteration and threw their neighbours out at 10^5 m/s (blow-up at step 33);
///   it now aims them at what their boundary share allows (`fluidrig_sph::dfsph::PACKED`);
/// - a 100 kg/m^3 cube released on the floor: lighter than the water it moves, its
///   speed grew from the third step (0.5, 2, 8, 37, 215 m/s of the fastest particle)
///   and 32 particles escaped; with the added-mass stabilisation
///   (`fluidrig_sim::rigid::RigidWorld::set_added_mass`) it rises.
/// And the closed tank filled to its lid diverged with the mirrored boundary pressure.
#[test]
fn the_stress_suite_holds_dfsph() {
    stress_suite(Method::dfsph());
}

fn stress_suite(method: Method) {
    let dir = temp_dir(&format!("stability_{}", method.name()));
    // The bench itself fails when a case misbehaves; the JSON is checked here too.
    let run = fluidrig::bench::stability::stability(&dir, true, method);
    let stem = if method == Method::Wcsph { "stability".to_string() } else { format!("stability_{}", method.name()) };
    let text = std::fs::read_to_string(dir.join(format!("{stem}.json"))).expect("stability.json");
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
            // (Under DFSPH the particles squeezed under the heavy cube aim at up to
            // B_i / 0.9, about 1.25 rho0 at B_i = 1.12, and are pressed beyond it while
            // the cube lands: 46 %.)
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
