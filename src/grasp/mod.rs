//! Grasping from point clouds in the manner of GPD (ten Pas, Gualtieri, Saenko and Platt,
//! "Grasp Pose Detection in Point Clouds", IJRR 2017), for the PR2 parallel gripper.
//!
//! [`sample_grasps`] samples points on the target segment, estimates a local frame at each
//! (surface normal and principal curvature axis, by PCA of the points and of their normals),
//! searches hand orientations about those axes (and top-down orientations along the
//! segment's principal axes), then, for each orientation, the approach depth and the finger
//! placements along the closing axis. A candidate survives when the hand misses the scene
//! cloud, the estimated table and the unseen volume under the visible surface, when the
//! closing region holds enough points, and when both contact surfaces are antipodal inside
//! the friction cone. Survivors are ranked by a [`GraspScorer`].
//!
//! One view hides half the object, so the sampler reasons about the hidden side:
//! - the volume under the visible surface and behind it along the view rays counts as
//!   solid, except where the camera saw past it (a range image about the viewpoint carves
//!   it: a cup's rim does not extrude into a column wider than its base);
//! - round objects are completed by rotation about an axis fitted to the outline on the
//!   camera's side (a container's inner and outer walls are two radii), elongated ones
//!   (bananas) by mirroring about their ridge line, others by point reflection; faceted
//!   sides (blocks) are never taken for round;
//! - elongated bodies are also tried with top-down hands normal to the ridge line.
//!
//! A flat body wider than the opening every way (a plate: the contract's flat disc) is
//! refused before any search, with [`NoGraspReason::Flat`]: its only antipodal faces are
//! its top and bottom, and the table blocks a finger under it. Every empty result carries
//! a [`NoGraspReason`].
//!
//! [`Reachability`] then checks, as MoveIt did in the paper, IK for the grasp and for a
//! pre-grasp 10 cm back along the approach axis (`right_arm_and_torso`), robot collisions
//! against the cloud, and a collision-free straight approach.
//!
//! [`check_on_shape`] judges a grasp against an object's true mesh (used by the tests and
//! the evaluation, never by the sampler).
//!
//! Entry points: [`sample_grasps`], [`GraspOptions`], [`Grasp`], [`Reachability`],
//! [`GripperModel`], [`check_on_shape`].

mod check;
mod gripper;
mod reach;
mod sample;

use nalgebra::Isometry3;

use crate::collision::PointCloud;
use thiserror::Error;

pub use check::{ShapeCheck, check_on_parry, check_on_shape};
pub use gripper::{Arm, GripperModel, HandBox};
pub use reach::{Reachability, ReachabilityOptions, finger_angle, set_finger_opening};
pub use sample::sample_grasps;

/// [`GraspError::FieldLength`] unless the cloud's labels and normals, where present, have
/// one entry per point.
pub(crate) fn check_fields(cloud: &PointCloud) -> Result<(), GraspError> {
    let points = cloud.points.len();
    let fields = [
        ("labels", cloud.labels.as_ref().map(Vec::len)),
        ("normals", cloud.normals.as_ref().map(Vec::len)),
    ];
    match fields
        .into_iter()
        .find(|(_, n)| n.is_some_and(|n| n != points))
    {
        Some((field, Some(len))) => Err(GraspError::FieldLength { field, len, points }),
        _ => Ok(()),
    }
}

