//! Errors of the kinematics module.

use thiserror::Error;

/// Everything that can go wrong when loading a robot model or solving its kinematics.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF text could not be parsed or describes an invalid tree.
    #[error("malformed URDF: {0}")]
    MalformedUrdf(String),
    /// The SRDF text could not be parsed or refers to something the URDF lacks.
    #[error("malformed SRDF: {0}")]
    MalformedSrdf(String),
    /// A collision mesh of a link could not be turned into collision geometry.
    #[error("link `{link}`: mesh `{file}`: {reason}")]
    Mesh {
        /// The link whose collision element names the mesh.
        link: String,
        /// The file name as the URDF gives it.
        file: String,
        /// What went wrong (not found, unreadable, empty, degenerate ...).
        reason: String,
    },
    /// No link of this name.
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    /// No joint of this name.
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    /// No group of this name.
    #[error("unknown group `{0}`")]
    UnknownGroup(String),
    /// No named state of this name.
    #[error("unknown named state `{0}`")]
    UnknownState(String),
    /// `tip` is not below `base` in the kinematic tree.
    #[error("`{tip}` is not a descendant of `{base}`: no chain between them")]
    NotAChain {
        /// Base link name.
        base: String,
        /// Tip link name.
        tip: String,
    },
    /// A slice had the wrong number of values.
    #[error("expected {expected} values, got {got}")]
    WrongLength {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A number that must be finite was NaN or infinite.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A quaternion whose norm is far from one (or zero).
    #[error("quaternion is not normalised (norm {norm})")]
    UnnormalisedQuaternion {
        /// Its norm.
        norm: f64,
    },
    /// A joint value outside its limits.
    #[error("joint `{joint}` = {value} is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// Joint name.
        joint: String,
        /// Offending value.
        value: f64,
        /// Lower soft limit.
        lower: f64,
        /// Upper soft limit.
        upper: f64,
    },
    /// IK found no solution within tolerance; carries the best residual it reached.
    #[error(
        "target unreachable: best residual {pos_err:.3e} m / {rot_err:.3e} rad after {attempts} attempts"
    )]
    Unreachable {
        /// Best position error reached, metres.
        pos_err: f64,
        /// Best rotation error reached, radians.
        rot_err: f64,
        /// Attempts (restarts or free-parameter samples) made.
        attempts: usize,
    },
}
