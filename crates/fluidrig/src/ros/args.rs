//! The ROS 2 command line after `--ros-args`, as `rcl` reads it: parameters
//! (`-p name:=value`, `--param`), parameter files (`--params-file FILE`), remapping
//! rules (`-r from:=to`, `--remap`, with `__ns` and `__node`), and the log level
//! (`--log-level`). ros2-client does not parse these; users expect them to work.
//!
//! Values are YAML scalars as in `ros2 run ... -p`: `true` is a bool, `3` an integer,
//! `3.0` a double, `[1, 2]` an array, anything else a string. A parameter file maps node
//! names (`fluidrig`, `/ns/fluidrig` or the wildcard `/**`) to `ros__parameters`.

use crate::params::ParamValue;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What the command line after `--ros-args` asked for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// Parameters in the order given (files first, in order, then `-p`, as rcl applies
    /// them: a later value wins).
    pub params: BTreeMap<String, ParamValue>,
    /// `-r __ns:=/x`.
    pub namespace: Option<String>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// Other remapping rules, `from` to `to`, in order.
    pub(crate) remaps: Vec<(String, String)>,
    pub log_level: Option<String>,
}

/// A command line the node cannot use, with what and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--ros-args: {0}")]
pub struct RosArgsError(pub String);

impl RosArgs {
    /// Parses the arguments after `--ros-args` (up to an optional `--`) for node
    /// `node` (its default name, for matching parameter files).
    pub fn parse(args: &[String], node: &str) -> Result<RosArgs, RosArgsError> {
        let mut out = RosArgs::default();
        let mut files = Vec::new();
        let mut cli_params = Vec::new();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            let mut value =
                |flag: &str| it.next().cloned().ok_or_else(|| RosArgsError(format!("`{flag}` needs a value after it")));
            match a.as_str() {
                "--" => break,
                "-p" | "--param" => cli_params.push(value(a)?),
                "--params-file" => files.push(PathBuf::from(value(a)?)),
                "-r" | "--remap" => {
                    let rule = value(a)?;
                    let (from, to) = split_rule(&rule, a)?;
                    match from {
                        "__ns" => out.namespace = Some(check_namespace(to)?),
                        "__node" | "__name" => out.node_name = Some(check_name(to, "node name")?.to_string()),
                        _ => out.remaps.push((from.to_string(), to.to_string())),
                    }
                }
                "--log-level" => out.log_level = Some(value(a)?),
                "-e" | "--enclave" => {
                    value(a)?;
                }
                "--ros-args" => {}
                other => {
                    return Err(RosArgsError(format!(
                        "unknown argument `{other}` (this node takes -p NAME:=VALUE, --params-file FILE, \
                         -r FROM:=TO, --log-level LEVEL)"
                    )))
                }
            }
        }
        let name = out.node_name.clone().unwrap_or_else(|| node.to_string());
        let fq = format!("{}/{}", out.namespace.as_deref().unwrap_or("").trim_end_matches('/'), name);
        for f in &files {
            for (k, v) in params_file(f, &name, &fq)? {
                out.params.insert(k, v);
            }
        }
        for rule in cli_params {
            let (k, v) = split_rule(&rule, "-p")?;
            check_name(k, "parameter name")?;
            out.params.insert(k.to_string(), parse_value(v).map_err(|e| RosArgsError(format!("-p {rule}: {e}")))?);
        }
        Ok(out)
    }

    /// The arguments after `--ros-args` in a process's arguments, and the rest.
    pub fn split(args: &[String]) -> (Vec<String>, Vec<String>) {
        match args.iter().position(|a| a == "--ros-args") {
            None => (args.to_vec(), Vec::new()),
            Some(i) => {
                let ros: Vec<String> = args[i + 1..].to_vec();
                // A `--` ends the ROS section; what follows belongs to the program again.
                let end = ros.iter().position(|a| a == "--").unwrap_or(ros.len());
                let mut rest = args[..i].to_vec();
                rest.extend(ros.iter().skip(end + 1).cloned());
                (rest, ros[..end].to_vec())
            }
        }
    }

    /// The fully qualified name of topic or service `name` for this node: relative
    /// names go under the namespace, `~/x` under the node, then the remapping rules
    /// apply (a rule's `from` matches the name as written or fully qualified).
    pub fn resolve(&self, name: &str, node: &str) -> String {
        let ns = self.namespace.as_deref().unwrap_or("/").trim_end_matches('/');
        let node = self.node_name.as_deref().unwrap_or(node);
        let fq = |n: &str| {
            if let Some(rest) = n.strip_prefix("~/") {
                format!("{ns}/{node}/{rest}")
            } else if n.starts_with('/') {
                n.to_string()
            } else {
                format!("{ns}/{n}")
            }
        };
        let full = fq(name);
        for (from, to) in &self.remaps {
            if from == name || fq(from) == full {
                return fq(to);
            }
        }
        full
    }
}

