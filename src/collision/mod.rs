//! Collision geometry of the robot and the world.
//!
//! Entry points: [`GroupChecker`] (the fast exact checker of one planning group in one
//! scene), [`load_robot_files`] (a robot from URDF, SRDF and package folders, its collision
//! meshes as convex pieces), [`decompose`] (those pieces, within a tolerance of the mesh),
//! [`RobotSpheres`] (the conservative culling layer), [`acm::compute_disabled_pairs`] (the
//! setup-assistant style collision-matrix tool), [`RobotGeometry`] (posed link shapes),
//! [`TriMesh`] (STL, OBJ and COLLADA meshes).

pub mod acm;
mod checker;
pub(crate) mod cloud;
pub mod convert;
pub mod decompose;
pub mod fit;
mod gjk;
mod hull;
mod load;
mod pcd;
mod robot;
mod shapes;
mod spheres;
mod stl;

use thiserror::Error;

pub use checker::{AttachedObject, Body, CheckerOptions, Contact, GroupChecker};
pub use cloud::{PointCloud, PointGrid, voxel_filter, voxel_filter_labelled};
pub use hull::convex_hull;
pub use load::{cache_dir, load_robot, load_robot_files, resolve_mesh_path};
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
    /// A mesh with no volume to collide with (flat, or every triangle degenerate).
    #[error("degenerate mesh: {0}")]
    DegenerateMesh(String),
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
