//! Talking DDS through ros2-client: the context on `ROS_DOMAIN_ID` and the publishers
//! with the QoS fluidrig offers (used by the node and by `replay`).

use crate::error::input_error;
use crate::msgs::topics::Qos;
use anyhow::anyhow;
use ros2_client::{Context, MessageTypeName, Name, Publisher};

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
