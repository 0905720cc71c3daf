//! What ros2-client's `Spinner` would do for the node, done here instead: the six
//! `rcl_interfaces` parameter services. The spinner also subscribes to `/clock` as
//! `builtin_interfaces/msg/Time` (for a node that reads simulated time), so with it the
//! graph shows two types on `/clock`, and `ros2 topic echo /clock` and `ros2 bag record`
//! refuse the topic. fluidrig is the clock: it needs no such reader, so it runs no
//! spinner. What else the spinner keeps needs no replacement here: the node's entities
//! reach the ROS graph when they are created (ros2-client publishes
//! `ros_discovery_info` then), and whether a topic has subscribers is read from DDS
//! discovery ([`super::publishers`]).
//!
//! Parameter changes go through the node's own store (`Node::set_parameter`), so the
//! validator and set action of [`super::params::declare`] run and `/parameter_events`
//! is published, as with the spinner.

use super::params::Checker;
use super::services::serve;
use ros2_client::parameters::{raw, ParameterDescriptor};
use ros2_client::qos::History;
use ros2_client::rcl_interfaces::*;
use ros2_client::{Message, Name, Node, Parameter, ParameterValue, QosProfile, Server, ServiceMapping};
use std::cell::RefCell;

/// The node's parameter services under its own name (`/NODE/get_parameters`, ...).
pub struct ParameterServers {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

/// One parameter server `FQN/SERVICE` of type `rcl_interfaces/TYPE`, with the QoS of
/// rclcpp's parameter services (reliable, volatile, keep last).
fn server<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    mapping: ServiceMapping,
    fqn: &str,
    (service, ty): (&str, &str),
) -> anyhow::Result<Server<Req, Resp>> {
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 100 });
    let name = Name::new(fqn, service).map_err(|e| anyhow::anyhow!("service {fqn}/{service}: {e:?}"));
    super::services::server(node, mapping, &qos, name, ("rcl_interfaces", ty))
}

impl ParameterServers {
    /// Creates the six servers under the node's fully qualified name.
    pub fn create(node: &mut Node, mapping: ServiceMapping) -> anyhow::Result<ParameterServers> {
        let fqn = node.fully_qualified_name();
        Ok(ParameterServers {
            get: server(node, mapping, &fqn, ("get_parameters", "GetParameters"))?,
            get_types: server(node, mapping, &fqn, ("get_parameter_types", "GetParameterTypes"))?,
            set: server(node, mapping, &fqn, ("set_parameters", "SetParameters"))?,
            set_atomically: server(node, mapping, &fqn, ("set_parameters_atomically", "SetParametersAtomically"))?,
            list: server(node, mapping, &fqn, ("list_parameters", "ListParameters"))?,
            describe: server(node, mapping, &fqn, ("describe_parameters", "DescribeParameters"))?,
        })
    }

    /// Answers the parameter services until the node stops.
    pub async fn serve(&self, node: &RefCell<Node>, checker: &Checker) {
        let set_one = |p: raw::Parameter| -> raw::SetParametersResult {
            let Parameter { name, value } = Parameter::from(p);
            node.borrow().set_parameter(&name, value).into()
        };
        futures::join!(
            serve("get_parameters", &self.get, |r: GetParametersRequest| async move {
                let values = r
                    .names
                    .iter()
                    .map(|n| {
                        raw::ParameterValue::from(node.borrow().get_parameter(n).unwrap_or(ParameterValue::NotSet))
                    })
                    .collect();
                GetParametersResponse { values }
            }),
            serve("get_parameter_types", &self.get_types, |r: GetParameterTypesRequest| async move {
                let values = r
                    .names
                    .iter()
                    .map(|n| {
                        ParameterValue::to_parameter_type_raw(
                            &node.borrow().get_parameter(n).unwrap_or(ParameterValue::NotSet),
                        )
                    })
                    .collect();
                GetParameterTypesResponse { values }
            }),
            serve("set_parameters", &self.set, |r: SetParametersRequest| async move {
                SetParametersResponse { results: r.parameter.into_iter().map(set_one).collect() }
            }),
            serve("set_parameters_atomically", &self.set_atomically, |r: SetParametersRequest| async move {
                // Every value is checked before any is set.
                let checked = r.parameter.iter().try_for_each(|p| {
                    let p = Parameter::from(p.clone());
                    if node.borrow().has_parameter(&p.name) {
                        checker.check(&p.name, &p.value)
                    } else {
                        Err(format!("no parameter `{}`", p.name))
                    }
                });
                let result = match checked {
                    Err(e) => Err(e).into(),
                    Ok(()) => r
                        .parameter
                        .into_iter()
                        .map(set_one)
                        .find(|res| !res.successful)
                        .unwrap_or_else(|| Ok(()).into()),
                };
                SetParametersAtomicallyResponse { result }
            }),
            serve("list_parameters", &self.list, |r: ListParametersRequest| async move {
                ListParametersResponse { result: list(&node.borrow().list_parameters(), &r.prefixes, r.depth) }
            }),
            serve("describe_parameters", &self.describe, |r: DescribeParametersRequest| async move {
                let values = r
                    .names
                    .iter()
                    .map(|n| {
                        let d = match node.borrow().get_parameter(n) {
                            Some(v) => ParameterDescriptor::from_value(n, &v),
                            None => ParameterDescriptor::unknown(n),
                        };
                        raw::ParameterDescriptor::from(d)
                    })
                    .collect();
                DescribeParametersResponse { values }
            }),
        );
    }
}

/// `ListParameters` as rclcpp answers it: without prefixes, the names with fewer than
/// `depth` dots (0: any); with prefixes, the names equal to one, or under one with
/// fewer than `depth` dots after the prefix (its separator counted, as rclcpp does);
/// and the namespaces (up to the last dot) of those listed.
fn list(names: &[String], prefixes: &[String], depth: u64) -> ListParametersResult {
    let within = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let mut out = ListParametersResult { names: vec![], prefixes: vec![] };
    for name in names {
        let listed = if prefixes.is_empty() {
            within(name)
        } else {
            prefixes
                .iter()
                .any(|p| name == p || name.strip_prefix(p.as_str()).filter(|r| r.starts_with('.')).is_some_and(within))
        };
        if listed {
            out.names.push(name.clone());
            if let Some((ns, _)) = name.rsplit_once('.') {
                if !out.prefixes.iter().any(|p| p == ns) {
                    out.prefixes.push(ns.to_string());
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::list;

    #[test]
    fn lists_as_rclcpp_does() {
        let names: Vec<String> = ["a", "b.c", "b.d.e", "f"].iter().map(|s| s.to_string()).collect();
        let all = list(&names, &[], 0);
        assert_eq!(all.names, names);
        assert_eq!(all.prefixes, vec!["b".to_string(), "b.d".to_string()]);
        assert_eq!(list(&names, &[], 1).names, vec!["a", "f"]);
        assert!(list(&names, &["b".to_string()], 1).names.is_empty());
        assert_eq!(list(&names, &["b".to_string()], 2).names, vec!["b.c"]);
        assert_eq!(list(&names, &["a".to_string()], 1).names, vec!["a"]);
        assert_eq!(list(&names, &["b".to_string()], 0).names, vec!["b.c", "b.d.e"]);
    }
}
