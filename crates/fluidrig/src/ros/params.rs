//! The node's parameters on the ROS side: declared with their values, checked by
//! [`Config::set`] (the one place parameters are validated) before ros2-client accepts
//! a change, then handed to the physics thread.

use crate::params::{Config, ParamValue, PARAMETERS, READ_ONLY};
use fluidrig_sim::assets::FileRoots;
use fluidrig_sim::scene::Scene;
use ros2_client::{NodeOptions, ParameterValue};
use std::sync::{Arc, Mutex};

/// The node's parameter values as last accepted, and the checks a new value passes
/// (the validator ros2-client calls, and `set_parameters_atomically`, which checks
/// every value before any is set).
#[derive(Clone)]
pub struct Checker {
    accepted: Arc<Mutex<Config>>,
    start: Arc<Config>,
}

impl Checker {
    /// Whether `value` may be set for `name` now; changes nothing.
    pub fn check(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let start = &self.start;
        // Declaring runs this too, with the start values.
        if READ_ONLY.contains(&name) && from_ros(value) != Some(start.value(name)) {
            return Err(format!("`{name}` is read-only while running; restart with --ros-args -p {name}:=VALUE"));
        }
        let v = from_ros(value).ok_or_else(|| format!("parameter `{name}`: unsupported value {value:?}"))?;
        let mut next = self.accepted.lock().map_err(|_| "internal error".to_string())?.clone();
        next.set(name, &v).map_err(|e| e.to_string())?;
        if name == "scene" {
            // Any participant can set it: only scenes under the start scene's folder,
            // AMENT_PREFIX_PATH's share folders and spawn_roots are read, and a path
            // outside is refused the same way whether or not it exists.
            let start_dir = match start.scene.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => std::path::PathBuf::from("."),
            };
            let roots = FileRoots::with_ament(&[start_dir], &start.spawn_roots);
            if !roots.admits(&next.scene) {
                return Err(format!(
                    "scene `{}` refused: a scene set while running must lie under the start scene's folder, \
                     AMENT_PREFIX_PATH's share folders or spawn_roots",
                    next.scene.display()
                ));
            }
            Scene::load(&next.scene).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// Takes an accepted value.
    fn accept(&self, name: &str, v: &ParamValue) {
        if let Ok(mut c) = self.accepted.lock() {
            let _ = c.set(name, v);
        }
    }
}

/// Node options declaring every parameter at `config`'s values, and the checks a new
/// value passes; a change that passes them is sent on `changes`.
pub fn declare(config: &Config, changes: async_channel::Sender<(String, ParamValue)>) -> (NodeOptions, Checker) {
    let checker = Checker { accepted: Arc::new(Mutex::new(config.clone())), start: Arc::new(config.clone()) };
    // `/rosout` is the node's own writer (see `super::node`), with rcl's QoS.
    let mut options = NodeOptions::new().enable_rosout(false);
    for name in PARAMETERS {
        options = options.declare_parameter(name, to_ros(&config.value(name)));
    }
    let (validator, setter) = (checker.clone(), checker.clone());
    let options = options
        .parameter_validator(Box::new(move |name: &str, value: &ParameterValue| validator.check(name, value)))
        .parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            if let Some(v) = from_ros(value) {
                setter.accept(name, &v);
                let _ = changes.try_send((name.to_string(), v));
            }
            Ok(())
        }));
    (options, checker)
}

fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(x) => ParameterValue::Double(*x),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
        ParamValue::BoolArray(a) => ParameterValue::BooleanArray(a.clone()),
        ParamValue::IntegerArray(a) => ParameterValue::IntegerArray(a.clone()),
        ParamValue::DoubleArray(a) => ParameterValue::DoubleArray(a.clone()),
        ParamValue::StringArray(a) => ParameterValue::StringArray(a.clone()),
    }
}

fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(x) => ParamValue::Double(*x),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::BooleanArray(a) => ParamValue::BoolArray(a.clone()),
        ParameterValue::IntegerArray(a) => ParamValue::IntegerArray(a.clone()),
        ParameterValue::DoubleArray(a) => ParamValue::DoubleArray(a.clone()),
        ParameterValue::StringArray(a) => ParamValue::StringArray(a.clone()),
        ParameterValue::NotSet | ParameterValue::ByteArray(_) => return None,
    })
}
