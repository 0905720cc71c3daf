//! The ROS 2 side of fluidrig: the node (`fluidrig run`: wiring in [`node`], parameters
//! in [`params`] and [`spin`], one file per service in [`services`]), DDS through ros2-client
//! ([`dds`]), the command line after `--ros-args` ([`args`]) and `replay`. The
//! simulation never sees any of it; the node talks to the physics thread
//! ([`crate::app`]) through commands and frames, and makes its messages from snapshots
//! ([`crate::msgs`]).

pub mod args;
pub mod dds;
pub mod node;
pub mod params;
pub mod publishers;
pub mod replay;
pub mod services;
pub mod spin;
