//! The learned listener: a compact MAttNet-style comprehension network (Yu et al. 2018)
//! trained by `training/train_listener.py` on data that `examples/grounding_data.rs`
//! renders from the world, exported to ONNX (`models/listener.onnx`) and run here with
//! `tract-onnx`, or with ONNX Runtime behind the `ort` feature ([`Listener::from_bytes_ort`]).
//!
//! The network reads the expression's words (a word embedding plus an embedding of the
//! word's lexicon class, see [`word_class`], so that a synonym it never saw in training
//! still carries the keyword spotter's meaning) with a bidirectional LSTM; three phrase
//! attentions and module weights split it between a subject module (the segment's colour,
//! category and shape), a location module (its place on the table and offsets to up to
//! five other segments with their colour and category likeness) and a relationship module
//! (offsets, size and appearance of up to five nearby segments, the best one taken). The
//! score of a segment is the module-weighted sum of cosine similarities, in [-1, 1].
//!
//! The features are computed here, from [`SegmentView`]s only (what the camera sees), by
//! the same code for the training data and for inference.

use std::sync::OnceLock;

use crate::onnx::{Input, Model};
use thiserror::Error;

use super::features::{NUM_FEATURES, SegmentView};
use super::parse::{tokenize, word_class};

/// Tokens per expression (longer ones are cut).
pub const MAX_TOKENS: usize = 16;
/// Segments per network call (more are scored in several calls).
pub const MAX_OBJECTS: usize = 12;
/// Other segments the location and relationship modules look at.
pub const NEIGHBOURS: usize = 5;
/// Subject features: colour (10), category (10), shape.
pub const SUBJECT_FEATURES: usize = 20 + NUM_FEATURES;
/// Location features: own place and size (5), then per neighbour offset (2), present,
/// category likeness, colour likeness.
pub const LOCATION_FEATURES: usize = 5 + NEIGHBOURS * 5;
/// Relationship features per neighbour: offset (2), present, length, height, colour (10),
/// category (10).
pub const RELATION_FEATURES: usize = 25;
/// Features per segment.
pub const OBJECT_FEATURES: usize =
    SUBJECT_FEATURES + LOCATION_FEATURES + NEIGHBOURS * RELATION_FEATURES;

