//! Talking DDS through ros2-client: the context on `ROS_DOMAIN_ID` and the publishers
//! with the QoS fluidrig offers (used by the node and by `replay`).

use crate::error::input_error;
use crate::msgs::topics::Qos;
use anyhow::anyhow;
use ros2_client::{Context, MessageTypeName, Name, Publisher, ServiceMapping};

/// The ros2-client profile of a publisher's QoS.
pub fn qos_profile(q: &Qos) -> ros2_client::QosProfile {
    use ros2_client::qos::{Durability, History, Reliability, WhenFull};
    ros2_client::QosProfile {
        reliability: if q.reliable {
            Reliability::Reliable { when_full: WhenFull::DEFAULT }
        } else {
            Reliability::BestEffort
        },
        durability: if q.transient_local { Durability::TransientLocal } else { Durability::Volatile },
        history: History::KeepLast { depth: q.depth },
        ..ros2_client::QosProfile::publisher_default()
    }
}

/// `ROS_DOMAIN_ID`, 0 when unset.
pub fn domain_id() -> anyhow::Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(input_error(format!("ROS_DOMAIN_ID: expected 0..=232, got `{s}`"))),
        },
    }
}

/// A ROS 2 context on `ROS_DOMAIN_ID`: DDS on loopback only when FLUIDRIG_LOOPBACK_ONLY
/// is set, otherwise on every interface, as ROS 2 does.
pub fn ros_context() -> anyhow::Result<(Context, u16)> {
    let domain = domain_id()?;
    let mut dp = ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain);
    if std::env::var_os("FLUIDRIG_LOOPBACK_ONLY").is_some() {
        dp = dp.with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])]);
    }
    let dp = dp.build().map_err(|e| anyhow!("cannot start DDS on domain {domain}: {e:?}"))?;
    let ctx = Context::from_domain_participant(dp).map_err(|e| anyhow!("cannot start ROS 2: {e:?}"))?;
    Ok((ctx, domain))
}

/// A publisher of `pkg/msg/Type` on the fully resolved topic `name`, offering `qos`.
pub fn create_publisher<M: serde::Serialize>(
    node: &mut ros2_client::Node,
    name: &str,
    (pkg, ty): (&str, &str),
    qos: Qos,
) -> anyhow::Result<Publisher<M>> {
    let n = Name::parse(name).map_err(|e| anyhow!("topic name `{name}`: {e:?}"))?;
    let q = qos_profile(&qos);
    let t = node.create_topic(&n, MessageTypeName::new(pkg, ty), &q).map_err(|e| anyhow!("topic {name}: {e:?}"))?;
    node.create_publisher::<M>(&t, Some(q)).map_err(|e| anyhow!("publisher {name}: {e:?}"))
}

/// How services map onto DDS topics, from `RMW_IMPLEMENTATION` as ROS 2 reads it
/// (unset: Fast DDS, ROS 2's default), or why this middleware cannot be served.
pub fn service_mapping() -> anyhow::Result<(ServiceMapping, String)> {
    let rmw = std::env::var("RMW_IMPLEMENTATION").unwrap_or_default();
    mapping_for(rmw.trim()).map_err(input_error)
}

/// The service mapping of ROS 2 middleware `rmw` ("" for the default).
pub fn mapping_for(rmw: &str) -> Result<(ServiceMapping, String), String> {
    match rmw {
        "" => Ok((ServiceMapping::Enhanced, "rmw_fastrtps_cpp (the default)".into())),
        "rmw_fastrtps_cpp" | "rmw_fastrtps_dynamic_cpp" => Ok((ServiceMapping::Enhanced, rmw.into())),
        "rmw_cyclonedds_cpp" => Ok((ServiceMapping::Cyclone, rmw.into())),
        "rmw_connextdds" => Ok((
            ServiceMapping::Enhanced,
            "rmw_connextdds (its peers need RMW_CONNEXT_REQUEST_REPLY_MAPPING=extended)".into(),
        )),
        "rmw_zenoh_cpp" => Err("RMW_IMPLEMENTATION=rmw_zenoh_cpp: fluidrig speaks DDS (RustDDS), and Zenoh \
             peers do not see DDS participants; run the other nodes on rmw_fastrtps_cpp or rmw_cyclonedds_cpp, \
             or bridge with zenoh-bridge-ros2dds"
            .into()),
        other => Err(format!(
            "RMW_IMPLEMENTATION={other}: not a middleware fluidrig can serve; it speaks DDS with the service \
             mappings of rmw_fastrtps_cpp, rmw_fastrtps_dynamic_cpp, rmw_cyclonedds_cpp and rmw_connextdds"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::mapping_for;
    use ros2_client::ServiceMapping;

    #[test]
    fn the_service_mapping_follows_rmw_implementation() {
        assert_eq!(mapping_for("").map(|m| m.0), Ok(ServiceMapping::Enhanced));
        assert_eq!(mapping_for("rmw_fastrtps_cpp").map(|m| m.0), Ok(ServiceMapping::Enhanced));
        assert_eq!(mapping_for("rmw_cyclonedds_cpp").map(|m| m.0), Ok(ServiceMapping::Cyclone));
        let zenoh = mapping_for("rmw_zenoh_cpp").unwrap_err();
        assert!(zenoh.contains("rmw_zenoh_cpp") && zenoh.contains("DDS"), "{zenoh}");
        let other = mapping_for("rmw_foo").unwrap_err();
        assert!(other.contains("rmw_foo") && other.contains("rmw_cyclonedds_cpp"), "{other}");
    }
}
