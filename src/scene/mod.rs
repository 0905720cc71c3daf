//! Scenes: the YAML file ([`raw`]) and its validated form ([`Scene`]), in SI units.
//!
//! A scene is read once, checked once, and from then on the physics sees only
//! finite, positive, consistent numbers. Every error names the file, the field
//! (as a dotted path such as `solver.particle_radius_m`) and what is wrong.

pub mod raw;

pub use crate::sampling::level_set::Primitive;
pub use crate::sampling::Relaxation;
use crate::time::{Cfl, Stepper};
pub use raw::Axis;
use raw::{RawCfl, RawProbe, RawScene, RawTimeStepping, SoundSpeed};
use std::path::Path;

/// What was wrong with a scene, and where.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct SceneError {
    /// The scene file (or `<string>` for in-memory text).
    pub file: String,
    /// Dotted path of the offending field, or `(file)` for the whole file.
    pub field: String,
    /// What is wrong, in words a person can act on.
    pub message: String,
}

/// A box tank: interior `min..max`, floor at `min[2]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Container {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub open_top: bool,
}

/// A box of fluid and its initial velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidBlock {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub velocity: [f64; 3],
}

impl FluidBlock {
    /// Particles per axis on a cubic lattice of the given spacing (first particle half a
    /// spacing in from `min`).
    pub fn lattice_counts(&self, spacing: f64) -> [usize; 3] {
        std::array::from_fn(|a| ((self.max[a] - self.min[a]) / spacing + 1e-6).floor().max(0.0) as usize)
    }
}

/// Validated solver settings. `speed_of_sound` is resolved (never `auto` here).
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    pub particle_radius: f64,
    pub support_radius_factor: f64,
    pub rest_density: f64,
    pub speed_of_sound: f64,
    pub viscosity_alpha: f64,
    pub boundary_friction: f64,
    pub boundary_adhesion: f64,
    pub tension: bool,
    pub initial_jitter: f64,
}

impl Solver {
    /// Kernel support radius h.
    pub fn support_radius(&self) -> f64 {
        self.particle_radius * self.support_radius_factor
    }
    /// Lattice spacing of fluid particles, 2 r.
    pub fn spacing(&self) -> f64 {
        2.0 * self.particle_radius
    }
}

/// What a probe measures.
#[derive(Debug, Clone, PartialEq)]
pub enum ProbeKind {
    Pressure { point: [f64; 3] },
    WaterHeight { xy: [f64; 2] },
    SurgeFront { axis: Axis, min_neighbours: u32 },
    FluidStats,
    BodyState { body: String },
}

impl ProbeKind {
    /// The `kind` string of the scene file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            ProbeKind::Pressure { .. } => "pressure",
            ProbeKind::WaterHeight { .. } => "water_height",
            ProbeKind::SurgeFront { .. } => "surge_front",
            ProbeKind::FluidStats => "fluid_stats",
            ProbeKind::BodyState { .. } => "body_state",
        }
    }
}

/// A named probe sampled at `rate_hz` of simulated time.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: String,
    pub rate_hz: f64,
    pub kind: ProbeKind,
}

/// A validated scene, SI units throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub name: String,
    pub gravity: [f64; 3],
    pub container: Container,
    pub fluid_blocks: Vec<FluidBlock>,
    pub solver: Solver,
    pub time_stepping: Stepper,
    pub duration: f64,
    pub seed: u64,
    pub probes: Vec<Probe>,
    /// A damped run before t = 0, if the scene asks for one.
    pub settle: Option<Settle>,
    pub boundary_sampling: BoundarySampling,
    pub bodies: Vec<Body>,
    /// Folders for `package://` URDF paths, resolved against the scene's folder.
    pub package_paths: Vec<std::path::PathBuf>,
}

/// Where a body's geometry and mass come from.
#[derive(Debug, Clone, PartialEq)]
pub enum BodySource {
    Primitive {
        shape: Primitive,
        mass: f64,
    },
    /// A URDF file (path resolved against the scene's folder); `fixed_root` pins its
    /// root link to the world.
    Urdf {
        path: std::path::PathBuf,
        fixed_root: bool,
    },
    /// URDF text (a spawn request's), named `label` in messages; relative mesh paths
    /// resolve against the scene's folder and package paths.
    UrdfText {
        text: std::sync::Arc<str>,
        label: String,
        fixed_root: bool,
    },
}

