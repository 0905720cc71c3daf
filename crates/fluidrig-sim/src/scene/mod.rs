//! Scenes: the YAML file ([`raw`]) and its validated form ([`Scene`]), in SI units.
//!
//! A scene is read once, checked once, and from then on the physics sees only
//! finite, positive, consistent numbers. Every error names the file, the field
//! (as a dotted path such as `solver.particle_radius_m`) and what is wrong.

pub mod raw;
mod validate;

/// Physical ranges of the numbers a scene or a request gives, beyond finiteness (issue
/// 22). Generous: they refuse what no run of this simulator can mean, not what is
/// merely unusual.
pub mod limits {
    /// |gravity|, m/s^2: 100 g.
    pub const GRAVITY: f64 = 1000.0;
    /// Speed of fluid or a body, m/s: far past any flow an SPH step here resolves
    /// (WCSPH's speed of sound is 10x the flow's; beyond 1 km/s the water would be
    /// shock physics).
    pub const SPEED: f64 = 1000.0;
    /// A body's spin, rad/s (about 95,000 rpm).
    pub const SPIN: f64 = 1.0e4;
    /// A scene's duration, s (11.6 days of simulated time).
    pub const DURATION: f64 = 1.0e6;
    /// A settling run before t = 0, s: it damps the lattice start, which takes well
    /// under a second; longer is a run of its own.
    pub const SETTLE: f64 = 10.0;
    /// A probe's sampling rate, Hz.
    pub const RATE: f64 = 1.0e6;

    /// A vector's length, as the limits on speeds, spins and gravity measure it.
    pub fn length(v: &[f64; 3]) -> f64 {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
}

pub use fluidrig_sph::sampling::level_set::Primitive;
pub use fluidrig_sph::sampling::Relaxation;
use fluidrig_sph::time::{Cfl, Stepper};
use fluidrig_sph::wcsph::Density;
use fluidrig_sph::DfsphParams;
pub use raw::Axis;
use raw::RawScene;
use std::path::Path;

/// What was wrong with a scene, and where.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct SceneError {
    /// The scene file (or `<string>` for in-memory text).
    pub(crate) file: String,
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
    pub(crate) open_top: bool,
}

/// A box of fluid and its initial velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidBlock {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub(crate) velocity: [f64; 3],
}

impl FluidBlock {
    /// Particles per axis on a cubic lattice of the given spacing (first particle half a
    /// spacing in from `min`).
    pub fn lattice_counts(&self, spacing: f64) -> [usize; 3] {
        std::array::from_fn(|a| ((self.max[a] - self.min[a]) / spacing + 1e-6).floor().max(0.0) as usize)
    }
}

/// The pressure solver of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Weakly compressible SPH: a stiff equation of state, explicit steps bound by
    /// the speed of sound.
    Wcsph,
    /// Divergence-free SPH: two pressure solves per step, steps bound by the flow.
    Dfsph(DfsphParams),
}

impl Method {
    /// DFSPH with its default settings.
    pub fn dfsph() -> Method {
        Method::Dfsph(DfsphParams::DEFAULT)
    }

    /// Name in scene files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Wcsph => "wcsph",
            Method::Dfsph(_) => "dfsph",
        }
    }
}

/// Validated solver settings. `speed_of_sound` is resolved (never `auto` here); under
/// DFSPH it only scales the artificial viscosity.
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    pub method: Method,
    /// WCSPH's densities: summed (the default) or integrated with density diffusion.
    pub density: Density,
    pub particle_radius: f64,
    pub(crate) support_radius_factor: f64,
    pub rest_density: f64,
    pub speed_of_sound: f64,
    pub viscosity_alpha: f64,
    pub boundary_friction: f64,
    pub(crate) boundary_adhesion: f64,
    /// WCSPH's boundary pressure multiple (`fluidrig_sph::wcsph::DEFAULT_BOUNDARY_PRESSURE`).
    pub boundary_pressure: f64,
    pub(crate) tension: bool,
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
    Pressure {
        point: [f64; 3],
    },
    /// A disc on a tank wall: its centre on the wall's inner surface, the wall's normal
    /// into the fluid (`axis` and `sign`), and its radius.
    WallPressure {
        point: [f64; 3],
        axis: usize,
        sign: f64,
        radius: f64,
    },
    /// A transducer's face: its centre and unit normal into the fluid (in the body's
    /// frame when on a body), its radius, and the body it sits on (`None`: a wall).
    PressureSensor {
        point: [f64; 3],
        normal: [f64; 3],
        radius: f64,
        body: Option<String>,
    },
    WaterHeight {
        xy: [f64; 2],
    },
    SurgeFront {
        axis: Axis,
        min_neighbours: u32,
    },
    FluidStats,
    BodyState {
        body: String,
    },
}

impl ProbeKind {
    /// The `kind` string of the scene file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            ProbeKind::Pressure { .. } => "pressure",
            ProbeKind::WallPressure { .. } => "wall_pressure",
            ProbeKind::PressureSensor { .. } => "pressure_sensor",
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
    pub(crate) settle: Option<Settle>,
    pub(crate) boundary_sampling: BoundarySampling,
    pub bodies: Vec<Body>,
    /// Folders for `package://` URDF paths, resolved against the scene's folder.
    pub(crate) package_paths: Vec<std::path::PathBuf>,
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
    pub(crate) radius_factor: f64,
    pub(crate) k: u32,
    pub(crate) e: f64,
    pub(crate) relaxation: Relaxation,
    pub(crate) iterations: u32,
    pub(crate) f: f64,
}

/// Damped settling before t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    pub(crate) duration: f64,
    pub(crate) damping_time: f64,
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
        validate::validate(raw, file, default_name)
    }

    /// The same scene solved by `method` (DFSPH at its defaults: `Method::dfsph()`): an
    /// adaptive step keeps its bounds dt_min and dt_max and takes the method's CFL
    /// numbers ([`Cfl::DFSPH`] or [`Cfl::GLOBAL`]; individual steps are WCSPH's alone,
    /// so DFSPH takes global ones); a constant step stays. What tests and benchmarks run
    /// both solvers on one scene file with.
    pub fn with_method(&self, method: Method) -> Scene {
        let mut s = self.clone();
        let bounds = |c: Cfl, base: Cfl| Cfl { dt_min: c.dt_min, dt_max: c.dt_max, ..base };
        s.time_stepping = match (method, self.time_stepping) {
            (_, Stepper::Constant { dt }) => Stepper::Constant { dt },
            (Method::Dfsph(_), Stepper::GlobalCfl(c) | Stepper::Individual(c)) => {
                Stepper::GlobalCfl(bounds(c, Cfl::DFSPH))
            }
            (Method::Wcsph, stepper) if self.solver.method == Method::Wcsph => stepper,
            (Method::Wcsph, Stepper::GlobalCfl(c) | Stepper::Individual(c)) => {
                Stepper::GlobalCfl(bounds(c, Cfl::GLOBAL))
            }
        };
        s.solver.method = method;
        if let Method::Dfsph(_) = method {
            // DFSPH sums its densities.
            s.solver.density = Density::Summation;
        }
        s
    }

    /// The same WCSPH scene with its densities found by `density` (continuity density
    /// takes global steps: individual ones become global ones with the same CFL numbers).
    pub fn with_density(&self, density: Density) -> Scene {
        let mut s = self.clone();
        s.solver.density = density;
        if let (Density::Continuity { .. }, Stepper::Individual(c)) = (density, self.time_stepping) {
            s.time_stepping = Stepper::GlobalCfl(c);
        }
        s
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
