//! Every shipped scene with bodies runs to its end through `fluidrig simulate`: no
//! NaN, no escaped particle, and the report carries the body probes.

mod common;
use common::repo_path;
use std::process::Command;

#[test]
fn shipped_body_scenes_finish_cleanly_with_body_probes() {
    for name in ["floating_box", "cubes_into_water", "dam_break_sculpture", "flap_gate"] {
        let scene = repo_path(&format!("config/scenes/{name}.yaml"));
        let report = std::env::temp_dir().join(format!("fluidrig-scene-{}-{name}.json", std::process::id()));
        let out = Command::new(env!("CARGO_BIN_EXE_fluidrig"))
            .args(["simulate", scene.to_str().expect("utf8"), "--report", report.to_str().expect("utf8")])
            .output()
            .expect("runs");
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        assert_eq!(r["particles"]["escaped"], 0, "{name}: escaped particles");
        let probes = r["probes"].as_array().expect("probes");
        let bodies: Vec<_> = probes.iter().filter(|p| p["kind"] == "body_state").collect();
        assert!(!bodies.is_empty(), "{name}: a body probe");
        for p in bodies {
            let values = p["value"].as_array().expect("values");
            assert!(values.len() >= 10, "{name}: {} samples", values.len());
            for v in values {
                for k in ["position_m", "linear_velocity_m_s", "angular_velocity_rad_s"] {
                    for c in v[k].as_array().expect("vector") {
                        assert!(c.as_f64().is_some_and(f64::is_finite), "{name}: {k} = {c}");
                    }
                }
            }
        }
        for p in probes.iter().filter(|p| p["kind"] == "fluid_stats") {
            for v in p["value"].as_array().expect("values") {
                assert_eq!(v["nan_count"], 0, "{name}: NaN in the fluid");
            }
        }
        eprintln!("{name}: {} steps, {:.1} s wall", r["steps"], r["timing"]["wall_s"].as_f64().unwrap_or(0.0));
    }
}
