//! Message definitions of the recorded types, as the `ros2msg` schema encoding wants
//! them: the type's own fields, then every type it uses, each once, in the order first
//! met (depth first), each after a line of 80 `=` and a `MSG: pkg/Type` line.
//!
//! The field lists are those of the ROS 2 (Jazzy, Kilted) interfaces, written without
//! comments.

/// `pkg/Type` and its definition.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    (
        "sensor_msgs/PointField",
        "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\n\
         uint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\nuint32 count\n",
    ),
    (
        "sensor_msgs/PointCloud2",
        "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n\
         bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n",
    ),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
    ("geometry_msgs/PoseArray", "std_msgs/Header header\ngeometry_msgs/Pose[] poses\n"),
    ("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    ),
    ("tf2_msgs/TFMessage", "geometry_msgs/TransformStamped[] transforms\n"),
    ("rosgraph_msgs/Clock", "builtin_interfaces/Time clock\n"),
];

/// `pkg/msg/Type` or `pkg/Type` to `pkg/Type`.
fn short(ros_type: &str) -> String {
    ros_type.replace("/msg/", "/")
}

fn definition(short_type: &str) -> Option<&'static str> {
    DEFINITIONS.iter().find(|(n, _)| *n == short_type).map(|(_, d)| *d)
}

/// A field line's type, without array brackets, when it names another message.
fn nested_type(line: &str) -> Option<&str> {
    let ty = line.split_whitespace().next()?;
    if line.contains('=') && !ty.contains('/') {
        return None; // a constant
    }
    let ty = ty.split('[').next()?;
    ty.contains('/').then_some(ty)
}

/// The schema text of a recorded type (`sensor_msgs/msg/PointCloud2`); `None` for a type
/// fluidrig does not record.
pub fn schema_text(ros_type: &str) -> Option<String> {
    let root = short(ros_type);
    let mut out = definition(&root)?.to_string();
    let mut seen = vec![root.clone()];
    let mut stack: Vec<String> = nested_in(&root).into_iter().rev().collect();
    while let Some(t) = stack.pop() {
        if seen.contains(&t) {
            continue;
        }
        let d = definition(&t)?;
        out.push_str(&"=".repeat(80));
        out.push_str(&format!("\nMSG: {t}\n{d}"));
        seen.push(t.clone());
        for n in nested_in(&t).into_iter().rev() {
            stack.push(n);
        }
    }
    Some(out)
}

fn nested_in(short_type: &str) -> Vec<String> {
    definition(short_type).map(|d| d.lines().filter_map(nested_type).map(str::to_string).collect()).unwrap_or_default()
}

/// A field's type id in `type_description_interfaces/FieldType`.
fn type_id(base: &str) -> Option<u8> {
    Some(match base {
        "int8" => 2,
        "uint8" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "char" => 13,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        _ => return None,
    })
}

/// `pkg/Type` to `pkg/msg/Type`.
fn long(short_type: &str) -> String {
    match short_type.split_once('/') {
        Some((p, t)) => format!("{p}/msg/{t}"),
        None => short_type.to_string(),
    }
}

/// A JSON string literal as Python's `json.dumps` writes it (ASCII names only here).
fn json_str(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The type's `IndividualTypeDescription` as the hashed JSON.
fn type_description_json(short_type: &str) -> Option<String> {
    let mut fields = Vec::new();
    for line in definition(short_type)?.lines() {
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else { continue };
        if line.contains('=') {
            continue; // a constant
        }
        // Only unbounded sequences (`T[]`) occur in the recorded types.
        let (base, increment) = match ty.strip_suffix("[]") {
            Some(b) => (b, 144),
            None => (ty, 0),
        };
        let (id, nested) = match type_id(base) {
            Some(id) => (id as u32, String::new()),
            None if base.contains('/') => (1, long(base)),
            None => return None,
        };
        fields.push(format!(
            "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": 0, \"string_capacity\": 0, \
             \"nested_type_name\": {}}}}}",
            json_str(name),
            id + increment,
            json_str(&nested)
        ));
    }
    Some(format!("{{\"type_name\": {}, \"fields\": [{}]}}", json_str(&long(short_type)), fields.join(", ")))
}

/// The type's RIHS01 hash (REP 2016: SHA-256 of the JSON of its type description and
/// those of every type it references, sorted by name), as rosbag2 records it in
/// `type_description_hash`.
pub fn type_hash(ros_type: &str) -> Option<String> {
    use sha2::Digest;
    let root = short(ros_type);
    let text = schema_text(ros_type)?;
    let mut referenced: Vec<String> =
        text.lines().filter_map(|l| l.strip_prefix("MSG: ")).map(str::to_string).collect();
    referenced.sort_by_key(|t| long(t));
    let refs: Option<Vec<String>> = referenced.iter().map(|t| type_description_json(t)).collect();
    let json = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        type_description_json(&root)?,
        refs?.join(", ")
    );
    let digest = sha2::Sha256::digest(json.as_bytes());
    Some(format!("RIHS01_{}", digest.iter().map(|b| format!("{b:02x}")).collect::<String>()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_recorded_type_has_a_closed_schema() {
        for t in crate::msgs::topics::Topic::ALL {
            let text = schema_text(&t.ros_type()).unwrap_or_else(|| panic!("{} has no schema", t.ros_type()));
            // Every nested type used is defined in the text, once.
            for line in text.lines() {
                if let Some(n) = nested_type(line) {
                    assert_eq!(text.matches(&format!("MSG: {n}\n")).count(), 1, "{n} in {}", t.ros_type());
                }
            }
        }
    }

    #[test]
    fn dependencies_follow_in_depth_first_order() {
        let text = schema_text("sensor_msgs/msg/PointCloud2").expect("defined");
        let order: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(order, ["std_msgs/Header", "builtin_interfaces/Time", "sensor_msgs/PointField"]);
        assert!(schema_text("std_msgs/msg/String").is_none());
    }
}
