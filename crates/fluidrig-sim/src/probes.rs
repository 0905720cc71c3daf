//! Probes declared in the scene, sampled at their rates of simulated time.

use crate::bodies::{to_vec3, wall_sheet_offset};
use crate::coupling::{BodyState, Coupling};
use crate::scene::{Primitive, Probe, ProbeKind, Scene};
use fluidrig_sph::boundary_akinci2012::STATIC;
use fluidrig_sph::interpolation::{FluidStats, SensorDisc};
use fluidrig_sph::{FluidWorld, Real, Vec3};
use serde::Serialize;

/// The recorded series of one probe.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeSeries {
    pub name: String,
    pub kind: &'static str,
    /// Unit of `value` (a record of named fields for `fluid_stats`).
    pub(crate) unit: &'static str,
    pub t: Vec<f64>,
    pub value: ProbeValues,
}

/// Samples of a probe: numbers, or records for `fluid_stats`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ProbeValues {
    Scalar(Vec<f64>),
    Stats(Vec<FluidStats>),
    Bodies(Vec<BodyState>),
}

/// One sample of a probe, as the node publishes it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSample {
    /// The probe's index in the scene's list.
    pub probe: usize,
    pub t: f64,
    pub value: SampleValue,
}

/// A sample's value, by the probe's kind.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleValue {
    Scalar(f64),
    Stats(FluidStats),
    Body(BodyState),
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
    container: ([f64; 3], [f64; 3]),
    /// How far behind the walls' surfaces their boundary sheet lies.
    sheet_offset: Real,
}

impl ProbeSet {
    /// The probes of `scene`, none sampled yet.
    pub fn new(scene: &Scene) -> ProbeSet {
        let scheduled = scene
            .probes
            .iter()
            .map(|p| {
                let (unit, value) = match p.kind {
                    ProbeKind::Pressure { .. } | ProbeKind::WallPressure { .. } | ProbeKind::PressureSensor { .. } => {
                        ("Pa", ProbeValues::Scalar(Vec::new()))
                    }
                    ProbeKind::WaterHeight { .. } => ("m", ProbeValues::Scalar(Vec::new())),
                    ProbeKind::SurgeFront { .. } => ("m", ProbeValues::Scalar(Vec::new())),
                    ProbeKind::FluidStats => ("record", ProbeValues::Stats(Vec::new())),
                    ProbeKind::BodyState { .. } => ("record", ProbeValues::Bodies(Vec::new())),
                };
                Scheduled {
                    probe: p.clone(),
                    next: 0,
                    series: ProbeSeries { name: p.name.clone(), kind: p.kind.kind_name(), unit, t: Vec::new(), value },
                }
            })
            .collect();
        ProbeSet {
            scheduled,
            floor_z: scene.container.min[2] as Real,
            spacing: scene.solver.spacing() as Real,
            container: (scene.container.min, scene.container.max),
            sheet_offset: if scene
                .probes
                .iter()
                .any(|p| matches!(p.kind, ProbeKind::WallPressure { .. } | ProbeKind::PressureSensor { .. }))
            {
                wall_sheet_offset(scene) as Real
            } else {
                0.0
            },
        }
    }

    /// Samples every probe that is due at time `t` (at most once per call).
    pub fn sample_due(&mut self, t: f64, world: &FluidWorld, coupling: Option<&Coupling>) {
        let (floor_z, spacing, container, offset) = (self.floor_z, self.spacing, self.container, self.sheet_offset);
        for s in &mut self.scheduled {
            let due = s.next as f64 / s.probe.rate_hz;
            if t + 1e-12 < due {
                continue;
            }
            // Skip samples a long step jumped over rather than repeating this one.
            s.next = (t * s.probe.rate_hz + 1e-9).floor() as u64 + 1;
            s.series.t.push(t);
            match (&s.probe.kind, &mut s.series.value) {
                (ProbeKind::Pressure { point }, ProbeValues::Scalar(v)) => v.push(world.pressure_at(to_vec3(*point))),
                (ProbeKind::WallPressure { point, axis, sign, radius }, ProbeValues::Scalar(v)) => {
                    let mut n = Vec3::zeros();
                    n[*axis] = *sign as Real;
                    let c = to_vec3(*point);
                    v.push(world.wall_pressure(c, n, *radius as Real, offset, spacing))
                }
                (ProbeKind::PressureSensor { point, normal, radius, body }, ProbeValues::Scalar(v)) => {
                    let (mut c, mut n) = (to_vec3(*point), to_vec3(*normal));
                    let mut owner = STATIC;
                    let mut within = Some((to_vec3(container.0), to_vec3(container.1)));
                    if let Some(body) = body {
                        within = None;
                        // Validation checked the name; a scene always builds its bodies.
                        let Some((cp, i)) = coupling.and_then(|c| c.index_of(body).map(|i| (c, i))) else {
                            v.push(f64::NAN);
                            continue;
                        };
                        let pose = cp.state(i).isometry().cast::<Real>();
                        c = pose.transform_point(&c.into()).coords;
                        n = pose.rotation * n;
                        owner = i as u32;
                    }
                    let band = 0.25 * spacing;
                    let disc = SensorDisc {
                        centre: c,
                        normal: n,
                        radius: *radius as Real,
                        owner,
                        depth: (offset - band, offset + band),
                        spacing,
                        within,
                    };
                    v.push(world.sensor_pressure(&disc))
                }
                (ProbeKind::WaterHeight { xy }, ProbeValues::Scalar(v)) => {
                    v.push(world.water_height_at(xy[0] as Real, xy[1] as Real, floor_z, spacing))
                }
                (ProbeKind::SurgeFront { axis, min_neighbours }, ProbeValues::Scalar(v)) => {
                    let (a, sign) = axis.index_sign();
                    v.push(world.surge_front(a, sign, *min_neighbours, spacing))
                }
                (ProbeKind::FluidStats, ProbeValues::Stats(v)) => v.push(world.stats()),
                (ProbeKind::BodyState { body }, ProbeValues::Bodies(v)) => {
                    // Validation checked the name; a scene always builds its bodies.
                    if let Some((c, i)) = coupling.and_then(|c| c.index_of(body).map(|i| (c, i))) {
                        let mut st = c.state(i);
                        st.submerged_fraction = submerged_fraction(c, i, &st, world, floor_z, spacing, container);
                        v.push(st);
                    }
                }
                _ => unreachable!("series type is chosen from the probe kind in ProbeSet::new"),
            }
        }
    }

