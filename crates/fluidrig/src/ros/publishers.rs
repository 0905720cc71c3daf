//! The node's publishers, and one frame published on them: its messages made from
//! the frame's snapshot, the clouds packed only when someone subscribes.

use super::args::RosArgs;
use super::dds::create_publisher;
use crate::app::Frame;
use crate::msgs::cloud::{PointCloud2, Time};
use crate::msgs::topics::{FrameMessages, Qos, Topic};
use crate::msgs::{Clock, PoseArray, TfMessage};
use ros2_client::{Node, Publisher};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The publishers of the node's topics.
pub struct Publishers {
    cloud: Publisher<PointCloud2>,
    poses: Publisher<PoseArray>,
    tf: Publisher<TfMessage>,
    tf_static: Publisher<TfMessage>,
    clock: Publisher<Clock>,
    /// The cloud's topic, resolved: whether it has subscribers is read from DDS
    /// discovery (the node runs no ros2-client spinner to count matched readers).
    cloud_topic: String,
    /// Clouds the writer would not take (a reliable subscriber that stopped reading).
    cloud_failures: AtomicU64,
}

impl Publishers {
    pub fn create(node: &mut Node, ros: &RosArgs, node_name: &str, best_effort: bool) -> anyhow::Result<Publishers> {
        let make = |t: Topic| -> (String, (&'static str, &'static str), Qos) {
            (ros.resolve(t.name(), node_name), t.type_parts(), t.qos(best_effort))
        };
        let (cloud_topic, ty, q) = make(Topic::Cloud);
        let cloud = create_publisher(node, &cloud_topic, ty, q)?;
        let (n, ty, q) = make(Topic::Poses);
        let poses = create_publisher(node, &n, ty, q)?;
        let (n, ty, q) = make(Topic::Tf);
        let tf = create_publisher(node, &n, ty, q)?;
        let (n, ty, q) = make(Topic::TfStatic);
        let tf_static = create_publisher(node, &n, ty, q)?;
        let (n, ty, q) = make(Topic::Clock);
        let clock = create_publisher(node, &n, ty, q)?;
        Ok(Publishers { cloud, poses, tf, tf_static, clock, cloud_topic, cloud_failures: AtomicU64::new(0) })
    }

    /// Publishes one frame; its clouds are packed only when someone subscribes to them.
    /// Returns the clouds sent.
    pub fn publish(&self, node: &Node, f: &Frame, want_cloud: &AtomicBool) -> u64 {
        let subscribed = node.subscription_count(&self.cloud_topic) > 0;
        want_cloud.store(subscribed, Ordering::Relaxed);
        let m = FrameMessages::of(&f.snapshot, subscribed.then_some(&f.layout), &f.layout.frame_id, f.bodies_changed);
        let mut sent = 0;
        for c in m.clouds {
            match self.cloud.publish(c) {
                Ok(()) => sent += 1,
                Err(e) => {
                    // Said without the message (a cloud's bytes), and not for every one:
                    // the first, then each time the count doubles.
                    let n = self.cloud_failures.fetch_add(1, Ordering::Relaxed) + 1;
                    if n.is_power_of_two() {
                        eprintln!("fluidrig: fluid/particles: a cloud was not sent ({e}); {n} so far");
                    }
                }
            }
        }
        let _ = self.poses.publish(m.poses);
        if let Some(tf) = m.tf {
            let _ = self.tf.publish(tf);
        }
        if let Some(tf) = m.tf_static {
            let _ = self.tf_static.publish(tf);
        }
        sent
    }

    /// Publishes simulated time `t` on `/clock`.
    pub fn publish_clock(&self, t: f64) {
        let _ = self.clock.publish(Clock { clock: Time::from_secs(t) });
    }
}