/// Whether `name` can name a body: it becomes a TF frame and `BODY/LINK` names its
/// links' frames, so letters, digits, `_`, `-` and `.` only.
pub fn check_entity_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("a body's name must not be empty".into());
    }
    match name.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))) {
        Some(c) => Err(format!("`{name}` contains `{c}`: a body's name is letters, digits, `_`, `-` and `.` only")),
        None => Ok(()),
    }
}

/// A validated rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub name: String,
    pub source: BodySource,
    pub position: [f64; 3],
    pub rpy: [f64; 3],
    pub dynamic: bool,
    pub linear_velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
}

/// Validated boundary sampling settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundarySampling {
    /// Poisson radius as a fraction of the fluid spacing.
    pub radius_factor: f64,
    pub k: u32,
    pub e: f64,
    pub relaxation: Relaxation,
    pub iterations: u32,
    pub f: f64,
}

/// Damped settling before t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    pub duration: f64,
    pub damping_time: f64,
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: file.clone(),
            field: "(file)".into(),
            message: format!("cannot read: {e}"),
        })?;
        let default_name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
        Self::from_yaml(&text, &file, default_name)
    }

    /// Parses and validates scene text; `file` names it in errors.
    pub fn from_yaml(text: &str, file: &str, default_name: &str) -> Result<Scene, SceneError> {
        let de = serde_yaml::Deserializer::from_str(text);
        let raw: RawScene = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let loc =
                inner.location().map(|l| format!(" (line {}, column {})", l.line(), l.column())).unwrap_or_default();
            // serde_yaml's message may already start with the path; say it once.
            let text = inner.to_string();
            let text = text.strip_prefix(&format!("{path}: ")).unwrap_or(&text).to_string();
            let text = match text.rfind(" at line ") {
                Some(k) if inner.location().is_some() => text[..k].to_string(),
                _ => text,
            };
            SceneError {
                file: file.to_string(),
                field: if path == "." || path.is_empty() { "(file)".into() } else { path },
                message: format!("{text}{loc}"),
            }
        })?;
        validate(raw, file, default_name)
    }

    /// Number of fluid particles the blocks create.
    pub fn fluid_particle_count(&self) -> usize {
        let s = self.solver.spacing();
        self.fluid_blocks.iter().map(|b| b.lattice_counts(s).iter().product::<usize>()).sum()
    }

    /// Height of the highest fluid above the floor (the `H` of hydrostatics and of `auto`).
    pub fn fluid_height(&self) -> f64 {
        self.fluid_blocks.iter().map(|b| b.max[2] - self.container.min[2]).fold(0.0, f64::max)
    }
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError { file: self.file.to_string(), field: field.into(), message: message.into() }
    }
    fn finite(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be a finite number, got {x}")))
        }
    }
    fn finite3(&self, field: &str, v: [f64; 3]) -> Result<[f64; 3], SceneError> {
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(v)
    }
    fn positive(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        self.finite(field, x)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be positive, got {x}")))
        }
    }
    fn non_negative(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        self.finite(field, x)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be zero or positive, got {x}")))
        }
    }
    fn cfl(&self, r: &RawCfl, defaults: Cfl) -> Result<Cfl, SceneError> {
        let number = |field: &str, x: Option<f64>, default: f64| match x {
            None => Ok(default),
            Some(x) => self.in_range(&format!("time_stepping.{field}"), x, 1e-4, 1.0, "a CFL number"),
        };
        let lambda_c = match r.lambda_c {
            Some(x) if x == f64::INFINITY => x,
            x => number("lambda_c", x, defaults.lambda_c).map_err(|e| SceneError {
                message: format!("{}; or .inf to drop the acoustic limit", e.message),
                ..e
            })?,
        };
        let dt_min = self.positive("time_stepping.dt_min_s", r.dt_min_s)?;
        let dt_max = self.positive("time_stepping.dt_max_s", r.dt_max_s)?;
        if dt_min > dt_max {
            return Err(
                self.err("time_stepping.dt_min_s", format!("must not exceed dt_max_s = {dt_max}, got {dt_min}"))
            );
        }
        Ok(Cfl {
            lambda_v: number("lambda_v", r.lambda_v, defaults.lambda_v)?,
            lambda_f: number("lambda_f", r.lambda_f, defaults.lambda_f)?,
            lambda_c,
            dt_min,
            dt_max,
        })
    }
    fn in_range(&self, field: &str, x: f64, lo: f64, hi: f64, why: &str) -> Result<f64, SceneError> {
        self.finite(field, x)?;
        if x >= lo && x <= hi {
            Ok(x)
        } else {
            Err(self.err(field, format!("must lie in [{lo}, {hi}] ({why}), got {x}")))
        }
    }
}