/// Errors of the listener.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum NetError {
    /// The ONNX model or its vocabulary could not be loaded.
    #[error("the listener model could not be loaded: {0}")]
    Load(String),
    /// Running the network failed.
    #[error("the listener failed to run: {0}")]
    Run(String),
    /// The expression has no words.
    #[error("the expression is empty")]
    Empty,
    /// More feature rows than one call takes.
    #[error("{0} feature rows in one call; at most {MAX_OBJECTS}")]
    TooManyRows(usize),
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The network's input features of every view (in view order), `OBJECT_FEATURES` each.
///
/// # Examples
/// ```
/// let scene = pickplace::world::scenes::random_scene(4, 0.03);
/// let f = pickplace::lang::net::object_features(&pickplace::lang::features::truth_views(&scene));
/// assert_eq!(f.len(), scene.objects.len());
/// ```
pub fn object_features(views: &[SegmentView]) -> Vec<[f32; OBJECT_FEATURES]> {
    let n = views.len();
    (0..n)
        .map(|i| {
            let v = &views[i];
            let mut f = [0f32; OBJECT_FEATURES];
            let mut k = 0;
            let mut put = |f: &mut [f32; OBJECT_FEATURES], x: f64| {
                f[k] = x as f32;
                k += 1;
            };
            for &c in &v.color {
                put(&mut f, c);
            }
            for &c in &v.category {
                put(&mut f, c);
            }
            for &s in &v.shape {
                put(&mut f, s);
            }
            put(&mut f, (v.centre.x - 0.65) / 0.2);
            put(&mut f, v.centre.y / 0.3);
            put(&mut f, v.extent.x / 0.1);
            put(&mut f, v.extent.y / 0.1);
            put(&mut f, v.height / 0.1);
            // The others, nearest first.
            let mut others: Vec<usize> = (0..n).filter(|&j| j != i).collect();
            others.sort_by(|&a, &b| {
                let da = (views[a].centre - v.centre).norm();
                let db = (views[b].centre - v.centre).norm();
                da.total_cmp(&db).then(a.cmp(&b))
            });
            others.truncate(NEIGHBOURS);
            for slot in 0..NEIGHBOURS {
                if let Some(&j) = others.get(slot) {
                    let o = &views[j];
                    let d = o.centre - v.centre;
                    put(&mut f, d.x / 0.2);
                    put(&mut f, d.y / 0.2);
                    put(&mut f, 1.0);
                    put(&mut f, dot(&o.category, &v.category));
                    put(&mut f, dot(&o.color, &v.color));
                } else {
                    for _ in 0..5 {
                        put(&mut f, 0.0);
                    }
                }
            }
            for slot in 0..NEIGHBOURS {
                if let Some(&j) = others.get(slot) {
                    let o = &views[j];
                    let d = o.centre - v.centre;
                    put(&mut f, d.x / 0.2);
                    put(&mut f, d.y / 0.2);
                    put(&mut f, 1.0);
                    put(&mut f, o.extent.x / 0.1);
                    put(&mut f, o.height / 0.1);
                    for &c in &o.color {
                        put(&mut f, c);
                    }
                    for &c in &o.category {
                        put(&mut f, c);
                    }
                } else {
                    for _ in 0..RELATION_FEATURES {
                        put(&mut f, 0.0);
                    }
                }
            }
            debug_assert_eq!(k, OBJECT_FEATURES);
            f
        })
        .collect()
}

/// Lexicon class of filler words.
const FILLER: usize = 28;

/// The word tokens of an expression and their lexicon classes, as the network reads them:
/// filler words at either end are dropped ("could you pick up the red cup and" reads as
/// "red cup"), at most [`MAX_TOKENS`] kept.
///
/// # Examples
/// ```
/// let t = pickplace::lang::net::expression_tokens("could you pick up the red cup and");
/// assert_eq!(t.iter().map(|x| x.0.as_str()).collect::<Vec<_>>(), ["red", "cup"]);
/// ```
pub fn expression_tokens(text: &str) -> Vec<(String, usize)> {
    let words = tokenize(text);
    let t: Vec<(String, usize)> = words
        .iter()
        .enumerate()
        .map(|(k, w)| {
            // "can you ...": the verb, not a can.
            let verb = w == "can" && words.get(k + 1).is_some_and(|n| n == "you");
            (w.clone(), if verb { FILLER } else { word_class(w) })
        })
        .collect();
    let a = t.iter().position(|x| x.1 != FILLER).unwrap_or(t.len());
    let b = t.iter().rposition(|x| x.1 != FILLER).map_or(a, |k| k + 1);
    t[a..b.max(a)].iter().take(MAX_TOKENS).cloned().collect()
}

/// The listener network, ready to run.
pub struct Listener {
    model: Model,
    vocab: std::collections::HashMap<String, i64>,
}

impl std::fmt::Debug for Listener {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Listener")
            .field("vocab", &self.vocab.len())
            .finish()
    }
}

/// The committed model.
const MODEL: &[u8] = include_bytes!("../../models/listener.onnx");
/// Its vocabulary: `{"words": [...]}`, id = index (0 padding, 1 unknown).
const VOCAB: &str = include_str!("../../models/listener_vocab.json");

/// The words of a vocabulary file (`{"words": [...]}`), id = index; the speaker reads the
/// same file.
pub(crate) fn vocab_words(vocab: &str) -> Result<Vec<String>, NetError> {
    #[derive(serde::Deserialize)]
    struct Vocab {
        words: Vec<String>,
    }
    let v: Vocab = serde_json::from_str(vocab).map_err(|e| NetError::Load(e.to_string()))?;
    Ok(v.words)
}

