//! The ROS 2 side of fluidrig: the node (`fluidrig run`), its messages, the command
//! line after `--ros-args`, and the fluid's PointCloud2 packing. The physics core never
//! sees any of it; the node talks to the simulation through jobs and frames.

pub mod args;
pub mod cloud;
pub mod msgs;
pub mod node;
pub mod physics;
pub mod topics;
