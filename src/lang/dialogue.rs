//! The clarifying dialogue: "Do you mean ...?" until the target is settled. Any front end
//! (a terminal, a test script, speech) drives it with the operator's replies.

use super::features::SegmentView;
use super::ground::{GroundError, GroundOptions, ground, question};
use super::parse::{Expr, Reply, parse_reply};

/// What the robot says or decides next.
#[derive(Debug, Clone, PartialEq)]
pub enum Turn {
    /// The target: an index into the views.
    Resolved(usize),
    /// A question for the operator.
    Ask(String),
    /// No target, and why.
    Failed(Unresolved),
}

/// Why a dialogue ends with no target; `Display` is the sentence for the operator.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Unresolved {
    /// Nothing matches: the phrase ("a red can").
    NotSeen(String),
    /// Grounding failed for another reason.
    Ground(GroundError),
    /// Every candidate was turned down.
    NoOtherCandidate,
    /// A "yes" with no question asked.
    NothingAsked,
}

impl std::fmt::Display for Unresolved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unresolved::NotSeen(phrase) => write!(f, "I cannot see {phrase}."),
            Unresolved::Ground(e) => write!(f, "{e}"),
            Unresolved::NoOtherCandidate => {
                f.write_str("I have no other candidate; please describe it differently.")
            }
            Unresolved::NothingAsked => f.write_str("nothing was asked"),
        }
    }
}

/// A dialogue about one referring expression.
#[derive(Debug, Clone)]
pub struct Dialogue<'a> {
    views: &'a [SegmentView],
    referent: Option<usize>,
    opts: GroundOptions,
    /// Candidates still to ask about, best first.
    queue: Vec<usize>,
    asked: Option<usize>,
    rejected: Vec<usize>,
    /// The last grounding's score of every view (for going on past its candidates).
    scores: Vec<f64>,
    /// Questions asked so far.
    pub questions: Vec<String>,
    /// Replies received so far.
    pub answers: Vec<String>,
}

impl<'a> Dialogue<'a> {
    /// Grounds `expr`; resolves at once when it is unambiguous, else asks about the best
    /// candidate.
    pub fn start(
        views: &'a [SegmentView],
        expr: &Expr,
        referent: Option<usize>,
        opts: GroundOptions,
    ) -> (Dialogue<'a>, Turn) {
        let mut d = Dialogue {
            views,
            referent,
            opts,
            queue: Vec::new(),
            asked: None,
            rejected: Vec::new(),
            scores: Vec::new(),
            questions: Vec::new(),
            answers: Vec::new(),
        };
        let t = d.regrounded(expr);
        (d, t)
    }

    /// As [`Dialogue::start`], never choosing the views in `exclude` (the object in hand,
    /// when grounding where to put it).
    pub fn start_excluding(
        views: &'a [SegmentView],
        expr: &Expr,
        referent: Option<usize>,
        opts: GroundOptions,
        exclude: &[usize],
    ) -> (Dialogue<'a>, Turn) {
        let mut d = Dialogue {
            views,
            referent,
            opts,
            queue: Vec::new(),
            asked: None,
            rejected: exclude.to_vec(),
            scores: Vec::new(),
            questions: Vec::new(),
            answers: Vec::new(),
        };
        let t = d.regrounded(expr);
        (d, t)
    }

    fn regrounded(&mut self, expr: &Expr) -> Turn {
        match ground(self.views, expr, self.referent, &self.opts) {
            Err(GroundError::NotFound { expr, .. }) => {
                // "the red can" is not here: "I cannot see a red can."
                let phrase = match expr.strip_prefix("the ") {
                    Some(rest) if rest.starts_with(['a', 'e', 'i', 'o', 'u']) => {
                        format!("an {rest}")
                    }
                    Some(rest) => format!("a {rest}"),
                    None => expr,
                };
                Turn::Failed(Unresolved::NotSeen(phrase))
            }
            Err(e) => Turn::Failed(Unresolved::Ground(e)),
            Ok(g) => {
                self.scores = g.scores.clone();
                let mut c: Vec<usize> = g
                    .candidates
                    .into_iter()
                    .filter(|k| !self.rejected.contains(k))
                    .collect();
                if c.is_empty() {
                    // Everything that matched was turned down: the rest, best first.
                    let mut rest: Vec<usize> = (0..self.views.len())
                        .filter(|k| {
                            !self.rejected.contains(k) && g.scores[*k] >= self.opts.min_score
                        })
                        .collect();
                    rest.sort_by(|&a, &b| g.scores[b].total_cmp(&g.scores[a]));
                    c = rest;
                }
                match c.len() {
                    0 => Turn::Failed(Unresolved::NoOtherCandidate),
                    1 if g.scores[c[0]] >= self.opts.confident => Turn::Resolved(c[0]),
                    _ => {
                        self.queue = c;
                        self.ask_next()
                    }
                }
            }
        }
    }

    fn ask_next(&mut self) -> Turn {
        if self.queue.is_empty() {
            // Every close candidate was turned down: the rest that match at all, best
            // first (a segment half out of view scores low on its shape).
            let mut rest: Vec<usize> = (0..self.scores.len())
                .filter(|k| !self.rejected.contains(k) && self.scores[*k] >= self.opts.min_score)
                .collect();
            rest.sort_by(|&a, &b| self.scores[b].total_cmp(&self.scores[a]));
            self.queue = rest;
        }
        if self.queue.is_empty() {
            return Turn::Failed(Unresolved::NoOtherCandidate);
        }
        let k = self.queue.remove(0);
        self.asked = Some(k);
        let q = question(self.views, k);
        self.questions.push(q.clone());
        Turn::Ask(q)
    }

    /// Feeds the operator's reply to the last question.
    pub fn reply(&mut self, text: &str) -> Turn {
        self.answers.push(text.to_owned());
        match parse_reply(text) {
            Ok(Reply::Yes) => match self.asked {
                Some(k) => Turn::Resolved(k),
                None => Turn::Failed(Unresolved::NothingAsked),
            },
            Ok(Reply::No) => {
                if let Some(k) = self.asked.take() {
                    self.rejected.push(k);
                }
                self.queue.retain(|k| !self.rejected.contains(k));
                self.ask_next()
            }
            Ok(Reply::Correction(e)) => {
                if let Some(k) = self.asked.take() {
                    self.rejected.push(k);
                }
                self.regrounded(&e)
            }
            Err(e) => {
                let q = format!("Sorry, I did not understand ({e}). Please answer yes or no.");
                self.questions.push(q.clone());
                Turn::Ask(q)
            }
        }
    }
}
