//! The learned speaker: referring-expression generation in the manner of MAttNet's
//! generation branch (an MMI-trained LSTM speaker, Mao et al. 2016), trained by
//! `training/train_speaker.py` on the same data as the listener, exported as one decoding
//! step to ONNX (`models/speaker.onnx`) and run here with `tract-onnx`.
//!
//! The speaker reads the segment's listener features ([`object_features`]: colour,
//! category and shape, its place with offsets to other segments, nearby segments'
//! offsets and appearance) through a visual encoder, and an LSTM over the listener's own
//! word embeddings (shared, frozen) predicts the next word. [`Speaker::beams`] runs a
//! beam search; [`generate`] re-ranks the beams by comprehension so that the question
//! asks with the least ambiguous expression: each beam must parse, the hand-built
//! comprehension must pick the segment out by the dialogue's margin, and of those the
//! listener network's margin decides.

use std::sync::OnceLock;

use super::features::SegmentView;
use super::ground::{GroundOptions, ground, scores};
use super::net::{Listener, MAX_TOKENS, NetError, OBJECT_FEATURES, object_features, vocab_words};
use super::parse::{Expr, parse_expression};
use crate::onnx::{Input, Model};

/// Beams kept by the search (and rows per network call).
pub const BEAM: usize = 8;
/// Words per generated expression at most.
pub const MAX_LEN: usize = MAX_TOKENS - 1;
/// Width of the speaker's LSTM state.
pub const HIDDEN: usize = 128;
/// Word id 0: the start as input, the end as output.
const END: usize = 0;
/// Word id 1: never generated.
const UNK: usize = 1;

/// The committed model.
const MODEL: &[u8] = include_bytes!("../../models/speaker.onnx");
/// Its vocabulary: the listener's.
const VOCAB: &str = include_str!("../../models/listener_vocab.json");

/// The decoding step's inputs: features, previous words, LSTM state.
fn step_inputs<'a>(f: &'a [f32], w: &'a [i64], h: &'a [f32], c: &'a [f32]) -> [Input<'a>; 4] {
    [
        Input::F32(&[BEAM, OBJECT_FEATURES], f),
        Input::I64(&[BEAM], w),
        Input::F32(&[BEAM, HIDDEN], h),
        Input::F32(&[BEAM, HIDDEN], c),
    ]
}

/// The speaker network, ready to run.
pub struct Speaker {
    model: Model,
    words: Vec<String>,
}

impl std::fmt::Debug for Speaker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Speaker")
            .field("vocab", &self.words.len())
            .finish()
    }
}

/// One decoding step's outputs for [`BEAM`] rows.
#[derive(Debug, Clone)]
pub struct StepOutput {
    /// Log-probabilities of the next word, `BEAM x vocabulary`.
    pub logp: Vec<f32>,
    /// The LSTM's hidden state after the step, `BEAM x HIDDEN`.
    pub h: Vec<f32>,
    /// The LSTM's cell state after the step, `BEAM x HIDDEN`.
    pub c: Vec<f32>,
}

impl Speaker {
    /// Loads a speaker from ONNX bytes and its vocabulary JSON (`{"words": [...]}`).
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::net::NetError;
    /// use pickplace::lang::speaker::Speaker;
    /// let bad = Speaker::from_bytes(b"not onnx", r#"{"words": ["<pad>", "<unk>"]}"#);
    /// assert!(matches!(bad, Err(NetError::Load(_))));
    /// ```
    pub fn from_bytes(model: &[u8], vocab: &str) -> Result<Speaker, NetError> {
        let words = vocab_words(vocab)?;
        let model =
            Model::tract(model, &step_inputs(&[], &[], &[], &[])).map_err(NetError::Load)?;
        Ok(Speaker { model, words })
    }

    /// Loads a speaker to run with ONNX Runtime (the `ort` feature; the library is loaded
    /// at run time from `ORT_DYLIB_PATH`).
    #[cfg(feature = "ort")]
    pub fn from_bytes_ort(model: &[u8], vocab: &str) -> Result<Speaker, NetError> {
        let words = vocab_words(vocab)?;
        let model = Model::ort(model).map_err(NetError::Load)?;
        Ok(Speaker { model, words })
    }

