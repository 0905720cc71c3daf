//! The shipped `simulation_interfaces` ament package (interfaces/simulation_interfaces):
//! every interface file is well formed ROS IDL, refers only to types that exist, is
//! listed in CMakeLists.txt, and has the result codes the node answers with.

mod common;
use common::repo_path;
use std::collections::BTreeSet;

const PRIMITIVES: [&str; 15] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64",
    "uint64", "string", "wstring",
];

struct Package {
    files: Vec<(String, String)>,
    cmake: String,
    deps: BTreeSet<String>,
}

fn package() -> Package {
    let root = repo_path("interfaces/simulation_interfaces");
    let mut files = Vec::new();
    for dir in ["msg", "srv", "action"] {
        for e in std::fs::read_dir(root.join(dir)).expect("interface folder") {
            let p = e.expect("entry").path();
            let rel = format!("{dir}/{}", p.file_name().and_then(|n| n.to_str()).expect("name"));
            files.push((rel, std::fs::read_to_string(&p).expect("read")));
        }
    }
    files.sort();
    let cmake = std::fs::read_to_string(root.join("CMakeLists.txt")).expect("CMakeLists.txt");
    let xml = std::fs::read_to_string(root.join("package.xml")).expect("package.xml");
    let deps = xml
        .lines()
        .filter_map(|l| l.trim().strip_prefix("<depend>").and_then(|r| r.strip_suffix("</depend>")))
        .map(String::from)
        .collect();
    Package { files, cmake, deps }
}

/// Checks one line of a .msg/.srv/.action section: a constant, or a field with an
/// optional default.
fn check_line(line: &str, file: &str, own: &BTreeSet<String>, deps: &BTreeSet<String>) -> Result<(), String> {
    let (decl, value) = match line.split_once('=') {
        Some((d, v)) => (d.trim(), Some(v.trim())),
        None => (line, None),
    };
    let mut parts = decl.split_whitespace();
    let (ty, name) = (parts.next().ok_or("empty")?, parts.next().ok_or(format!("`{line}`: no field name"))?);
    // A field may carry a default value after its name (`uint64 steps 1`).
    let default = if value.is_none() { parts.next() } else { None };
    let base = ty.split('[').next().unwrap_or(ty);
    let known = PRIMITIVES.contains(&base)
        || own.contains(base)
        || base
            .split_once('/')
            .is_some_and(|(pkg, t)| deps.contains(pkg) && t.chars().next().is_some_and(char::is_uppercase));
    if !known {
        return Err(format!(
            "{file}: `{ty}` is neither a primitive, a type of this package, nor of a declared dependency"
        ));
    }
    if value.is_some() && !name.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_') {
        return Err(format!("{file}: constant `{name}` must be upper case"));
    }
    if value.is_none() && !name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') {
        return Err(format!("{file}: field `{name}` must be lower case"));
    }
    if let Some(v) = value.or(default) {
        let ok = match base {
            "uint8" => v.parse::<u8>().is_ok(),
            "uint16" => v.parse::<u16>().is_ok(),
            "int32" => v.parse::<i32>().is_ok(),
            "string" => true,
            "uint64" => v.parse::<u64>().is_ok(),
            "bool" => v == "true" || v == "false",
            _ => v.parse::<f64>().is_ok(),
        };
        if !ok {
            return Err(format!("{file}: `{v}` does not fit {base} ({name})"));
        }
    }
    Ok(())
}

#[test]
fn every_interface_is_well_formed_and_built() {
    let pkg = package();
    let own: BTreeSet<String> = pkg
        .files
        .iter()
        .filter_map(|(f, _)| f.strip_prefix("msg/").and_then(|n| n.strip_suffix(".msg")).map(String::from))
        .collect();
    assert_eq!(pkg.files.iter().filter(|(f, _)| f.ends_with(".msg")).count(), 15, "15 messages");
    assert_eq!(pkg.files.iter().filter(|(f, _)| f.ends_with(".srv")).count(), 22, "22 services");
    assert_eq!(pkg.files.iter().filter(|(f, _)| f.ends_with(".action")).count(), 1, "1 action");
    for dep in ["geometry_msgs", "std_msgs", "builtin_interfaces"] {
        assert!(pkg.deps.contains(dep), "package.xml depends on {dep}");
    }
    for (file, text) in &pkg.files {
        assert!(pkg.cmake.contains(&format!("\"{file}\"")), "{file} is listed in CMakeLists.txt");
        let separators = text.lines().filter(|l| l.trim() == "---").count();
        let want = if file.ends_with(".msg") {
            0
        } else if file.ends_with(".srv") {
            1
        } else {
            2
        };
        assert_eq!(separators, want, "{file}: sections");
        // Comments run from `#` to the end of a line (no string constant here holds one).
        let code = text.lines().map(|l| l.split('#').next().unwrap_or("").trim());
        for line in code.filter(|l| !l.is_empty() && *l != "---") {
            check_line(line, file, &own, &pkg.deps).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    let listed = pkg.cmake.matches(".msg\"").count()
        + pkg.cmake.matches(".srv\"").count()
        + pkg.cmake.matches(".action\"").count();
    assert_eq!(listed, pkg.files.len(), "CMakeLists.txt lists no file that is missing");
}

#[test]
fn the_result_codes_the_node_answers_with_exist() {
    let pkg = package();
    let text = |f: &str| pkg.files.iter().find(|(n, _)| n == f).map(|(_, t)| t.clone()).unwrap_or_default();
    let result = text("msg/Result.msg");
    for code in ["RESULT_OK = 1", "RESULT_NOT_FOUND = 2", "RESULT_INCORRECT_STATE = 3", "RESULT_OPERATION_FAILED = 4"] {
        let (name, value) = code.split_once(" = ").expect("code");
        assert!(
            result.lines().any(|l| l.split_whitespace().nth(1) == Some(name) && l.trim_end().ends_with(value)),
            "Result.msg has {code}"
        );
    }
    let spawn = text("srv/SpawnEntity.srv");
    for code in ["NAME_NOT_UNIQUE", "RESOURCE_PARSE_ERROR", "INVALID_POSE"] {
        assert!(spawn.contains(code), "SpawnEntity.srv has {code}");
    }
    for srv in [
        "StepSimulation",
        "ResetSimulation",
        "SetSimulationState",
        "GetEntityState",
        "SetEntityState",
        "DeleteEntity",
        "GetEntities",
        "GetSimulatorFeatures",
        "GetSimulationState",
    ] {
        assert!(!text(&format!("srv/{srv}.srv")).is_empty(), "{srv}.srv is shipped");
    }
}
