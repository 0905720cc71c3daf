//! The ROS 2 side of fluidrig (issue 6, in progress): so far the command line after
//! `--ros-args`. The node itself (ros2-client) comes next; nothing here touches the
//! physics.

pub mod args;