    /// The committed PR2 speaker under ONNX Runtime (see [`Speaker::from_bytes_ort`]).
    #[cfg(feature = "ort")]
    pub fn pr2_ort() -> Result<Speaker, NetError> {
        Speaker::from_bytes_ort(MODEL, VOCAB)
    }

    /// Which runtime runs it: `"tract"` or `"onnxruntime"`.
    pub fn runtime(&self) -> &'static str {
        self.model.runtime()
    }

    /// The committed PR2 speaker (loaded once per process), run by tract.
    ///
    /// # Examples
    /// ```
    /// let s = pickplace::lang::speaker::Speaker::pr2();
    /// assert_eq!(s.runtime(), "tract");
    /// assert_eq!(s.vocab_len(), 40);
    /// ```
    pub fn pr2() -> &'static Speaker {
        static S: OnceLock<Speaker> = OnceLock::new();
        S.get_or_init(|| Speaker::from_bytes(MODEL, VOCAB).expect("the committed speaker loads"))
    }

    /// The vocabulary size (the listener's, word 0 the start and the end).
    pub fn vocab_len(&self) -> usize {
        self.words.len()
    }

    /// One decoding step for [`BEAM`] rows: each row's features, previous word (0 at the
    /// start) and LSTM state (zeros at the start).
    pub fn step(
        &self,
        features: &[[f32; OBJECT_FEATURES]; BEAM],
        words: &[i64; BEAM],
        h: &[f32],
        c: &[f32],
    ) -> Result<StepOutput, NetError> {
        if h.len() != BEAM * HIDDEN || c.len() != BEAM * HIDDEN {
            return Err(NetError::Run(format!(
                "the state has {} and {} values; {} expected",
                h.len(),
                c.len(),
                BEAM * HIDDEN
            )));
        }
        let f: Vec<f32> = features.iter().flatten().copied().collect();
        let mut out = self
            .model
            .run(&step_inputs(&f, words, h, c))
            .map_err(NetError::Run)?;
        if out.len() != 3 {
            return Err(NetError::Run(format!("{} outputs; 3 expected", out.len())));
        }
        let c = out.pop().expect("three");
        let h = out.pop().expect("three");
        let logp = out.pop().expect("three");
        Ok(StepOutput { logp, h, c })
    }

    /// Beam search for the segment with `features`: every step extends the live beams by
    /// every word but `<unk>`, keeps the [`BEAM`] best extensions (ties broken by the word
    /// ids) and moves those that end to the finished list. Returns the finished
    /// expressions, best first, with their log-probabilities (as
    /// `training/train_speaker.py`'s `beam_search`).
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::features::truth_views;
    /// use pickplace::lang::net::object_features;
    /// use pickplace::lang::speaker::Speaker;
    /// let scene = pickplace::world::scenes::random_scene(5, 0.03);
    /// let f = object_features(&truth_views(&scene));
    /// let beams = Speaker::pr2().beams(&f[0]).unwrap();
    /// assert!(!beams.is_empty());
    /// assert!(beams.windows(2).all(|w| w[0].0 >= w[1].0));
    /// ```
    pub fn beams(&self, features: &[f32; OBJECT_FEATURES]) -> Result<Vec<(f64, String)>, NetError> {
        let v = self.words.len();
        let rows = [*features; BEAM];
        // (log-probability, word ids, row of its state)
        let mut live: Vec<(f64, Vec<usize>, usize)> = vec![(0.0, Vec::new(), 0)];
        let mut h = vec![0f32; BEAM * HIDDEN];
        let mut c = vec![0f32; BEAM * HIDDEN];
        let mut done: Vec<(f64, Vec<usize>)> = Vec::new();
        for _ in 0..=MAX_LEN {
            if live.is_empty() {
                break;
            }
            let mut words = [0i64; BEAM];
            let mut hs = vec![0f32; BEAM * HIDDEN];
            let mut cs = vec![0f32; BEAM * HIDDEN];
            for (b, (_, ids, row)) in live.iter().enumerate() {
                words[b] = ids.last().map_or(0, |&w| w as i64);
                hs[b * HIDDEN..(b + 1) * HIDDEN]
                    .copy_from_slice(&h[row * HIDDEN..(row + 1) * HIDDEN]);
                cs[b * HIDDEN..(b + 1) * HIDDEN]
                    .copy_from_slice(&c[row * HIDDEN..(row + 1) * HIDDEN]);
            }
            let out = self.step(&rows, &words, &hs, &cs)?;
            let mut cand: Vec<(f64, Vec<usize>, usize)> = Vec::new();
            for (b, (score, ids, _)) in live.iter().enumerate() {
                for w in 0..v {
                    if w == UNK
                        || (w == END && ids.is_empty())
                        || (w != END && ids.len() >= MAX_LEN)
                    {
                        continue;
                    }
                    let mut next = ids.clone();
                    next.push(w);
                    cand.push((score + f64::from(out.logp[b * v + w]), next, b));
                }
            }
            cand.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
            cand.truncate(BEAM);
            live.clear();
            for (score, mut ids, b) in cand {
                if ids.last() == Some(&END) {
                    ids.pop();
                    done.push((score, ids));
                } else {
                    live.push((score, ids, b));
                }
            }
            h = out.h;
            c = out.c;
        }
        done.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
        done.truncate(BEAM);
        Ok(done
            .into_iter()
            .map(|(s, ids)| {
                let text: Vec<&str> = ids.iter().map(|&i| self.words[i].as_str()).collect();
                (s, text.join(" "))
            })
            .collect())
    }
}

