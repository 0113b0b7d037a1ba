//! Language grounding: from an instruction and the camera's segments to the target, the
//! placement reference and relation, and a question when the instruction is ambiguous.
//!
//! - [`parse`]: instructions (steps, pick and place clauses, pronouns) and replies.
//! - [`features`]: what grounding sees of each segment (colour white-balanced by the table,
//!   shape features and a trained category model).
//! - [`ground`]: MAttNet-style modular comprehension (subject, location, relationship),
//!   generation re-ranked by comprehension, the questions.
//! - [`net`]: the learned listener (ONNX); [`speaker`]: the learned speaker (ONNX) whose
//!   beams, re-ranked by comprehension, word the questions.
//! - [`dialogue`]: "Do you mean ...?" with yes / no / corrections.
//!
//! Entry points: [`parse::parse_instruction`], [`features::view_segments`],
//! [`ground::ground`], [`dialogue::Dialogue`].

pub mod dialogue;
pub mod features;
pub mod grammar;
pub mod ground;
pub mod net;
pub mod parse;
pub mod speaker;
