//! The node's parameters on the ROS side: declared with their values, checked by
//! [`Config::set`] (the one place parameters are validated) before ros2-client accepts
//! a change, then handed to the physics thread.

use crate::params::{Config, ParamValue, PARAMETERS, READ_ONLY};
use fluidrig_sim::assets::FileRoots;
use fluidrig_sim::scene::Scene;
use ros2_client::{NodeOptions, ParameterValue};

/// Node options declaring every parameter at `config`'s values; a change that passes
/// the checks is sent on `changes`.
pub fn declare(config: &Config, changes: async_channel::Sender<(String, ParamValue)>) -> NodeOptions {
    let checked = std::sync::Mutex::new(config.clone());
    let start = config.clone();
    let mut options = NodeOptions::new().enable_rosout(true).start_parameter_services(true);
    for name in PARAMETERS {
        options = options.declare_parameter(name, to_ros(&config.value(name)));
    }
    options
        .parameter_validator(Box::new(move |name: &str, value: &ParameterValue| {
            // Declaring runs this too, with the start values.
            if READ_ONLY.contains(&name) && from_ros(value) != Some(start.value(name)) {
                return Err(format!("`{name}` is read-only while running; restart with --ros-args -p {name}:=VALUE"));
            }
            let v = from_ros(value).ok_or_else(|| format!("parameter `{name}`: unsupported value {value:?}"))?;
            let mut c = checked.lock().map_err(|_| "internal error".to_string())?;
            let mut next = c.clone();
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
            *c = next;
            Ok(())
        }))
        .parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            if let Some(v) = from_ros(value) {
                let _ = changes.try_send((name.to_string(), v));
            }
            Ok(())
        }))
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
