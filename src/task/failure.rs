//! Why a step stopped: the stage it reached, a reason code, a sentence with the numbers and
//! the scene objects involved (the `failure` of the `pick_and_place` report).

use std::fmt;

use serde::{Deserialize, Serialize};

/// Defines a code enum, its `ALL` list and its `as_str` from one list, so that the three
/// cannot disagree (serde's snake_case names are checked against `as_str` by the tests).
macro_rules! codes {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident, $all_doc:literal {
            $( $(#[doc = $doc:literal])* $variant:ident => $code:literal, )*
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[doc = $doc])* $variant, )*
        }

        impl $name {
            #[doc = $all_doc]
            pub const ALL: &'static [$name] = &[$($name::$variant),*];

            /// The report's code (snake_case, as CONTRACTS.md names it).
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $code,)*
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

codes! {
    /// The stage of a step where it stopped, in the order a step runs them.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum Stage, "Every stage, in order." {
        /// Seeing the scene: the segments and what they are.
        Perceive => "perceive",
        /// Understanding the instruction and choosing the objects it names (parsing included).
        Ground => "ground",
        /// Choosing a grasp the arm can reach.
        Grasp => "grasp",
        /// Planning a motion.
        Plan => "plan",
        /// Executing a motion or a grasp in the world.
        Execute => "execute",
        /// Choosing where to put the held object and reaching it.
        Place => "place",
        /// Checking the world after the release.
        Verify => "verify",
    }
}

codes! {
    /// Why a step stopped, as a code (the stage says where).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    #[non_exhaustive]
    pub enum Reason, "Every reason." {
        /// The instruction has words the parser does not know.
        UnknownWords => "unknown_words",
        /// The instruction is empty.
        EmptyInstruction => "empty_instruction",
        /// The instruction is longer than any instruction needs to be.
        TooLong => "too_long",
        /// A step names no object to pick.
        NoTargetNamed => "no_target_named",
        /// A place clause names a relation but no reference object.
        NoReferenceNamed => "no_reference_named",
        /// Nothing seen matches what the instruction names (or, perceiving, the object is no
        /// longer where it was seen).
        NotFound => "not_found",
        /// No objects were seen on the table.
        NoObjects => "no_objects",
        /// "it" with nothing picked or named before.
        NoReferent => "no_referent",
        /// The operator turned down every candidate.
        AllRejected => "all_rejected",
        /// Still unsure which object is meant after the questions allowed.
        Ambiguous => "ambiguous",
        /// A question went unanswered.
        NoAnswer => "no_answer",
        /// The placement's reference is the object to move.
        ReferenceIsTarget => "reference_is_target",
        /// The segment chosen is no object in the world.
        NotAnObject => "not_an_object",
        /// The cloud cannot give grasps of the target (no points, no labels, bad numbers).
        InvalidCloud => "invalid_cloud",
        /// No grasp candidate fits the object.
        NoGrasp => "no_grasp",
        /// Beyond the arm's reach: the distance is in the detail.
        OutOfReach => "out_of_reach",
        /// Within reach, but no grasp has a collision-free arm pose.
        NoReachableGrasp => "no_reachable_grasp",
        /// No collision-free motion was found.
        NoPath => "no_path",
        /// The motion would collide.
        Collision => "collision",
        /// The collision model of the arm could not be set up.
        InvalidScene => "invalid_scene",
        /// The grasps executed did not hold the object.
        NotHeld => "not_held",
        /// A pick without a place: the object was put back.
        NoPlacementAsked => "no_placement_asked",
        /// No pose satisfies the relation without collision, off the table or unsupported.
        NoRoom => "no_room",
        /// The held object does not fit inside the container.
        TooLarge => "too_large",
        /// Nothing rests on top of the reference.
        NoSupport => "no_support",
        /// `inside` with a reference that is no container.
        NotAContainer => "not_a_container",
        /// Room within reach, but no placement has a collision-free arm pose, pre-place,
        /// descent and motion.
        NoReachablePlacement => "no_reachable_placement",
        /// The object did not come to rest clear, supported and upright.
        NotPlaced => "not_placed",
        /// At rest, but the relation does not hold.
        RelationFailed => "relation_failed",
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