fn parse_vocab(vocab: &str) -> Result<std::collections::HashMap<String, i64>, NetError> {
    Ok(vocab_words(vocab)?
        .into_iter()
        .enumerate()
        .map(|(i, w)| (w, i as i64))
        .collect())
}

impl Listener {
    /// Loads a listener from ONNX bytes and its vocabulary JSON.
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::net::{Listener, NetError};
    /// let bad = Listener::from_bytes(b"not onnx", r#"{"words": ["<pad>", "<unk>"]}"#);
    /// assert!(matches!(bad, Err(NetError::Load(_))));
    /// assert!(matches!(Listener::from_bytes(b"", "{"), Err(NetError::Load(_))));
    /// ```
    pub fn from_bytes(model: &[u8], vocab: &str) -> Result<Listener, NetError> {
        let vocab = parse_vocab(vocab)?;
        let model = Model::tract(
            model,
            &[
                Input::I64(&[1, MAX_TOKENS], &[]),
                Input::I64(&[1, MAX_TOKENS], &[]),
                Input::F32(&[1, MAX_OBJECTS, OBJECT_FEATURES], &[]),
            ],
        )
        .map_err(NetError::Load)?;
        Ok(Listener { model, vocab })
    }

    /// Loads a listener to run with ONNX Runtime (the `ort` feature). The library is
    /// loaded at run time from `ORT_DYLIB_PATH` (for instance the `libonnxruntime.so` of
    /// the `onnxruntime` Python wheel); a missing library or a bad model is a
    /// [`NetError::Load`].
    #[cfg(feature = "ort")]
    pub fn from_bytes_ort(model: &[u8], vocab: &str) -> Result<Listener, NetError> {
        let vocab = parse_vocab(vocab)?;
        let model = Model::ort(model).map_err(NetError::Load)?;
        Ok(Listener { model, vocab })
    }

    /// The committed PR2 listener under ONNX Runtime (see [`Listener::from_bytes_ort`]).
    #[cfg(feature = "ort")]
    pub fn pr2_ort() -> Result<Listener, NetError> {
        Listener::from_bytes_ort(MODEL, VOCAB)
    }

