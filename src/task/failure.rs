//! Why a step stopped: the stage it reached, a reason code, a sentence with the numbers and
//! the scene objects involved (the `failure` of the `pick_and_place` report).

use std::fmt;

use serde::{Deserialize, Serialize};

/// The stage of a step where it stopped, in the order a step runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Seeing the scene: the segments and what they are.
    Perceive,
    /// Understanding the instruction and choosing the objects it names (parsing included).
    Ground,
    /// Choosing a grasp the arm can reach.
    Grasp,
    /// Planning a motion.
    Plan,
    /// Executing a motion or a grasp in the world.
    Execute,
    /// Choosing where to put the held object and reaching it.
    Place,
    /// Checking the world after the release.
    Verify,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 7] = [
        Stage::Perceive,
        Stage::Ground,
        Stage::Grasp,
        Stage::Plan,
        Stage::Execute,
        Stage::Place,
        Stage::Verify,
    ];

    /// The contract's name of the stage.
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Perceive => "perceive",
            Stage::Ground => "ground",
            Stage::Grasp => "grasp",
            Stage::Plan => "plan",
            Stage::Execute => "execute",
            Stage::Place => "place",
            Stage::Verify => "verify",
        }
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a step stopped, as a code (the stage says where).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Reason {
    /// The instruction has words the parser does not know.
    UnknownWords,
    /// The instruction is empty.
    EmptyInstruction,
    /// The instruction is longer than any instruction needs to be.
    TooLong,
    /// A step names no object to pick.
    NoTargetNamed,
    /// A place clause names a relation but no reference object.
    NoReferenceNamed,
    /// Nothing seen matches what the instruction names (or, perceiving, the object is no
    /// longer where it was seen).
    NotFound,
    /// No objects were seen on the table.
    NoObjects,
    /// "it" with nothing picked or named before.
    NoReferent,
    /// The operator turned down every candidate.
    AllRejected,
    /// Still unsure which object is meant after the questions allowed.
    Ambiguous,
    /// A question went unanswered.
    NoAnswer,
    /// The placement's reference is the object to move.
    ReferenceIsTarget,
    /// The segment chosen is no object in the world.
    NotAnObject,
    /// The cloud cannot give grasps of the target (no points, no labels, bad numbers).
    InvalidCloud,
    /// No grasp candidate fits the object.
    NoGrasp,
    /// Beyond the arm's reach: the distance is in the detail.
    OutOfReach,
    /// Within reach, but no grasp has a collision-free arm pose.
    NoReachableGrasp,
    /// No collision-free motion was found.
    NoPath,
    /// The motion would collide.
    Collision,
    /// The collision model of the arm could not be set up.
    InvalidScene,
    /// The grasps executed did not hold the object.
    NotHeld,
    /// A pick without a place: the object was put back.
    NoPlacementAsked,
    /// No pose satisfies the relation without collision, off the table or unsupported.
    NoRoom,
    /// The held object does not fit inside the container.
    TooLarge,
    /// Nothing rests on top of the reference.
    NoSupport,
    /// `inside` with a reference that is no container.
    NotAContainer,
    /// Room within reach, but no placement has a collision-free arm pose, pre-place,
    /// descent and motion.
    NoReachablePlacement,
    /// The object did not come to rest clear, supported and upright.
    NotPlaced,
    /// At rest, but the relation does not hold.
    RelationFailed,
}

impl Reason {
    /// Every reason.
    pub const ALL: [Reason; 29] = [
        Reason::UnknownWords,
        Reason::EmptyInstruction,
        Reason::TooLong,
        Reason::NoTargetNamed,
        Reason::NoReferenceNamed,
        Reason::NotFound,
        Reason::NoObjects,
        Reason::NoReferent,
        Reason::AllRejected,
        Reason::Ambiguous,
        Reason::NoAnswer,
        Reason::ReferenceIsTarget,
        Reason::NotAnObject,
        Reason::InvalidCloud,
        Reason::NoGrasp,
        Reason::OutOfReach,
        Reason::NoReachableGrasp,
        Reason::NoPath,
        Reason::Collision,
        Reason::InvalidScene,
        Reason::NotHeld,
        Reason::NoPlacementAsked,
        Reason::NoRoom,
        Reason::TooLarge,
        Reason::NoSupport,
        Reason::NotAContainer,
        Reason::NoReachablePlacement,
        Reason::NotPlaced,
        Reason::RelationFailed,
    ];