    /// The recorded series, in scene order.
    pub fn series(&self) -> Vec<ProbeSeries> {
        self.scheduled.iter().map(|s| s.series.clone()).collect()
    }

    /// The probes: name, kind, and for a `body_state` probe its body.
    pub fn probes(&self) -> impl Iterator<Item = &Probe> {
        self.scheduled.iter().map(|s| &s.probe)
    }

    /// The samples recorded since the last call, in time order per probe, and forgets
    /// them: the node's probes, which must not keep every sample of a long run.
    pub fn drain_samples(&mut self) -> Vec<ProbeSample> {
        let mut out = Vec::new();
        for (probe, s) in self.scheduled.iter_mut().enumerate() {
            let t = std::mem::take(&mut s.series.t);
            let values: Vec<SampleValue> = match &mut s.series.value {
                ProbeValues::Scalar(v) => std::mem::take(v).into_iter().map(SampleValue::Scalar).collect(),
                ProbeValues::Stats(v) => std::mem::take(v).into_iter().map(SampleValue::Stats).collect(),
                ProbeValues::Bodies(v) => std::mem::take(v).into_iter().map(SampleValue::Body).collect(),
            };
            out.extend(t.into_iter().zip(values).map(|(t, value)| ProbeSample { probe, t, value }));
        }
        out
    }
}

/// Fraction of body `i`'s volume below the free surface around it: the water height
/// averaged at four points three spacings beyond the body's horizontal reach (inside
/// the tank), against the body: a sphere's cap volume; a box's volume below the level
/// at any orientation (a cube of half the water's density floats tilted).
fn submerged_fraction(
    c: &Coupling,
    i: usize,
    st: &BodyState,
    world: &FluidWorld,
    floor_z: Real,
    spacing: Real,
    (lo, hi): ([f64; 3], [f64; 3]),
) -> Option<f64> {
    let (z0, z1) = c.vertical_extent(i)?;
    let reach = match c.bodies[i].primitive? {
        Primitive::Box { size } => 0.5 * (size[0] * size[0] + size[1] * size[1]).sqrt(),
        Primitive::Sphere { radius } => radius,
        _ => return None,
    } + 3.0 * spacing as f64;
    let [x, y, _] = st.position_m;
    let pts = [(x + reach, y), (x - reach, y), (x, y + reach), (x, y - reach)];
    let levels: Vec<f64> = pts
        .iter()
        .map(|&(px, py)| (px.clamp(lo[0], hi[0]), py.clamp(lo[1], hi[1])))
        .map(|(px, py)| floor_z as f64 + world.water_height_at(px as Real, py as Real, floor_z, spacing))
        .collect();
    let level = levels.iter().sum::<f64>() / levels.len() as f64;
    Some(match c.bodies[i].primitive? {
        Primitive::Sphere { radius } => {
            let h = (level - z0).clamp(0.0, z1 - z0);
            std::f64::consts::PI * h * h * (3.0 * radius - h)
                / 3.0
                / (4.0 / 3.0 * std::f64::consts::PI * radius.powi(3))
        }
        Primitive::Box { size } => {
            // Columns along the box's axis nearest the vertical, each cut exactly by the
            // level (its height is linear along it); the midpoint rule across them.
            let pose = st.isometry().cast::<Real>();
            let axes = pose.rotation.to_rotation_matrix();
            let up = (0..3).max_by(|&a, &b| axes[(2, a)].abs().total_cmp(&axes[(2, b)].abs())).unwrap_or(2);
            let (u, v) = ((up + 1) % 3, (up + 2) % 3);
            let n = BOX_CELLS;
            let mut wet = 0.0;
            for a in 0..n {
                for b in 0..n {
                    let mut p = nalgebra::Point3::origin();
                    p[u] = (size[u] * ((a as f64 + 0.5) / n as f64 - 0.5)) as Real;
                    p[v] = (size[v] * ((b as f64 + 0.5) / n as f64 - 0.5)) as Real;
                    let mut ends = [0.0f64; 2];
                    for (e, sign) in [-0.5, 0.5].into_iter().enumerate() {
                        p[up] = (size[up] * sign) as Real;
                        ends[e] = pose.transform_point(&p).z as f64;
                    }
                    let (lo_z, hi_z) = (ends[0].min(ends[1]), ends[0].max(ends[1]));
                    wet += if hi_z - lo_z > 1e-12 {
                        ((level - lo_z) / (hi_z - lo_z)).clamp(0.0, 1.0)
                    } else {
                        (level > lo_z) as u8 as f64
                    };
                }
            }
            wet / (n * n) as f64
        }
        _ => return None,
    })
}

/// Columns along each of a box's two other axes for its submerged fraction: exact for
/// an upright box, and the midpoint rule's error across tilted columns is of order
/// 1 / BOX_CELLS^2 (1e-3).
const BOX_CELLS: usize = 32;