/// A generated description of one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// The phrase (without "the").
    pub text: String,
    /// It parsed.
    pub expr: Expr,
    /// Its log-probability under the speaker.
    pub logp: f64,
    /// The hand-built comprehension's margin: the segment's score over the next best.
    pub margin: f64,
    /// The listener network's margin.
    pub listener_margin: f64,
}

/// The speaker's expression for view `i`, re-ranked by comprehension: of the beams that
/// parse and that the dialogue's grounding ([`ground`] with the default options) takes
/// for `i` without a question, the one the listener network separates best (`None` when no beam does; the
/// caller falls back to [`super::ground::describe_by_templates`]).
///
/// # Examples
/// ```
/// use pickplace::lang::features::truth_views;
/// use pickplace::lang::ground::{GroundOptions, ground};
/// use pickplace::lang::speaker::generate;
/// let scene = pickplace::world::scenes::random_scene(11, 0.03);
/// let views = truth_views(&scene);
/// let g = generate(&views, 0).expect("a description");
/// let back = ground(&views, &g.expr, None, &GroundOptions::default()).unwrap();
/// assert_eq!(back.best, 0);
/// ```
pub fn generate(views: &[SegmentView], i: usize) -> Option<Generated> {
    if i >= views.len() {
        return None;
    }
    let feats = object_features(views);
    let beams = Speaker::pr2().beams(&feats[i]).ok()?;
    let opts = GroundOptions::default();
    let margin_of = |s: &[f64]| {
        let other = (0..s.len())
            .filter(|&k| k != i)
            .map(|k| s[k])
            .fold(f64::NEG_INFINITY, f64::max);
        if other.is_finite() { s[i] - other } else { 1.0 }
    };
    let mut best: Option<Generated> = None;
    for (logp, text) in beams {
        let Ok(expr) = parse_expression(&text) else {
            continue;
        };
        // The dialogue's own grounding must take it for `i` without a question.
        if !ground(views, &expr, None, &opts).is_ok_and(|g| g.best == i && !g.ambiguous) {
            continue;
        }
        let margin = margin_of(&scores(views, &expr, None));
        let Ok(ls) = Listener::pr2().scores(views, &text) else {
            continue;
        };
        let listener_margin = margin_of(&ls);
        if best
            .as_ref()
            .is_none_or(|b| listener_margin > b.listener_margin)
        {
            best = Some(Generated {
                text,
                expr,
                logp,
                margin,
                listener_margin,
            });
        }
    }
    best
}
