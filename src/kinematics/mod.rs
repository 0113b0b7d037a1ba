//! Kinematics: the robot model (URDF + SRDF), forward kinematics, Jacobians and
//! inverse kinematics.
//!
//! Entry points: [`Robot::pr2`], [`Robot::from_urdf_srdf`], [`Robot::forward`] with a
//! [`FkWorkspace`], [`Chain`] for fast serial FK and [`Chain::jacobian`], and
//! [`IkSolver`] for inverse kinematics (analytic for the PR2 arms, numeric otherwise).

mod error;
mod fk;
pub mod ik;
mod model;
mod srdf;

pub use error::KinematicsError;
pub use fk::{Chain, FkWorkspace, pose_error};
pub(crate) use fk::{sin_cos, sin_cos8};
pub use ik::{IkMode, IkOptions, IkSolution, IkSolver, Seed};
pub use model::{
    Collision, Geometry, Joint, JointId, JointType, Limits, Link, LinkId, Mimic, Robot,
};
pub use srdf::{DisableReason, DisabledPair, EndEffector, Group, NamedState, Semantic};