    /// Which runtime runs it: `"tract"` or `"onnxruntime"`.
    pub fn runtime(&self) -> &'static str {
        self.model.runtime()
    }

    /// The committed PR2 listener (loaded once per process).
    ///
    /// # Examples
    /// ```
    /// let l = pickplace::lang::net::Listener::pr2();
    /// let (words, classes) = l.encode("the red bowl");
    /// assert!(words[0] > 1 && classes[0] == 1);
    /// ```
    pub fn pr2() -> &'static Listener {
        static L: OnceLock<Listener> = OnceLock::new();
        L.get_or_init(|| Listener::from_bytes(MODEL, VOCAB).expect("the committed listener loads"))
    }

    /// Word ids and classes of `text`, padded to [`MAX_TOKENS`] (see [`Listener::pr2`]).
    pub fn encode(&self, text: &str) -> ([i64; MAX_TOKENS], [i64; MAX_TOKENS]) {
        let mut w = [0i64; MAX_TOKENS];
        let mut c = [0i64; MAX_TOKENS];
        for (k, (word, class)) in expression_tokens(text).into_iter().enumerate() {
            w[k] = *self.vocab.get(&word).unwrap_or(&1);
            c[k] = class as i64;
        }
        (w, c)
    }

    /// Runs the network on encoded words and up to [`MAX_OBJECTS`] feature rows: one score
    /// per row.
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::net::{Listener, object_features};
    /// let scene = pickplace::world::scenes::random_scene(3, 0.03);
    /// let rows = object_features(&pickplace::lang::features::truth_views(&scene));
    /// let l = Listener::pr2();
    /// let (w, c) = l.encode("the left cup");
    /// assert_eq!(l.run(&w, &c, &rows).unwrap().len(), rows.len());
    /// let many = vec![rows[0]; 13];
    /// assert!(matches!(l.run(&w, &c, &many), Err(pickplace::lang::net::NetError::TooManyRows(13))));
    /// ```
    pub fn run(
        &self,
        words: &[i64; MAX_TOKENS],
        classes: &[i64; MAX_TOKENS],
        rows: &[[f32; OBJECT_FEATURES]],
    ) -> Result<Vec<f32>, NetError> {
        if rows.len() > MAX_OBJECTS {
            return Err(NetError::TooManyRows(rows.len()));
        }
        let mut obj = vec![0f32; MAX_OBJECTS * OBJECT_FEATURES];
        for (k, r) in rows.iter().enumerate() {
            obj[k * OBJECT_FEATURES..(k + 1) * OBJECT_FEATURES].copy_from_slice(r);
        }
        let out = self
            .model
            .run(&[
                Input::I64(&[1, MAX_TOKENS], words),
                Input::I64(&[1, MAX_TOKENS], classes),
                Input::F32(&[1, MAX_OBJECTS, OBJECT_FEATURES], &obj),
            ])
            .map_err(NetError::Run)?;
        Ok(out[0][..rows.len()].to_vec())
    }

    /// The score of every view for the expression `text` (cosine-weighted, in [-1, 1]).
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::features::truth_views;
    /// use pickplace::lang::net::Listener;
    /// let scene = pickplace::world::scenes::random_scene(2, 0.03);
    /// let views = truth_views(&scene);
    /// let s = Listener::pr2().scores(&views, "the red bowl").unwrap();
    /// assert_eq!(s.len(), views.len());
    /// assert!(s.iter().all(|v| (-1.0..=1.0).contains(v)));
    /// assert!(Listener::pr2().scores(&views, "please").is_err());
    /// ```
    pub fn scores(&self, views: &[SegmentView], text: &str) -> Result<Vec<f64>, NetError> {
        let (w, c) = self.encode(text);
        if w[0] == 0 {
            return Err(NetError::Empty);
        }
        let feats = object_features(views);
        let mut out = Vec::with_capacity(views.len());
        for chunk in feats.chunks(MAX_OBJECTS) {
            out.extend(self.run(&w, &c, chunk)?.into_iter().map(f64::from));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_drop_fillers_at_the_ends_and_the_verb_can() {
        let t: Vec<String> = expression_tokens("Could you pick up the red cup and")
            .into_iter()
            .map(|x| x.0)
            .collect();
        assert_eq!(t, ["red", "cup"]);
        let t = expression_tokens("can you grab the can left of the bowl");
        assert_eq!(t[0].0, "can");
        assert_eq!(t[0].1, 11 + 7, "the second `can` is the category");
        assert!(expression_tokens("please").is_empty());
    }

    #[test]
    fn unknown_words_encode_as_unk_with_their_class() {
        let l = Listener::pr2();
        let (w, c) = l.encode("the scarlet glorp");
        // "scarlet" is a colour the lexicon knows; whether or not training saw the word,
        // its class is red.
        assert_eq!(c[0], 1);
        assert_eq!(w[1], 1, "`glorp` is unknown");
        assert_eq!(c[1], 0);
        assert_eq!(w[2], 0, "padding");
    }

    #[test]
    fn features_have_the_documented_width() {
        let scene = crate::world::scenes::random_scene(3, 0.03);
        let v = crate::lang::features::truth_views(&scene);
        let f = object_features(&v);
        assert_eq!(f.len(), v.len());
        assert!(f.iter().all(|r| r.iter().all(|x| x.is_finite())));
        // The first neighbour slot is present whenever there is another object.
        assert_eq!(f[0][SUBJECT_FEATURES + 5 + 2], 1.0);
    }
}
