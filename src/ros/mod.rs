//! The ROS 2 side of fluidrig (issue 6, in progress): so far the command line after
//! `--ros-args` and the fluid's PointCloud2 packing. The node itself (ros2-client) comes
//! next; nothing here changes the physics.

pub mod args;
pub mod cloud;
