//! The PR2 parallel gripper as grasp planning sees it, in `r_gripper_tool_frame`
//! (+x approach out of the palm, fingers closing along y, z the fingers' height).
//!
//! The boxes are measured from the PR2 description: the palm cylinder (radius 0.053 m,
//! centred 0.102 m behind the tool frame) and the proximal finger links form the hand
//! body behind x = -0.05 m; the finger-tip links are 0.038 m long pads centred near
//! x = 0; the opening is 0 to 0.088 m.

use nalgebra::{Isometry3, Vector3};

/// An axis-aligned box in the tool frame: centre and half extents (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandBox {
    /// Centre in the tool frame.
    pub centre: Vector3<f64>,
    /// Half extents along the tool axes.
    pub half: Vector3<f64>,
}

impl HandBox {
    fn from_bounds(lo: [f64; 3], hi: [f64; 3]) -> HandBox {
        let lo = Vector3::from(lo);
        let hi = Vector3::from(hi);
        HandBox {
            centre: (lo + hi) / 2.0,
            half: (hi - lo) / 2.0,
        }
    }

    /// Whether the tool-frame point `p` lies inside.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let d = p - self.centre;
        d.x.abs() <= self.half.x && d.y.abs() <= self.half.y && d.z.abs() <= self.half.z
    }

    /// The box's eight corners in the tool frame.
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        let mut out = [Vector3::zeros(); 8];
        for (k, c) in out.iter_mut().enumerate() {
            let s = |b: usize| if k & b != 0 { 1.0 } else { -1.0 };
            *c = self.centre
                + Vector3::new(s(1) * self.half.x, s(2) * self.half.y, s(4) * self.half.z);
        }
        out
    }
}

/// Geometry of a parallel gripper. Defaults are the PR2's.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperModel {
    /// Largest opening between the finger pads (m) [0.088].
    pub max_opening: f64,
    /// Finger pad extent along the approach axis, `[x0, x1]` in the tool frame [-0.025, 0.012].
    pub pad_x: [f64; 2],
    /// Half height of the pads along z [0.010].
    pub pad_half_z: f64,
    /// Finger thickness along y [0.016].
    pub finger_thickness: f64,
    /// Fingers' extent along x, `[x0, x1]` [-0.05, 0.02].
    pub finger_x: [f64; 2],
    /// Half height of the fingers along z [0.012].
    pub finger_half_z: f64,
    /// Hand body (palm and proximal finger links): x range [-0.21, -0.05].
    pub palm_x: [f64; 2],
    /// Hand body half width along y [0.062].
    pub palm_half_y: f64,
    /// Hand body half height along z [0.03].
    pub palm_half_z: f64,
}

impl Default for GripperModel {
    fn default() -> Self {
        GripperModel::pr2()
    }
}

impl GripperModel {
    /// The PR2 gripper.
    pub fn pr2() -> GripperModel {
        GripperModel {
            max_opening: 0.088,
            pad_x: [-0.025, 0.012],
            pad_half_z: 0.010,
            finger_thickness: 0.016,
            finger_x: [-0.05, 0.02],
            finger_half_z: 0.012,
            palm_x: [-0.21, -0.05],
            palm_half_y: 0.062,
            palm_half_z: 0.03,
        }
    }

    /// The hand's collision boxes with the fingers `opening` apart: palm, finger at +y,
    /// finger at -y.
    pub fn boxes(&self, opening: f64) -> [HandBox; 3] {
        let h = opening / 2.0;
        let t = self.finger_thickness;
        let fz = self.finger_half_z;
        [
            HandBox::from_bounds(
                [self.palm_x[0], -self.palm_half_y, -self.palm_half_z],
                [self.palm_x[1], self.palm_half_y, self.palm_half_z],
            ),
            HandBox::from_bounds([self.finger_x[0], h, -fz], [self.finger_x[1], h + t, fz]),
            HandBox::from_bounds([self.finger_x[0], -h - t, -fz], [self.finger_x[1], -h, fz]),
        ]
    }

    /// The closing region between the pads with the fingers `opening` apart.
    pub fn closing_region(&self, opening: f64) -> HandBox {
        HandBox::from_bounds(
            [self.pad_x[0], -opening / 2.0, -self.pad_half_z],
            [self.pad_x[1], opening / 2.0, self.pad_half_z],
        )
    }

    /// Lowest world z of the hand's boxes at `x_world_tool` with the fingers `opening` apart.
    pub fn lowest_z(&self, x_world_tool: &Isometry3<f64>, opening: f64) -> f64 {
        self.boxes(opening)
            .iter()
            .flat_map(|b| b.corners())
            .map(|c| (x_world_tool * nalgebra::Point3::from(c)).z)
            .fold(f64::INFINITY, f64::min)
    }
}

/// One of the PR2's two arms, each with its own gripper (the same model, mirrored across
/// the robot's x-z plane): which links, joints and groups a grasp or a carry uses.
///
/// # Examples
/// ```
/// use pickplace::grasp::Arm;
/// assert_eq!(Arm::Left.tool_frame(), "l_gripper_tool_frame");
/// assert_eq!(Arm::Right.group_with_torso(), "right_arm_and_torso");
/// assert!(Arm::Left.shoulder_xy().y > 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Arm {
    /// The right arm (`r_*` links), the contract's arm for `grasp` and `plan`.
    #[default]
    Right,
    /// The left arm (`l_*` links).
    Left,
}

impl Arm {
    /// Both arms, the right first.
    pub const BOTH: [Arm; 2] = [Arm::Right, Arm::Left];

    /// "right" or "left".
    pub fn name(self) -> &'static str {
        match self {
            Arm::Right => "right",
            Arm::Left => "left",
        }
    }

    /// The link and joint name prefix: "r_" or "l_".
    pub fn prefix(self) -> &'static str {
        match self {
            Arm::Right => "r_",
            Arm::Left => "l_",
        }
    }

    /// A link or joint of this arm by its name without the prefix (`"gripper_palm_link"`).
    pub fn part(self, name: &str) -> String {
        format!("{}{name}", self.prefix())
    }

    /// The gripper's tool frame (`r_gripper_tool_frame`).
    pub fn tool_frame(self) -> String {
        self.part("gripper_tool_frame")
    }

    /// The SRDF group of the arm's seven joints and the torso lift.
    pub fn group_with_torso(self) -> String {
        format!("{}_arm_and_torso", self.name())
    }

    /// The gripper's finger joints (the proximal pair and their tips).
    pub fn finger_joints(self) -> [String; 4] {
        [
            "gripper_l_finger_joint",
            "gripper_r_finger_joint",
            "gripper_l_finger_tip_joint",
            "gripper_r_finger_tip_joint",
        ]
        .map(|j| self.part(j))
    }

    /// The gripper's links that may touch what it holds: palm, fingers and finger tips.
    pub fn gripper_links(self) -> Vec<String> {
        [
            "gripper_palm_link",
            "gripper_l_finger_link",
            "gripper_r_finger_link",
            "gripper_l_finger_tip_link",
            "gripper_r_finger_tip_link",
        ]
        .iter()
        .map(|l| self.part(l))
        .collect()
    }

    /// The shoulder pan axis in `base_footprint` (x, y), 0.188 m to the arm's side of the
    /// torso.
    pub fn shoulder_xy(self) -> nalgebra::Vector2<f64> {
        match self {
            Arm::Right => nalgebra::Vector2::new(-0.05, -0.188),
            Arm::Left => nalgebra::Vector2::new(-0.05, 0.188),
        }
    }
}
