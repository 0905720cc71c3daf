//! Probes declared in the scene, sampled at their rates of simulated time.

use crate::scene::{Probe, ProbeKind, Scene};
use crate::sph::interpolation::FluidStats;
use crate::sph::{FluidWorld, Real, Vec3};
use serde::Serialize;

/// The recorded series of one probe.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeSeries {
    pub name: String,
    pub kind: &'static str,
    /// Unit of `value` (a record of named fields for `fluid_stats`).
    pub unit: &'static str,
    pub t: Vec<f64>,
    pub value: ProbeValues,
}

/// Samples of a probe: numbers, or records for `fluid_stats`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ProbeValues {
    Scalar(Vec<f64>),
    Stats(Vec<FluidStats>),
}

struct Scheduled {
    probe: Probe,
    /// Index of the next sample: it is due at t = next / rate.
    next: u64,
    series: ProbeSeries,
}

/// All probes of a scene and their schedules.
pub struct ProbeSet {
    scheduled: Vec<Scheduled>,
    floor_z: Real,
    spacing: Real,
}

impl ProbeSet {
    /// The probes of `scene`, none sampled yet.
    pub fn new(scene: &Scene) -> ProbeSet {
        let scheduled = scene
            .probes
            .iter()
            .map(|p| {
                let (unit, value) = match p.kind {
                    ProbeKind::Pressure { .. } => ("Pa", ProbeValues::Scalar(Vec::new())),
                    ProbeKind::WaterHeight { .. } => ("m", ProbeValues::Scalar(Vec::new())),
                    ProbeKind::SurgeFront { .. } => ("m", ProbeValues::Scalar(Vec::new())),
                    ProbeKind::FluidStats => ("record", ProbeValues::Stats(Vec::new())),
                };
                Scheduled {
                    probe: p.clone(),
                    next: 0,
                    series: ProbeSeries { name: p.name.clone(), kind: p.kind.kind_name(), unit, t: Vec::new(), value },
                }
            })
            .collect();
        ProbeSet { scheduled, floor_z: scene.container.min[2] as Real, spacing: scene.solver.spacing() as Real }
    }

    /// Samples every probe that is due at time `t` (at most once per call).
    pub fn sample_due(&mut self, t: f64, world: &FluidWorld) {
        let (floor_z, spacing) = (self.floor_z, self.spacing);
        for s in &mut self.scheduled {
            let due = s.next as f64 / s.probe.rate_hz;
            if t + 1e-12 < due {
                continue;
            }
            // Skip samples a long step jumped over rather than repeating this one.
            s.next = (t * s.probe.rate_hz + 1e-9).floor() as u64 + 1;
            s.series.t.push(t);
            match (&s.probe.kind, &mut s.series.value) {
                (ProbeKind::Pressure { point }, ProbeValues::Scalar(v)) => {
                    v.push(world.pressure_at(Vec3::new(point[0] as Real, point[1] as Real, point[2] as Real)))
                }
                (ProbeKind::WaterHeight { xy }, ProbeValues::Scalar(v)) => {
                    v.push(world.water_height_at(xy[0] as Real, xy[1] as Real, floor_z, spacing))
                }
                (ProbeKind::SurgeFront { axis, min_neighbours }, ProbeValues::Scalar(v)) => {
                    let (a, sign) = axis.index_sign();
                    v.push(world.surge_front(a, sign, *min_neighbours, spacing))
                }
                (ProbeKind::FluidStats, ProbeValues::Stats(v)) => v.push(world.stats()),
                _ => unreachable!("series type is chosen from the probe kind in ProbeSet::new"),
            }
        }
    }

    /// The recorded series, in scene order.
    pub fn series(&self) -> Vec<ProbeSeries> {
        self.scheduled.iter().map(|s| s.series.clone()).collect()
    }
}