fn validate(raw: RawScene, file: &str, default_name: &str) -> Result<Scene, SceneError> {
    let c = Checker { file };
    let gravity = c.finite3("gravity_m_s2", raw.gravity_m_s2)?;

    // Solver first: the container and blocks are checked against the particle size.
    let s = &raw.solver;
    let r = c.positive("solver.particle_radius_m", s.particle_radius_m)?;
    let support = c.in_range(
        "solver.support_radius_factor",
        s.support_radius_factor,
        2.5,
        8.0,
        "h must reach past the nearest lattice neighbours at 2 r",
    )?;
    let rho0 = c.positive("solver.rest_density_kg_m3", s.rest_density_kg_m3)?;
    let alpha = c.non_negative("solver.viscosity_alpha", s.viscosity_alpha)?;
    let friction = c.non_negative("solver.boundary_friction", s.boundary_friction)?;
    let adhesion = c.in_range(
        "solver.boundary_adhesion",
        s.boundary_adhesion,
        0.0,
        2.0,
        "the kappa of Akinci 2012 for p < 0; 2 is the mirrored pressure",
    )?;
    let jitter =
        c.in_range("solver.initial_jitter", s.initial_jitter, 0.0, 0.5, "a fraction of the particle radius")?;
    let sound_factor = c.positive("solver.speed_of_sound_factor", s.speed_of_sound_factor)?;

    let size = c.finite3("container.size_m", raw.container.size_m)?;
    let origin = c.finite3("container.origin_m", raw.container.origin_m)?;
    for (a, &l) in size.iter().enumerate() {
        if l < 4.0 * r {
            return Err(c.err(
                format!("container.size_m[{a}]"),
                format!("must be at least 4 particle radii ({} m), got {l}", 4.0 * r),
            ));
        }
    }
    let container = Container {
        min: origin,
        max: [origin[0] + size[0], origin[1] + size[1], origin[2] + size[2]],
        open_top: raw.container.open_top,
    };

    if raw.fluid_blocks.is_empty() {
        return Err(c.err("fluid_blocks", "is empty: a scene needs at least one fluid block"));
    }
    let spacing = 2.0 * r;
    let tol = 1e-9 * (1.0 + size.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    let mut fluid_blocks = Vec::new();
    for (i, b) in raw.fluid_blocks.iter().enumerate() {
        let f = format!("fluid_blocks[{i}]");
        let min = c.finite3(&format!("{f}.min_m"), b.min_m)?;
        let max = c.finite3(&format!("{f}.max_m"), b.max_m)?;
        let velocity = c.finite3(&format!("{f}.velocity_m_s"), b.velocity_m_s)?;
        for a in 0..3 {
            if max[a] <= min[a] {
                return Err(
                    c.err(format!("{f}.max_m[{a}]"), format!("must exceed min_m[{a}] = {}, got {}", min[a], max[a]))
                );
            }
            if min[a] < container.min[a] - tol || max[a] > container.max[a] + tol {
                return Err(c.err(
                    &f,
                    format!(
                        "lies outside the container along {}: block [{}, {}], tank [{}, {}]",
                        ["x", "y", "z"][a],
                        min[a],
                        max[a],
                        container.min[a],
                        container.max[a]
                    ),
                ));
            }
        }
        let block = FluidBlock { min, max, velocity };
        let n = block.lattice_counts(spacing);
        if n.contains(&0) {
            return Err(c.err(
                &f,
                format!(
                    "holds no particle: each side must be at least the spacing 2 r = {spacing} m, \
                     sides are {:?}",
                    [max[0] - min[0], max[1] - min[1], max[2] - min[2]]
                ),
            ));
        }
        fluid_blocks.push(block);
    }

    let g = (gravity[0].powi(2) + gravity[1].powi(2) + gravity[2].powi(2)).sqrt();
    let height = fluid_blocks.iter().map(|b| b.max[2] - container.min[2]).fold(0.0, f64::max);
    let speed_of_sound = match s.speed_of_sound_m_s {
        SoundSpeed::Value(v) => c.positive("solver.speed_of_sound_m_s", v)?,
        SoundSpeed::Auto => {
            // Monaghan's rule: c_s = 10 v_max keeps density variation near 1 %; the
            // fastest fluid expected is a fall through the scene's height, or the
            // fastest initial block.
            let v_fall = (2.0 * g * height).sqrt();
            let v_init =
                fluid_blocks.iter().map(|b| (b.velocity.iter().map(|x| x * x).sum::<f64>()).sqrt()).fold(0.0, f64::max);
            let v = v_fall.max(v_init);
            if v <= 0.0 {
                return Err(c.err(
                    "solver.speed_of_sound_m_s",
                    "`auto` needs gravity or moving fluid to estimate the fastest speed; give a value in m/s",
                ));
            }
            sound_factor * v
        }
    };

    let time_stepping = match raw.time_stepping {
        RawTimeStepping::Constant { dt_s } => Stepper::Constant { dt: c.positive("time_stepping.dt_s", dt_s)? },
        RawTimeStepping::GlobalCfl(r) => Stepper::GlobalCfl(c.cfl(&r, Cfl::GLOBAL)?),
        RawTimeStepping::Individual(r) => Stepper::Individual(c.cfl(&r, Cfl::INDIVIDUAL)?),
    };

    let duration = c.positive("duration_s", raw.duration_s)?;

    let mut probes: Vec<Probe> = Vec::new();
    for (i, p) in raw.probes.iter().enumerate() {
        let f = format!("probes[{i}]");
        let (name, rate) = p.name_rate();
        let rate_hz = c.positive(&format!("{f}.rate_hz"), rate)?;
        let inside = |field: &str, v: &[f64], axes: &[usize]| -> Result<(), SceneError> {
            for (k, &a) in axes.iter().enumerate() {
                let x = c.finite(&format!("{f}.{field}[{k}]"), v[k])?;
                if x < container.min[a] - tol || x > container.max[a] + tol {
                    return Err(c.err(
                        format!("{f}.{field}[{k}]"),
                        format!("lies outside the container: {x} not in [{}, {}]", container.min[a], container.max[a]),
                    ));
                }
            }
            Ok(())
        };
        let kind = match p {
            RawProbe::Pressure { point_m, .. } => {
                inside("point_m", point_m, &[0, 1, 2])?;
                ProbeKind::Pressure { point: *point_m }
            }
            RawProbe::WaterHeight { xy_m, .. } => {
                inside("xy_m", xy_m, &[0, 1])?;
                ProbeKind::WaterHeight { xy: *xy_m }
            }
            RawProbe::SurgeFront { axis, min_neighbours, .. } => {
                ProbeKind::SurgeFront { axis: *axis, min_neighbours: *min_neighbours }
            }
            RawProbe::FluidStats { .. } => ProbeKind::FluidStats,
            RawProbe::BodyState { body, .. } => {
                // A URDF body's other link groups are `BODY/LINK`; the link is checked
                // when the URDF is loaded.
                let known = raw
                    .bodies
                    .iter()
                    .any(|b| &b.name == body || (b.urdf.is_some() && body.starts_with(&format!("{}/", b.name))));
                if !known {
                    return Err(c.err(format!("{f}.body"), format!("no body named `{body}` in `bodies`")));
                }
                ProbeKind::BodyState { body: body.clone() }
            }
        };
        let name = name.map(str::to_string).unwrap_or_else(|| format!("{}_{i}", kind.kind_name()));
        if probes.iter().any(|q| q.name == name) {
            return Err(c.err(format!("{f}.name"), format!("`{name}` is used by another probe")));
        }
        probes.push(Probe { name, rate_hz, kind });
    }

    let settle = match &raw.settle {
        None => None,
        Some(st) => Some(Settle {
            duration: c.positive("settle.duration_s", st.duration_s)?,
            damping_time: c.positive("settle.damping_time_s", st.damping_time_s)?,
        }),
    };

    let b = &raw.boundary_sampling;
    let boundary_sampling = BoundarySampling {
        radius_factor: c.in_range(
            "boundary_sampling.radius_factor",
            b.radius_factor,
            0.25,
            1.5,
            "boundary samples no sparser than 1.5 fluid spacings, or fluid leaks through",
        )?,
        k: if (1..=1000).contains(&b.k) {
            b.k
        } else {
            return Err(c.err("boundary_sampling.k", format!("must be 1..=1000 tries, got {}", b.k)));
        },
        e: c.in_range("boundary_sampling.e", b.e, 1.0, 2.0, "the growth step in Poisson radii")?,
        relaxation: match b.relaxation.as_str() {
            "density_gradient" => Relaxation::DensityGradient,
            "random" => Relaxation::Random,
            "none" => Relaxation::None,
            other => {
                return Err(c.err(
                    "boundary_sampling.relaxation",
                    format!("unknown relaxation `{other}`, expected `density_gradient`, `random` or `none`"),
                ))
            }
        },
        iterations: b.iterations,
        f: c.in_range("boundary_sampling.f", b.f, 0.0, 100.0, "the distance coefficient of Algorithm 2")?,
    };

    let mut bodies: Vec<Body> = Vec::new();
    for (i, b) in raw.bodies.iter().enumerate() {
        let f = format!("bodies[{i}]");
        if bodies.iter().any(|o| o.name == b.name) {
            return Err(c.err(format!("{f}.name"), format!("`{}` is used by another body", b.name)));
        }
        check_entity_name(&b.name).map_err(|why| c.err(format!("{f}.name"), why))?;
        let dir = Path::new(file).parent().unwrap_or(Path::new("."));
        let source = match (&b.shape, &b.urdf) {
            (Some(shape), None) => {
                let shape = match shape {
                    raw::RawShape::Box { size_m } => {
                        for (a, x) in size_m.iter().enumerate() {
                            c.positive(&format!("{f}.shape.size_m[{a}]"), *x)?;
                        }
                        Primitive::Box { size: *size_m }
                    }
                    raw::RawShape::Sphere { radius_m } => {
                        Primitive::Sphere { radius: c.positive(&format!("{f}.shape.radius_m"), *radius_m)? }
                    }
                    raw::RawShape::Cylinder { radius_m, length_m } => Primitive::Cylinder {
                        radius: c.positive(&format!("{f}.shape.radius_m"), *radius_m)?,
                        length: c.positive(&format!("{f}.shape.length_m"), *length_m)?,
                    },
                    raw::RawShape::Capsule { radius_m, length_m } => Primitive::Capsule {
                        radius: c.positive(&format!("{f}.shape.radius_m"), *radius_m)?,
                        length: c.positive(&format!("{f}.shape.length_m"), *length_m)?,
                    },
                };
                let mass = match (b.density_kg_m3, b.mass_kg) {
                    (Some(d), None) => c.positive(&format!("{f}.density_kg_m3"), d)? * shape.volume(),
                    (None, Some(m)) => c.positive(&format!("{f}.mass_kg"), m)?,
                    _ => return Err(c.err(&f, "give exactly one of density_kg_m3 and mass_kg")),
                };
                if b.fixed_root {
                    return Err(c.err(format!("{f}.fixed_root"), "applies to URDF bodies; use dynamic: false"));
                }
                BodySource::Primitive { shape, mass }
            }
            (None, Some(u)) => {
                if b.density_kg_m3.is_some() || b.mass_kg.is_some() {
                    return Err(c.err(&f, "a URDF body takes its masses from the URDF's inertials"));
                }
                let path = dir.join(u);
                if !path.is_file() {
                    return Err(c.err(format!("{f}.urdf"), format!("no such file: {}", path.display())));
                }
                BodySource::Urdf { path, fixed_root: b.fixed_root }
            }
            _ => return Err(c.err(&f, "give exactly one of `shape` and `urdf`")),
        };
        let position = c.finite3(&format!("{f}.position_m"), b.position_m)?;
        for a in 0..3 {
            if position[a] < container.min[a] || position[a] > container.max[a] {
                return Err(c.err(format!("{f}.position_m[{a}]"), "lies outside the container"));
            }
        }
        bodies.push(Body {
            name: b.name.clone(),
            source,
            position,
            rpy: c.finite3(&format!("{f}.rpy_rad"), b.rpy_rad)?,
            dynamic: b.dynamic,
            linear_velocity: c.finite3(&format!("{f}.linear_velocity_m_s"), b.linear_velocity_m_s)?,
            angular_velocity: c.finite3(&format!("{f}.angular_velocity_rad_s"), b.angular_velocity_rad_s)?,
        });
    }

    Ok(Scene {
        name: raw.name.unwrap_or_else(|| default_name.to_string()),
        gravity,
        container,
        fluid_blocks,
        solver: Solver {
            particle_radius: r,
            support_radius_factor: support,
            rest_density: rho0,
            speed_of_sound,
            viscosity_alpha: alpha,
            boundary_friction: friction,
            boundary_adhesion: adhesion,
            tension: s.tension,
            initial_jitter: jitter,
        },
        time_stepping,
        duration,
        seed: raw.seed,
        probes,
        settle,
        boundary_sampling,
        bodies,
        package_paths: raw
            .package_paths
            .iter()
            .map(|p| Path::new(file).parent().unwrap_or(Path::new(".")).join(p))
            .collect(),
    })
}
