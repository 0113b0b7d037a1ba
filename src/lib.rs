#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

/// The linear-algebra crate of the public API (poses, points, vectors). Use
/// `pickplace::nalgebra` rather than a `nalgebra` of your own, whose version may differ.
pub use nalgebra;
/// The geometry crate whose shapes the collision module hands out
/// ([`collision::Obstacle::to_parry`]).
pub use parry3d;
/// The random-number crate whose `Rng` the generators and samplers take.
pub use rand;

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