/// Errors: the input cannot be grasped from at all.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GraspError {
    /// The cloud has no points.
    #[error("the point cloud is empty")]
    EmptyCloud,
    /// The cloud has no `label` field, so no target can be picked.
    #[error("the point cloud has no labels; a target label needs them")]
    NoLabels,
    /// No point carries the target label.
    #[error("no point has label {label}; labels present: {present:?}")]
    UnknownTarget {
        /// The label asked for.
        label: u32,
        /// Labels in the cloud (object labels, 0 excluded).
        present: Vec<u32>,
    },
    /// Label 0 is the table and background.
    #[error("label 0 is the table/background, not an object")]
    BackgroundTarget,
    /// Non-finite coordinates.
    #[error("point {0} has non-finite coordinates")]
    NonFinite(usize),
    /// A per-point field (labels, normals) whose length is not the number of points.
    #[error("the cloud has {points} points but {len} {field}")]
    FieldLength {
        /// The field: `"labels"` or `"normals"`.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The number of points.
        points: usize,
    },
    /// Invalid options.
    #[error("invalid option: {0}")]
    InvalidOptions(String),
    /// A model error (reachability).
    #[error(transparent)]
    Kinematics(#[from] crate::kinematics::KinematicsError),
    /// A collision-model error (reachability).
    #[error(transparent)]
    Collision(#[from] crate::collision::CollisionError),
}

/// Options of [`sample_grasps`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspOptions {
    /// Points sampled on the target [24].
    pub samples: usize,
    /// Hand rotations about the curvature axis per sample [7].
    pub rotations: usize,
    /// Friction cone half angle, degrees [20].
    pub friction_deg: f64,
    /// Grasps returned at most [20].
    pub max_grasps: usize,
    /// Radius of the local-frame neighbourhoods (m) [0.015].
    pub normal_radius: f64,
    /// Voxel size the cloud is reduced to (m) [0.005].
    pub voxel: f64,
    /// Fewest target points between the pads [6].
    pub min_points: usize,
    /// Room left between each finger and the object when the hand arrives open (m) [0.012].
    pub clearance: f64,
    /// Lowest allowed gap between the hand and the table (m) [0.006].
    pub table_clearance: f64,
    /// Where the cloud was seen from, for orienting estimated normals
    /// [`Some`] the PR2 head at torso 0.2: (0.05, 0, 1.45)].
    pub viewpoint: Option<nalgebra::Point3<f64>>,
    /// Seed of the point sampling [0].
    pub seed: u64,
}

impl Default for GraspOptions {
    fn default() -> Self {
        GraspOptions {
            samples: 24,
            rotations: 7,
            friction_deg: 20.0,
            max_grasps: 20,
            normal_radius: 0.015,
            voxel: 0.005,
            min_points: 6,
            clearance: 0.012,
            table_clearance: 0.006,
            viewpoint: Some(nalgebra::Point3::new(0.05, 0.0, 1.45)),
            seed: 0,
        }
    }
}

/// What a candidate looks like to the scorer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspFeatures {
    /// Worst angle between a contact surface's normal and the closing axis (rad).
    pub antipodal_angle: f64,
    /// Target points between the pads.
    pub points: usize,
    /// Distance from the segment's vertical axis to the grasp centre, horizontally (m).
    pub centring: f64,
    /// Room between each finger and the object at the arrival opening (m).
    pub clearance: f64,
    /// Free room around the fingers, past the tips and outside the outer faces, in the
    /// cloud and its inferred hidden volume (m, measured up to 1 cm).
    pub margin: f64,
    /// `-approach.z` (1 = straight down).
    pub approach_down: f64,
    /// Approach direction's component away from the robot, `approach.x`.
    pub approach_forward: f64,
    /// Height of the grasp centre above the table (m).
    pub height: f64,
    /// `|closing.z|`: the sine of the closing axis's tilt from level (0 = level).
    pub closing_tilt: f64,
}

/// Ranks candidates; higher is better. A learned scorer can replace [`HeuristicScorer`].
pub trait GraspScorer {
    /// The score of a candidate that passed the geometric tests.
    fn score(&self, f: &GraspFeatures, friction: f64) -> f64;
}

/// How much a tilted closing axis costs: tabletop things stand with upright walls, whose
/// normals are level, and a hand closing on a thin wall at a tilt meets it outside the
/// friction cone (a bowl's rim pinched with the approach leaning towards its centre), which
/// one view's estimate of the contact normals does not show.
const W_TILT: f64 = 0.8;

/// The default scorer: antipodal quality first, then support, clearance, centring and the
/// approach (top-down and forward approaches preferred, as the PR2 reaches them best).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeuristicScorer;

