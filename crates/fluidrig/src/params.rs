//! The node's parameters in one place: their names, types, defaults and the checks
//! each value passes (`--ros-args -p`, a parameters file, `ros2 param set` and
//! `simulate --record` all go through [`Config::set`]). Plain data: the ROS side turns
//! these values into `rcl_interfaces` ones.

use crate::msgs::cloud::{CloudLayout, Extra, Oversize};
use fluidrig_sim::budget::Budget;
use std::path::{Path, PathBuf};

/// A parameter value, typed as ROS 2 types them.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
    BoolArray(Vec<bool>),
    IntegerArray(Vec<i64>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
}

/// The scene `run` starts when none is given (relative to the repository).
pub const DEFAULT_SCENE: &str = "config/scenes/dam_break_floating_body_dfsph.yaml";

/// What is wrong with a parameter's value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("parameter `{name}`: expected {want}, got {got}")]
    Bad { name: String, want: &'static str, got: String },
    #[error("parameter `point_fields`: {0}")]
    PointField(String),
    #[error("no parameter `{name}`; the node has {}", PARAMETERS.join(", "))]
    Unknown { name: String },
}

/// The node's parameters, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub scene: PathBuf,
    pub(crate) publish_rate: f64,
    /// `/clock` ticks per simulated second (each step when steps are longer).
    pub(crate) clock_rate: f64,
    pub(crate) point_fields: Vec<Extra>,
    pub(crate) best_effort: bool,
    pub(crate) max_points: usize,
    pub(crate) oversize: Oversize,
    pub(crate) real_time_factor: f64,
    pub(crate) start_paused: bool,
    pub(crate) world_frame: String,
    /// GiB a scene and the bodies spawned into it may take; 0: half the memory available.
    pub(crate) max_memory_gib: f64,
    /// Folders, besides the scene's package paths and AMENT_PREFIX_PATH, under which
    /// spawned URDFs may read files.
    pub(crate) spawn_roots: Vec<PathBuf>,
}

/// Parameter names, in the order they are declared.
pub const PARAMETERS: [&str; 12] = [
    "scene",
    "publish_rate",
    "clock_rate",
    "point_fields",
    "reliability",
    "max_points",
    "oversize",
    "real_time_factor",
    "start_paused",
    "world_frame",
    "max_memory_gib",
    "spawn_roots",
];

/// Parameters that take effect only at start (`spawn_roots` too: any DDS participant
/// can set parameters, and must not widen what the node reads).
pub const READ_ONLY: [&str; 3] = ["reliability", "start_paused", "spawn_roots"];

