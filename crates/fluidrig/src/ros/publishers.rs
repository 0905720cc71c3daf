//! The node's publishers, and one frame published on them: its messages made from
//! the frame's snapshot, the clouds packed only when someone subscribes. A URDF
//! entity gets two topics of its own while it exists, `ENTITY/robot_description`
//! (latched) and `ENTITY/joint_states`.

use super::args::RosArgs;
use super::dds::create_publisher;
use crate::app::Frame;
use crate::msgs::cloud::{PointCloud2, Time};
use crate::msgs::topics::{FrameMessages, Qos, Topic};
use crate::msgs::{Clock, JointState, PoseArray, StringMsg, TfMessage};
use ros2_client::{Node, Publisher};
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The topics of one URDF entity, and the URDF last sent.
struct EntityTopics {
    description: Publisher<StringMsg>,
    joint_states: Publisher<JointState>,
    sent: String,
}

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
    /// Per URDF entity, its own topics (made on the entity's first frame, dropped with it).
    entities: RefCell<HashMap<String, EntityTopics>>,
    /// How relative names resolve (namespace, remaps) and the node's name.
    ros: RosArgs,
    node_name: String,
    /// The last frame's `/tf` stamp: a frame at the same simulated time (a body placed
    /// while paused) is stamped a nanosecond later, else tf2 listeners drop it as
    /// repeated data and keep the old pose.
    last_tf: RefCell<Option<Time>>,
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
        Ok(Publishers {
            cloud,
            poses,
            tf,
            tf_static,
            clock,
            cloud_topic,
            cloud_failures: AtomicU64::new(0),
            entities: RefCell::default(),
            ros: ros.clone(),
            node_name: node_name.to_string(),
            last_tf: RefCell::new(None),
        })
    }

    /// Publishes one frame; its clouds are packed only when someone subscribes to them.
    /// Returns the clouds sent. The node is borrowed mutably only to make or drop an
    /// entity's topics, never across an await.
    pub fn publish(&self, node: &RefCell<Node>, f: &Frame, want_cloud: &AtomicBool) -> u64 {
        let subscribed = node.borrow().subscription_count(&self.cloud_topic) > 0;
        want_cloud.store(subscribed, Ordering::Relaxed);
        let mut m =
            FrameMessages::of(&f.snapshot, subscribed.then_some(&f.layout), &f.layout.frame_id, f.bodies_changed);
        let mut sent = 0;
        for c in std::mem::take(&mut m.clouds) {
            match self.cloud.publish(c) {
                Ok(()) => sent += 1,
                Err(e) => {
                    // Said without the message (a cloud's bytes), and not for every one:
                    // the first, then each time the count doubles.
                    let n = self.cloud_failures.fetch_add(1, Ordering::Relaxed) + 1;
                    if n.is_power_of_two() {
                        crate::warn!("fluid/particles: a cloud was not sent ({e}); {n} so far");
                    }
                }
            }
        }
        let _ = self.poses.publish(m.poses);
        let stamp = self.stamp(m.clock.clock);
        if let Some(mut tf) = m.tf {
            for t in &mut tf.transforms {
                t.header.stamp = stamp;
            }
            let _ = self.tf.publish(tf);
        }
        if let Some(tf) = m.tf_static {
            let _ = self.tf_static.publish(tf);
        }
        if f.bodies_changed {
            self.update_entities(node, &m.descriptions);
        }
        let entities = self.entities.borrow();
        for (entity, mut js) in m.joint_states {
            if let Some(t) = entities.get(&entity) {
                js.header.stamp = stamp;
                let _ = t.joint_states.publish(js);
            }
        }
        sent
    }

    /// The stamp of a frame's `/tf` and joint states: its time, or a nanosecond after
    /// the last frame's when that is not earlier (a frame at the same simulated time).
    /// After a reset time goes back, and so does the stamp.
    fn stamp(&self, t: Time) -> Time {
        let mut last = self.last_tf.borrow_mut();
        let stamp = match *last {
            Some(l) if t.nanos() <= l.nanos() && t.nanos() + 1_000_000 > l.nanos() => Time::from_nanos(l.nanos() + 1),
            _ => t,
        };
        *last = Some(stamp);
        stamp
    }

    /// Makes the topics of entities new since the last change (and sends their URDF),
    /// sends a URDF that changed (an entity deleted and spawned again) and drops the
    /// topics of entities that are gone.
    fn update_entities(&self, node: &RefCell<Node>, descriptions: &[(String, String)]) {
        let mut entities = self.entities.borrow_mut();
        entities.retain(|name, _| descriptions.iter().any(|(n, _)| n == name));
        for (name, text) in descriptions {
            if !entities.contains_key(name) {
                match self.entity_topics(&mut node.borrow_mut(), name) {
                    Ok(t) => {
                        entities.insert(name.clone(), t);
                    }
                    Err(e) => {
                        crate::warn!("entity `{name}`: no robot_description or joint_states topic: {e}");
                        continue;
                    }
                }
            }
            if let Some(t) = entities.get_mut(name) {
                if &t.sent != text {
                    let _ = t.description.publish(StringMsg { data: text.clone() });
                    t.sent = text.clone();
                }
            }
        }
    }

    fn entity_topics(&self, node: &mut Node, entity: &str) -> anyhow::Result<EntityTopics> {
        let name = |topic: &str| self.ros.resolve(&format!("{entity}/{topic}"), &self.node_name);
        // As robot_state_publisher offers them: the description latched for late
        // subscribers (rviz2's RobotModel), joint states reliable.
        let latched = Qos { reliable: true, transient_local: true, depth: 1 };
        Ok(EntityTopics {
            description: create_publisher(node, &name("robot_description"), ("std_msgs", "String"), latched)?,
            joint_states: create_publisher(node, &name("joint_states"), ("sensor_msgs", "JointState"), Qos::DEFAULT)?,
            sent: String::new(),
        })
    }

    /// Publishes simulated time `t` on `/clock`.
    pub fn publish_clock(&self, t: f64) {
        let _ = self.clock.publish(Clock { clock: Time::from_secs(t) });
    }
}
