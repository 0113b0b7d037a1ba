#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod collision;
mod cpu;
pub mod grasp;
pub mod kinematics;
pub mod lang;
mod onnx;
pub mod place;
pub mod plan;
pub mod robots;
pub mod task;
pub mod world;