fn as_f64(v: &ParamValue) -> Option<f64> {
    match v {
        ParamValue::Double(x) => Some(*x),
        ParamValue::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl Config {
    /// Defaults, with `scene` as the scene.
    pub fn defaults(scene: PathBuf) -> Config {
        Config {
            scene,
            publish_rate: 30.0,
            clock_rate: 100.0,
            point_fields: vec![Extra::Speed],
            best_effort: false,
            max_points: 100_000,
            oversize: Oversize::Split,
            real_time_factor: 1.0,
            start_paused: false,
            world_frame: "world".into(),
            max_memory_gib: 0.0,
            spawn_roots: Vec::new(),
        }
    }

    /// Applies one parameter, or says what is wrong with it.
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), ParamError> {
        let bad = |want: &'static str| Err(ParamError::Bad { name: name.to_string(), want, got: format!("{v:?}") });
        match name {
            "scene" => match v {
                ParamValue::String(s) if !s.is_empty() => self.scene = PathBuf::from(s),
                _ => return bad("the path of a scene file"),
            },
            "publish_rate" => match as_f64(v) {
                Some(r) if r.is_finite() && r > 0.0 && r <= 10_000.0 => self.publish_rate = r,
                _ => return bad("frames per simulated second in (0, 10000]"),
            },
            "clock_rate" => match as_f64(v) {
                Some(r) if r.is_finite() && r > 0.0 && r <= 100_000.0 => self.clock_rate = r,
                _ => return bad("/clock messages per simulated second in (0, 100000]"),
            },
            "point_fields" => {
                let names: Vec<String> = match v {
                    ParamValue::StringArray(a) => a.clone(),
                    ParamValue::String(s) => {
                        s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect()
                    }
                    _ => return bad("a list of speed, pressure, density"),
                };
                let mut out = Vec::new();
                for n in names {
                    if ["x", "y", "z"].contains(&n.as_str()) {
                        continue;
                    }
                    let e = Extra::parse(&n).map_err(ParamError::PointField)?;
                    if !out.contains(&e) {
                        out.push(e);
                    }
                }
                self.point_fields = out;
            }
            "reliability" => match v {
                ParamValue::String(s) if s == "reliable" => self.best_effort = false,
                ParamValue::String(s) if s == "best_effort" => self.best_effort = true,
                _ => return bad("`reliable` or `best_effort`"),
            },
            "max_points" => match v {
                ParamValue::Integer(n) if *n >= 1 => self.max_points = *n as usize,
                _ => return bad("a positive number of points per message"),
            },
            "oversize" => match v {
                ParamValue::String(s) if s == "split" => self.oversize = Oversize::Split,
                ParamValue::String(s) if s == "decimate" => self.oversize = Oversize::Decimate,
                _ => return bad("`split` or `decimate`"),
            },
            "real_time_factor" => match as_f64(v) {
                Some(r) if r.is_finite() && r >= 0.0 => self.real_time_factor = r,
                _ => return bad("simulated seconds per wall second, >= 0 (0: as fast as possible)"),
            },
            "start_paused" => match v {
                ParamValue::Bool(b) => self.start_paused = *b,
                _ => return bad("true or false"),
            },
            "world_frame" => match v {
                ParamValue::String(s) if !s.is_empty() && !s.starts_with('/') => self.world_frame = s.clone(),
                _ => return bad("a frame name without a leading `/`"),
            },
            "max_memory_gib" => match as_f64(v) {
                Some(g) if g.is_finite() && g >= 0.0 => self.max_memory_gib = g,
                _ => return bad("GiB >= 0 (0: half the memory available)"),
            },
            "spawn_roots" => match v {
                ParamValue::StringArray(a) if a.iter().all(|p| !p.is_empty()) => {
                    self.spawn_roots = a.iter().map(PathBuf::from).collect()
                }
                ParamValue::String(s) => {
                    self.spawn_roots = s.split(':').filter(|p| !p.is_empty()).map(PathBuf::from).collect()
                }
                // `[]` in a params file has no element to type it by.
                ParamValue::BoolArray(a) if a.is_empty() => self.spawn_roots.clear(),
                ParamValue::IntegerArray(a) if a.is_empty() => self.spawn_roots.clear(),
                ParamValue::DoubleArray(a) if a.is_empty() => self.spawn_roots.clear(),
                _ => return bad("a list of folders (or one string, `:`-separated)"),
            },
            _ => return Err(ParamError::Unknown { name: name.to_string() }),
        }
        Ok(())
    }

    /// The current value of parameter `name`, as declared.
    pub fn value(&self, name: &str) -> ParamValue {
        match name {
            "scene" => ParamValue::String(self.scene.display().to_string()),
            "publish_rate" => ParamValue::Double(self.publish_rate),
            "clock_rate" => ParamValue::Double(self.clock_rate),
            "point_fields" => ParamValue::StringArray(self.point_fields.iter().map(|e| e.name().to_string()).collect()),
            "reliability" => ParamValue::String(if self.best_effort { "best_effort" } else { "reliable" }.into()),
            "max_points" => ParamValue::Integer(self.max_points as i64),
            "oversize" => ParamValue::String(
                match self.oversize {
                    Oversize::Split => "split",
                    Oversize::Decimate => "decimate",
                }
                .into(),
            ),
            "real_time_factor" => ParamValue::Double(self.real_time_factor),
            "start_paused" => ParamValue::Bool(self.start_paused),
            "max_memory_gib" => ParamValue::Double(self.max_memory_gib),
            "spawn_roots" => {
                ParamValue::StringArray(self.spawn_roots.iter().map(|p| p.display().to_string()).collect())
            }
            _ => ParamValue::String(self.world_frame.clone()),
        }
    }

    /// The memory budget of the node's simulation.
    pub fn budget(&self) -> Budget {
        Budget::given(Some(self.max_memory_gib), "parameter max_memory_gib")
    }

    /// How the clouds are packed.
    pub fn layout(&self) -> CloudLayout {
        CloudLayout {
            extras: self.point_fields.clone(),
            frame_id: self.world_frame.clone(),
            max_points: self.max_points,
            oversize: self.oversize,
        }
    }
}

/// The default scene: under the working directory, else in the source tree the binary
/// was built from.
pub fn default_scene() -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENE);
    if here.is_file() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(DEFAULT_SCENE)
    }
}