    /// The report's code (snake_case).
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::UnknownWords => "unknown_words",
            Reason::EmptyInstruction => "empty_instruction",
            Reason::TooLong => "too_long",
            Reason::NoTargetNamed => "no_target_named",
            Reason::NoReferenceNamed => "no_reference_named",
            Reason::NotFound => "not_found",
            Reason::NoObjects => "no_objects",
            Reason::NoReferent => "no_referent",
            Reason::AllRejected => "all_rejected",
            Reason::Ambiguous => "ambiguous",
            Reason::NoAnswer => "no_answer",
            Reason::ReferenceIsTarget => "reference_is_target",
            Reason::NotAnObject => "not_an_object",
            Reason::InvalidCloud => "invalid_cloud",
            Reason::NoGrasp => "no_grasp",
            Reason::OutOfReach => "out_of_reach",
            Reason::NoReachableGrasp => "no_reachable_grasp",
            Reason::NoPath => "no_path",
            Reason::Collision => "collision",
            Reason::InvalidScene => "invalid_scene",
            Reason::NotHeld => "not_held",
            Reason::NoPlacementAsked => "no_placement_asked",
            Reason::NoRoom => "no_room",
            Reason::TooLarge => "too_large",
            Reason::NoSupport => "no_support",
            Reason::NotAContainer => "not_a_container",
            Reason::NoReachablePlacement => "no_reachable_placement",
            Reason::NotPlaced => "not_placed",
            Reason::RelationFailed => "relation_failed",
        }
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where and why a step stopped: serialised as
/// `{"stage": .., "reason": .., "detail": .., "ids": [..]}`.
///
/// # Examples
/// ```
/// use pickplace::task::{Reason, Stage, StepFailure};
/// let f = StepFailure::new(Stage::Ground, Reason::NotFound, "I cannot see a red can.");
/// assert_eq!(f.to_string(), "ground: I cannot see a red can.");
/// assert_eq!(
///     serde_json::to_string(&f).unwrap(),
///     r#"{"stage":"ground","reason":"not_found","detail":"I cannot see a red can.","ids":[]}"#
/// );
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepFailure {
    /// Where it stopped.
    pub stage: Stage,
    /// Why, as a code.
    pub reason: Reason,
    /// Why, in a sentence for people, with the numbers.
    pub detail: String,
    /// The scene ids of the objects involved: the target, the reference, an obstacle.
    pub ids: Vec<String>,
}

impl StepFailure {
    /// A failure with no objects named.
    pub fn new(stage: Stage, reason: Reason, detail: impl Into<String>) -> StepFailure {
        StepFailure {
            stage,
            reason,
            detail: detail.into(),
            ids: Vec::new(),
        }
    }

    /// The same, naming also the objects in `ids` that are known (`None` is skipped).
    pub fn with_ids<I>(mut self, ids: I) -> StepFailure
    where
        I: IntoIterator,
        I::Item: Into<Option<String>>,
    {
        self.ids.extend(ids.into_iter().filter_map(Into::into));
        self
    }

    /// Whether it stopped at `stage` for `reason`.
    pub fn is(&self, stage: Stage, reason: Reason) -> bool {
        self.stage == stage && self.reason == reason
    }
}

impl fmt::Display for StepFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.stage, self.detail)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_serialises_in_the_contracts_shape() {
        let f = StepFailure::new(
            Stage::Grasp,
            Reason::OutOfReach,
            "the object is 1.02 m from the nearer shoulder",
        )
        .with_ids([Some("ball".to_owned()), None]);
        let v = serde_json::to_value(&f).unwrap();
        assert_eq!(
            v,
            serde_json::json!({
                "stage": "grasp",
                "reason": "out_of_reach",
                "detail": "the object is 1.02 m from the nearer shoulder",
                "ids": ["ball"],
            })
        );
        assert_eq!(
            serde_json::to_string(&f).unwrap(),
            r#"{"stage":"grasp","reason":"out_of_reach","detail":"the object is 1.02 m from the nearer shoulder","ids":["ball"]}"#
        );
        assert_eq!(serde_json::from_value::<StepFailure>(v).unwrap(), f);
        assert_eq!(
            f.to_string(),
            "grasp: the object is 1.02 m from the nearer shoulder"
        );
        // None serialises as null.
        assert_eq!(
            serde_json::to_value(None::<StepFailure>).unwrap(),
            serde_json::Value::Null
        );
    }

    #[test]
    fn codes_are_the_serialised_names() {
        let names: Vec<&str> = Stage::ALL.iter().map(|s| s.as_str()).collect();
        assert_eq!(
            names,
            [
                "perceive", "ground", "grasp", "plan", "execute", "place", "verify"
            ]
        );
        for s in Stage::ALL {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        for r in Reason::ALL {
            assert_eq!(serde_json::to_value(r).unwrap(), r.as_str());
            assert!(
                r.as_str()
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '_')
            );
        }
        let mut codes: Vec<&str> = Reason::ALL.iter().map(|r| r.as_str()).collect();
        codes.sort_unstable();
        codes.dedup();
        assert_eq!(codes.len(), Reason::ALL.len());
    }
}
