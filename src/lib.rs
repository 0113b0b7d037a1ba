#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod collision;
pub mod kinematics;
pub mod robots;
