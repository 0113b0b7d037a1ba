//! Collision geometry of the robot and the world.
//!
//! Entry points: [`RobotGeometry`] (link shapes from the model), [`acm::compute_disabled_pairs`]
//! (the setup-assistant style collision-matrix tool), [`fit`] (primitive fitting and sphere
//! covering used to build `robots/pr2/`), [`TriMesh`] (STL meshes).

pub mod acm;
mod checker;
pub(crate) mod cloud;
pub mod convert;
pub mod fit;
mod pcd;
mod robot;
mod shapes;
mod spheres;
mod stl;

use thiserror::Error;

pub use checker::{AttachedObject, Body, CheckerOptions, Contact, GroupChecker};
pub use cloud::{PointCloud, PointGrid, voxel_filter, voxel_filter_labelled};
pub use robot::RobotGeometry;
pub use shapes::{Obstacle, ObstacleShape};
pub use spheres::{LinkSpheres, RobotSpheres};
pub use stl::TriMesh;

/// Errors of the collision module.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CollisionError {
    /// A mesh file could not be read.
    #[error("malformed mesh: {0}")]
    MalformedMesh(String),
    /// A point cloud file could not be read.
    #[error("malformed point cloud: {0}")]
    MalformedCloud(String),
    /// An obstacle with non-finite or non-positive dimensions or pose.
    #[error("invalid obstacle `{0}`")]
    InvalidObstacle(String),
    /// A model error (unknown link, group ...).
    #[error(transparent)]
    Kinematics(#[from] crate::kinematics::KinematicsError),
    /// A state vector of the wrong length or with non-finite values.
    #[error("invalid state: {0}")]
    InvalidState(String),
}
