//! Collision geometry of the robot and the world.
//!
//! Entry points: [`RobotGeometry`] (link shapes from the model), [`acm::compute_disabled_pairs`]
//! (the setup-assistant style collision-matrix tool), [`fit`] (primitive fitting and sphere
//! covering used to build `robots/pr2/`), [`TriMesh`] (STL meshes).

pub mod acm;
pub mod convert;
pub mod fit;
mod robot;
mod stl;

use thiserror::Error;

pub use robot::RobotGeometry;
pub use stl::TriMesh;

/// Errors of the collision module.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CollisionError {
    /// A mesh file could not be read.
    #[error("malformed mesh: {0}")]
    MalformedMesh(String),
    /// A state vector of the wrong length or with non-finite values.
    #[error("invalid state: {0}")]
    InvalidState(String),
}
