//! Dam breaks against experiments: Martin & Moyce (1952) n^2 = 2 and Koshizuka & Oka
//! (1996). The surge front Z = x / a against T = t sqrt(2 g / a), relative RMS error
//! over T in [0.5, 3] at most 10 % (the bound; the digitised experimental
//! curves themselves differ by about 4 % between the two column sizes of Martin & Moyce).

mod common;
use common::{interpolate, probe, read_csv, run_scene_with, scalars};
use fluidrig_sim::scene::Method;

fn front_rms(scene: &str, data: &str, a: f64, method: Method) -> f64 {
    let sim = run_scene_with(scene, method);
    let series = sim.probes.series();
    let front = probe(&series, "front");
    let x0 = sim.scene.container.min[0];
    let scale = (2.0 * 9.81 / a).sqrt();
    let t_dimless: Vec<f64> = front.t.iter().map(|t| t * scale).collect();
    let z: Vec<f64> = scalars(front).iter().map(|x| (x - x0) / a).collect();
    let mut sq = 0.0;
    let mut n = 0;
    for (t, z_exp) in read_csv(data) {
        if (0.5..=3.0).contains(&t) {
            let z_sim = interpolate(&t_dimless, &z, t);
            let rel = (z_sim - z_exp) / z_exp;
            eprintln!("{scene}: T = {t:.3}  Z exp {z_exp:.3}  sim {z_sim:.3}  rel {rel:+.3}");
            sq += rel * rel;
            n += 1;
        }
    }
    assert!(n >= 4, "at least 4 experimental points in the window, got {n}");
    let rms = (sq / n as f64).sqrt();
    assert_eq!(sim.world.escaped, 0, "no particle leaves the tank");
    rms
}

fn martin_moyce(method: Method) {
    let rms = front_rms(
        "config/scenes/dam_break_martin_moyce.yaml",
        "tests/data/martin_moyce_1952_n2_2_a2.25in.csv",
        0.05715,
        method,
    );
    eprintln!("Martin & Moyce a = 2.25 in, {}: RMS relative error {rms:.4}", method.name());
    assert!(rms <= 0.10, "{}: RMS relative error {rms}", method.name());
}

fn koshizuka_oka(method: Method) {
    let rms = front_rms(
        "config/scenes/dam_break_koshizuka_oka.yaml",
        "tests/data/koshizuka_oka_1996_experiment_front.csv",
        0.146,
        method,
    );
    eprintln!("Koshizuka & Oka, {}: RMS relative error {rms:.4}", method.name());
    assert!(rms <= 0.10, "{}: RMS relative error {rms}", method.name());
}

#[test]
fn martin_moyce_surge_front_within_10_percent() {
    martin_moyce(Method::Wcsph);
}

#[test]
fn martin_moyce_surge_front_within_10_percent_dfsph() {
    martin_moyce(Method::dfsph());
}

#[test]
fn koshizuka_oka_surge_front_within_10_percent() {
    koshizuka_oka(Method::Wcsph);
}

#[test]
fn koshizuka_oka_surge_front_within_10_percent_dfsph() {
    koshizuka_oka(Method::dfsph());
}
