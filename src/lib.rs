#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod collision;
pub mod kinematics;
pub mod robots;