impl GraspScorer for HeuristicScorer {
    fn score(&self, f: &GraspFeatures, friction: f64) -> f64 {
        let antipodal = (1.0 - f.antipodal_angle / friction).clamp(0.0, 1.0);
        let support = (f.points as f64 / 40.0).min(1.0);
        let clearance = (f.clearance / 0.012).clamp(0.0, 1.0);
        let centring = (1.0 - f.centring / 0.04).clamp(0.0, 1.0);
        antipodal
            + 0.3 * support
            + 0.25 * clearance
            + 0.3 * centring
            + 0.4 * (f.margin / 0.01).clamp(0.0, 1.0)
            + 0.35 * f.approach_down.max(0.0)
            + 0.15 * f.approach_forward.max(0.0)
            - W_TILT * f.closing_tilt
    }
}

/// One grasp: the `r_gripper_tool_frame` pose at the grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// `x_world_tool` at the grasp.
    pub pose: Isometry3<f64>,
    /// Object width between the pads (m).
    pub width: f64,
    /// Opening the hand arrives with (m).
    pub opening: f64,
    /// Score (higher is better).
    pub score: f64,
    /// What the score was computed from.
    pub features: GraspFeatures,
    /// Whether [`Reachability`] accepted it (false until checked).
    pub reachable: bool,
    /// Group joint values at the grasp, when reachable.
    pub q: Option<Vec<f64>>,
}

/// Why no grasp came out, when none did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum NoGraspReason {
    /// The target is wider than the gripper opens everywhere it was tried.
    TooWide,
    /// Every candidate's hand collided with the scene or the table.
    Collisions,
    /// Candidates fit but none had antipodal contacts.
    NotAntipodal,
    /// Too few target points between the pads everywhere.
    TooFewPoints,
    /// Grasps were found, but none was reachable.
    Unreachable,
    /// A flat body (a plate) wider than the opening every way, too low to pinch from
    /// the side: its only antipodal pair is top and bottom, and a finger cannot get under
    /// it on the table.
    Flat,
}

impl NoGraspReason {
    /// A sentence for users.
    pub fn explain(self) -> &'static str {
        match self {
            NoGraspReason::TooWide => {
                "the object is wider than the gripper's 0.088 m opening wherever it was tried"
            }
            NoGraspReason::Collisions => {
                "every hand pose that fits the object collides with the scene or the table"
            }
            NoGraspReason::NotAntipodal => {
                "hand poses fit, but no contact pair lies inside the friction cone"
            }
            NoGraspReason::TooFewPoints => "too few object points fall between the fingers",
            NoGraspReason::Unreachable => {
                "grasps exist, but the arm cannot reach any of them without collision"
            }
            NoGraspReason::Flat => {
                "the object is flat and wider than the gripper's 0.088 m opening every way: \
                 its only antipodal faces are top and bottom, and the table blocks a finger \
                 under it"
            }
        }
    }
}

/// Candidates tried and where they were lost.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GraspStats {
    /// Hand orientations evaluated.
    pub orientations: usize,
    /// Orientations where the object was too wide at every depth.
    pub too_wide: usize,
    /// Orientations where every fitting placement collided (or every placement would have
    /// reached below the table's clearance, which is not searched).
    pub collisions: usize,
    /// Orientations with too few points between the pads.
    pub too_few_points: usize,
    /// Placements rejected as not antipodal.
    pub not_antipodal: usize,
    /// Placements that passed every test.
    pub passed: usize,
}

/// The outcome of [`sample_grasps`].
#[derive(Debug, Clone, PartialEq)]
pub struct GraspResult {
    /// Grasps, best first.
    pub grasps: Vec<Grasp>,
    /// Hand placements evaluated (the contract's `candidates`).
    pub candidates: usize,
    /// Where candidates were lost.
    pub stats: GraspStats,
    /// Why `grasps` is empty, when it is.
    pub reason: Option<NoGraspReason>,
    /// A round body's vertical axis and radius as fitted to the outline the camera sees
    /// (`[x, y, radius]` in the cloud's frame), when the target looks round: a mug's body
    /// without its handle, a bottle without the lean of its visible half.
    pub body_axis: Option<[f64; 3]>,
}