fn split_rule<'a>(rule: &'a str, flag: &str) -> Result<(&'a str, &'a str), RosArgsError> {
    rule.split_once(":=")
        .filter(|(a, _)| !a.is_empty())
        .ok_or_else(|| RosArgsError(format!("`{flag} {rule}`: expected NAME:=VALUE")))
}

fn check_name<'a>(name: &'a str, what: &str) -> Result<&'a str, RosArgsError> {
    let ok = !name.is_empty()
        && !name.starts_with(|c: char| c.is_ascii_digit())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
    if ok {
        Ok(name)
    } else {
        Err(RosArgsError(format!("`{name}` is not a valid {what} (letters, digits, `_` and `.`)")))
    }
}

fn check_namespace(ns: &str) -> Result<String, RosArgsError> {
    let ns = if ns.starts_with('/') { ns.to_string() } else { format!("/{ns}") };
    let ok = ns == "/"
        || ns[1..].trim_end_matches('/').split('/').all(|t| {
            !t.is_empty()
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if ok {
        Ok(ns)
    } else {
        Err(RosArgsError(format!("`{ns}` is not a valid namespace")))
    }
}

/// A parameter value from its command-line text, typed as YAML types it.
pub fn parse_value(text: &str) -> Result<ParamValue, String> {
    let y: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| format!("not a YAML value: {e}"))?;
    from_yaml(&y).ok_or_else(|| format!("`{text}` is not a ROS parameter value (scalar or list of one type)"))
}

fn from_yaml(y: &serde_yaml::Value) -> Option<ParamValue> {
    use serde_yaml::Value as Y;
    Some(match y {
        Y::Bool(b) => ParamValue::Bool(*b),
        Y::Number(n) if n.is_i64() => ParamValue::Integer(n.as_i64()?),
        Y::Number(n) => ParamValue::Double(n.as_f64()?),
        Y::String(s) => ParamValue::String(s.clone()),
        Y::Null => ParamValue::String(String::new()),
        Y::Sequence(items) => {
            if items.iter().all(|i| matches!(i, Y::Bool(_))) {
                ParamValue::BoolArray(items.iter().filter_map(Y::as_bool).collect())
            } else if items.iter().all(|i| i.as_i64().is_some()) {
                ParamValue::IntegerArray(items.iter().filter_map(Y::as_i64).collect())
            } else if items.iter().all(|i| i.as_f64().is_some()) {
                ParamValue::DoubleArray(items.iter().filter_map(Y::as_f64).collect())
            } else if items.iter().all(|i| i.is_string()) {
                ParamValue::StringArray(items.iter().filter_map(|i| i.as_str().map(String::from)).collect())
            } else {
                return None;
            }
        }
        _ => return None,
    })
}

/// The parameters a ROS 2 parameter file gives node `name` (fully qualified `fq`):
/// entries under `/**`, then under the node's own keys, nested groups flattened with
/// dots as rcl does.
pub fn params_file(path: &Path, name: &str, fq: &str) -> Result<Vec<(String, ParamValue)>, RosArgsError> {
    let at = |m: String| RosArgsError(format!("--params-file {}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| at(format!("cannot read it: {e}")))?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| at(format!("not YAML: {e}")))?;
    let top = doc.as_mapping().ok_or_else(|| at("expected a mapping of node names to ros__parameters".into()))?;
    let mut out = Vec::new();
    let keys = ["/**".to_string(), name.to_string(), fq.to_string(), fq.trim_start_matches('/').to_string()];
    for key in keys.iter() {
        let Some(node) = top.get(key.as_str()) else { continue };
        let params =
            node.get("ros__parameters").ok_or_else(|| at(format!("`{key}` has no `ros__parameters` mapping")))?;
        flatten(params, "", &mut out).map_err(|m| at(format!("under `{key}`: {m}")))?;
    }
    Ok(out)
}

fn flatten(v: &serde_yaml::Value, prefix: &str, out: &mut Vec<(String, ParamValue)>) -> Result<(), String> {
    let map = v.as_mapping().ok_or_else(|| format!("`{prefix}` must be a mapping"))?;
    for (k, v) in map {
        let k = k.as_str().ok_or_else(|| format!("a key under `{prefix}` is not a string"))?;
        let name = if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        if v.is_mapping() {
            flatten(v, &name, out)?;
        } else {
            let value = from_yaml(v).ok_or_else(|| format!("`{name}` is not a parameter value"))?;
            out.push((name, value));
        }
    }
    Ok(())
}
