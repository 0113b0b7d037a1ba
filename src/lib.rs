#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

/// The linear-algebra crate of the public API, re-exported so downstream code uses the same version.
pub use nalgebra;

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
