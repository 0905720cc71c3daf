//! Sampling surfaces into boundary particles. Geometry only: no SPH world, no ROS.

pub mod box_walls;
