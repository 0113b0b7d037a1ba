//! Instruction understanding by keyword spotting over synonyms, as the seed paper did:
//! sequences of steps, each a pick clause (the target's description) and an optional place
//! clause (relation and reference), pronouns for the held or last object, and the
//! operator's replies (yes, no, corrections).

use thiserror::Error;

use crate::place::Relation;
use crate::world::{Category, Color};

/// Errors of [`parse_instruction`] and [`parse_expression`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseError {
    /// Nothing to parse.
    #[error("the instruction is empty")]
    Empty,
    /// Words the parser does not know (it never guesses past them).
    #[error("unknown word{} {}: try colours (red, blue ...), objects (mug, bowl ...), places (left, behind, in ...)", if .0.len() > 1 { "s" } else { "" }, .0.iter().map(|w| format!("`{w}`")).collect::<Vec<_>>().join(", "))]
    UnknownWords(Vec<String>),
    /// A step names no object to pick.
    #[error("no object to pick in `{0}`")]
    NoTarget(String),
    /// A place clause names a relation but no reference object.
    #[error("`{0}` says where but not relative to what")]
    NoReference(String),
    /// Longer than any instruction needs to be ([`MAX_INSTRUCTION_CHARS`]).
    #[error("the instruction is {chars} characters long (at most {max}): `{excerpt}`")]
    TooLong {
        /// Its length in characters.
        chars: usize,
        /// The limit.
        max: usize,
        /// Its beginning, for the message.
        excerpt: String,
    },
}

/// Longest instruction, expression or reply the parser reads, in characters. A spoken
/// instruction with several steps fits in a few hundred; past this a text is not an
/// instruction, and an error quoting it whole would bury the diagnosis.
pub const MAX_INSTRUCTION_CHARS: usize = 1000;

/// Characters of the input an error quotes at most.
const EXCERPT_CHARS: usize = 60;

/// `s` cut to [`EXCERPT_CHARS`] characters, with an ellipsis when cut.
fn excerpt(s: &str) -> String {
    let mut chars = s.chars();
    let head: String = chars.by_ref().take(EXCERPT_CHARS).collect();
    if chars.next().is_some() {
        format!("{}...", head.trim_end())
    } else {
        head
    }
}

/// Refuses texts the parser should not try to read: longer than [`MAX_INSTRUCTION_CHARS`],
/// or holding symbols that are neither letters, digits nor punctuation (emoji, pictographs,
/// control characters), whose words are reported as unknown rather than dropped: dropping
/// them would leave a sentence that says something else.
fn screen(s: &str) -> Result<(), ParseError> {
    let chars = s.chars().count();
    if chars > MAX_INSTRUCTION_CHARS {
        return Err(ParseError::TooLong {
            chars,
            max: MAX_INSTRUCTION_CHARS,
            excerpt: excerpt(s),
        });
    }
    // Punctuation people type, ASCII or typographic (quotes, dashes, ellipses).
    let readable = |c: char| {
        c.is_alphanumeric()
            || c.is_whitespace()
            || c.is_ascii_punctuation()
            || matches!(
                c,
                '\u{2018}'
                    | '\u{2019}'
                    | '\u{201c}'
                    | '\u{201d}'
                    | '\u{2013}'
                    | '\u{2014}'
                    | '\u{2026}'
                    | '\u{00a0}'
                    | '\u{00bf}'
                    | '\u{00a1}'
                    | '\u{00ab}'
                    | '\u{00bb}'
            )
    };
    let odd: Vec<String> = s
        .split_whitespace()
        .filter(|w| !w.chars().all(readable))
        .map(excerpt)
        .collect();
    if odd.is_empty() {
        Ok(())
    } else {
        Err(ParseError::UnknownWords(odd))
    }
}

/// A location word, relative to the other candidates (MAttNet's location module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Location {
    /// Largest y.
    Left,
    /// Smallest y.
    Right,
    /// The middle one in y.
    Middle,
    /// Smallest x (closest to the robot).
    Front,
    /// Largest x.
    Back,
}

impl Location {
    /// The word used in generated expressions.
    pub fn word(self) -> &'static str {
        match self {
            Location::Left => "left",
            Location::Right => "right",
            Location::Middle => "middle",
            Location::Front => "front",
            Location::Back => "back",
        }
    }
}

/// A size word, relative to the other candidates (the biggest of them, the tallest ...).
///
/// # Examples
/// ```
/// use pickplace::lang::parse::{Size, parse_expression};
/// assert_eq!(parse_expression("the tallest bottle").unwrap().sizes, vec![Size::Tall]);
/// assert_eq!(parse_expression("the tiny red cup").unwrap().sizes, vec![Size::Small]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Size {
    /// Largest volume ("big", "largest").
    Big,
    /// Smallest volume ("small", "tiny").
    Small,
    /// Highest top ("tall", "tallest").
    Tall,
    /// Lowest top ("short", "flat").
    Short,
}

fn ordinal_word(w: &str) -> Option<usize> {
    Some(match w {
        "first" | "1st" => 1,
        "second" | "2nd" => 2,
        "third" | "3rd" => 3,
        "fourth" | "4th" => 4,
        "fifth" | "5th" => 5,
        _ => return None,
    })
}

fn size_word(w: &str) -> Option<Size> {
    Some(match w {
        "big" | "bigger" | "biggest" | "large" | "larger" | "largest" | "huge" | "giant" => {
            Size::Big
        }
        "small" | "smaller" | "smallest" | "little" | "littlest" | "tiny" | "tiniest" => {
            Size::Small
        }
        "tall" | "taller" | "tallest" | "high" | "higher" | "highest" => Size::Tall,
        "short" | "shorter" | "shortest" | "low" | "lower" | "lowest" | "flat" | "flatter"
        | "flattest" => Size::Short,
        _ => return None,
    })
}

/// A referring expression.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Expr {
    /// "it", "that": the held or last object.
    pub pronoun: bool,
    /// Colour named.
    pub color: Option<Color>,
    /// Categories the noun allows (one, or several for words like "container").
    pub categories: Vec<Category>,
    /// Location words.
    pub locations: Vec<Location>,
    /// Size words.
    pub sizes: Vec<Size>,
    /// An ordinal counted from a side ("the second cup from the left": `(2, Left)`; without
    /// a side, from the left).
    pub nth: Option<(usize, Location)>,
    /// A relation to another object ("the cup left of the bowl").
    pub related: Option<(Relation, Box<Expr>)>,
    /// An object it stands beside, on either side ("the cup next to the bowl").
    pub beside: Option<Box<Expr>>,
    /// The words it came from.
    pub text: String,
}

impl Expr {
    /// The words that describe the object, without a leading verb ("pick up the red can"
    /// gives "the red can"), for messages about it.
    ///
    /// # Examples
    /// ```
    /// use pickplace::lang::parse::parse_instruction;
    /// let i = parse_instruction("please pick up the red can").unwrap();
    /// assert_eq!(i.steps[0].target.phrase(), "the red can");
    /// let i = parse_instruction("pick up the red can and put it in the box").unwrap();
    /// assert_eq!(i.steps[0].target.phrase(), "the red can");
    /// ```
    pub fn phrase(&self) -> String {
        let words: Vec<&str> = self.text.split_whitespace().collect();
        let lead = words
            .iter()
            .take_while(|w| {
                matches!(
                    **w,
                    "pick"
                        | "up"
                        | "grab"
                        | "take"
                        | "lift"
                        | "get"
                        | "fetch"
                        | "grasp"
                        | "hold"
                        | "me"
                        | "please"
                        | "pls"
                        | "and"
                        | "now"
                        | "first"
                ) || PLACE_VERBS.contains(w)
            })
            .count();
        let tail = words[lead..]
            .iter()
            .rev()
            .take_while(|w| matches!(**w, "and" | "then" | "please" | "pls" | "now"))
            .count();
        if lead + tail >= words.len() {
            return self.text.clone();
        }
        words[lead..words.len() - tail].join(" ")
    }

    /// Whether it says anything about an object.
    pub fn is_empty(&self) -> bool {
        !self.pronoun
            && self.color.is_none()
            && self.categories.is_empty()
            && self.locations.is_empty()
            && self.sizes.is_empty()
            && self.nth.is_none()
            && self.related.is_none()
            && self.beside.is_none()
    }
}

/// One pick-and-place step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What to pick.
    pub target: Expr,
    /// Where to put it, if said.
    pub place: Option<(Relation, Expr)>,
    /// The words of the step.
    pub text: String,
    /// Other readings of the same words ("put the cup left of the bowl in the box" splits
    /// at either relation), for the grounding to choose among by how well they fit the scene.
    pub alternatives: Vec<(Expr, Option<(Relation, Expr)>)>,
    /// The place clause said "beside" ("next to", "close to"): `place` holds
    /// [`Relation::Left`], and either side will do ([`crate::lang::ground::side_beside`]
    /// picks one).
    pub beside: bool,
}

/// A parsed instruction: steps in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Instruction {
    /// The steps.
    pub steps: Vec<Step>,
}

/// An operator's reply to "Do you mean ...?".
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// Yes.
    Yes,
    /// No.
    No,
    /// No, and a new description ("no, the banana on the right").
    Correction(Expr),
}

pub(crate) fn color_word(w: &str) -> Option<Color> {
    Some(match w {
        "red" | "crimson" | "scarlet" | "maroon" | "burgundy" | "cherry" | "reddish" => Color::Red,
        "green" | "lime" | "olive" | "emerald" | "greenish" => Color::Green,
        "blue" | "navy" | "cyan" | "turquoise" | "teal" | "azure" | "bluish" => Color::Blue,
        "yellow" | "golden" | "gold" | "amber" | "lemon" | "yellowish" => Color::Yellow,
        "orange" | "tangerine" | "orangish" => Color::Orange,
        "purple" | "violet" | "lilac" | "lavender" | "mauve" | "purplish" => Color::Purple,
        "white" | "ivory" | "cream" => Color::White,
        "black" | "ebony" | "charcoal" => Color::Black,
        "pink" | "rose" | "magenta" | "fuchsia" | "pinkish" => Color::Pink,
        "brown" | "beige" | "tan" | "chocolate" | "brownish" => Color::Brown,
        _ => return None,
    })
}

pub(crate) fn category_word(w: &str) -> Option<Vec<Category>> {
    use Category::*;
    Some(match w {
        "mug" | "mugs" | "coffeemug" => vec![Mug],
        "cup" | "cups" | "glass" | "tumbler" | "beaker" => vec![Cup],
        "bowl" | "bowls" | "pot" | "tub" => vec![Bowl],
        "box" | "boxes" | "crate" | "bin" | "tray" | "basket" | "carton" | "package" | "parcel" => {
            vec![Box]
        }
        "ball" | "balls" | "sphere" | "orb" => vec![Ball],
        "banana" | "bananas" => vec![Banana],
        "bottle" | "bottles" | "flask" | "vase" => vec![Bottle],
        "can" | "cans" | "tin" | "soda" => vec![Can],
        "plate" | "plates" | "dish" | "saucer" => vec![Plate],
        "block" | "blocks" | "cube" | "cubes" | "brick" | "bricks" | "cuboid" => vec![Block],
        "container" | "containers" => vec![Bowl, Box],
        "cylinder" | "cylinders" | "cylindrical" => vec![Can, Bottle, Cup],
        "jar" | "jars" => vec![Can, Bottle],
        "fruit" => vec![Banana],
        // Generic nouns: any category.
        "thing" | "things" | "object" | "objects" | "one" | "item" | "items" | "toy" => vec![],
        _ => return None,
    })
}

fn location_word(w: &str) -> Option<Location> {
    Some(match w {
        "left" | "leftmost" => Location::Left,
        "right" | "rightmost" => Location::Right,
        "middle" | "center" | "centre" | "central" => Location::Middle,
        "front" | "closest" | "nearest" | "near" | "frontmost" => Location::Front,
        "back" | "far" | "farthest" | "furthest" | "rear" | "backmost" | "behind" => Location::Back,
        _ => return None,
    })
}

/// Words that carry no meaning for grounding.
fn filler(w: &str) -> bool {
    matches!(
        w,
        "the"
            | "a"
            | "an"
            | "please"
            | "pls"
            | "could"
            | "can"
            | "would"
            | "will"
            | "you"
            | "kindly"
            | "robot"
            | "hey"
            | "now"
            | "for"
            | "me"
            | "thanks"
            | "thank"
            | "i"
            | "want"
            | "to"
            | "like"
            | "need"
            | "up"
            | "pick"
            | "grab"
            | "take"
            | "lift"
            | "get"
            | "fetch"
            | "grasp"
            | "hold"
            | "and"
            | "it's"
            | "of"
            | "is"
            | "that's"
            | "which"
            | "colored"
            | "coloured"
            | "little"
            | "small"
            | "big"
            | "large"
            | "one's"
            | "side"
            | "hand"
            | "give"
            | "further"
            | "farther"
            | "bit"
            | "slightly"
            | "somewhat"
            | "more"
            | "off"
            | "towards"
            | "toward"
            // Shades and materials, and the first word of compound nouns ("soda can",
            // "tennis ball"): the head noun and the colour carry the meaning.
            | "dark"
            | "light"
            | "bright"
            | "pale"
            | "deep"
            | "vivid"
            | "pastel"
            | "shiny"
            | "glossy"
            | "matte"
            | "plain"
            | "solid"
            | "round"
            | "square"
            | "rectangular"
            | "spherical"
            | "cubic"
            | "curved"
            | "long"
            | "empty"
            | "open"
            | "hollow"
            | "plastic"
            | "paper"
            | "metal"
            | "metallic"
            | "ceramic"
            | "rubber"
            | "wooden"
            | "cardboard"
            | "coke"
            | "cola"
            | "beer"
            | "juice"
            | "milk"
            | "tea"
            | "water"
            | "wine"
            | "drinking"
            | "tennis"
            | "soccer"
            | "cereal"
            | "shoe"
            | "storage"
            | "salad"
            | "soup"
            | "dinner"
            | "lego"
            | "colour"
            | "color"
            | "throw"
            | "toss"
            | "chuck"
            | "dump"
            | "plop"
            | "deposit"
            | "goes"
            | "belongs"
            | "place"
            | "put"
            | "set"
            | "drop"
            | "move"
            | "leave"
            | "lay"
            | "position"
            | "bring"
            | "carry"
            | "there"
            | "over"
            | "just"
            | "go"
            | "ahead"
            | "let's"
            | "let"
            | "us"
            | "yours"
            | "your"
            | "on"
            | "table"
            | "standing"
            | "lying"
            | "sitting"
            | "located"
            | "at"
            | "from"
            | "with"
            | "by"
            | "here"
            | "okay"
            | "ok"
            | "so"
            | "then"
            | "also"
            | "most"
            | "very"
            | "much"
            | "really"
            | "some"
            | "down"
            | "coffee"
            | "carefully"
            | "gently"
            | "quickly"
            | "again"
            | "away"
            | "first"
            | "stick"
            | "stand"
            | "store"
            | "insert"
            | "transfer"
            | "relocate"
            | "shift"
            | "slide"
            | "pop"
            | "stash"
            | "should"
            | "must"
            | "try"
            | "able"
    )
}

/// Number of lexicon classes of [`word_class`].
pub const NUM_WORD_CLASSES: usize = 31;

/// The lexicon's class of a word, the keyword spotting's knowledge handed to the learned
/// listener beside the word itself: 0 unknown or structural, 1..=10 colours and 11..=20
/// categories (in `ALL` order), 21 container, 22 generic noun, 23..=27 locations (left,
/// right, middle, front, back), 28 filler, 29 pronoun, 30 relation word.
///
/// # Examples
/// ```
/// use pickplace::lang::parse::word_class;
/// assert_eq!(word_class("scarlet"), word_class("red"));
/// assert_eq!(word_class("leftmost"), 23);
/// assert_eq!(word_class("glorp"), 0);
/// ```
pub fn word_class(w: &str) -> usize {
    if let Some(c) = color_word(w) {
        return 1 + Color::ALL.iter().position(|x| *x == c).unwrap_or(0);
    }
    if let Some(cs) = category_word(w) {
        return match cs.len() {
            0 => 22,
            1 => 11 + Category::ALL.iter().position(|x| *x == cs[0]).unwrap_or(0),
            _ => 21,
        };
    }
    if let Some(l) = location_word(w) {
        return 23 + l as usize;
    }
    if is_pronoun(w) {
        return 29;
    }
    if matches!(
        w,
        "of" | "in" | "inside" | "into" | "onto" | "on" | "top" | "atop" | "within" | "before"
    ) {
        return 30;
    }
    if filler(w) {
        return 28;
    }
    0
}

/// Lower-case word tokens of `s` (letters, digits and apostrophes).
///
/// # Examples
/// ```
/// assert_eq!(pickplace::lang::parse::tokenize("The RED cup, please!"), ["the", "red", "cup", "please"]);
/// ```
pub fn tokenize(s: &str) -> Vec<String> {
    s.to_lowercase()
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '\'' {
                c
            } else {
                ' '
            }
        })
        .collect::<String>()
        .split_whitespace()
        .map(|w| w.trim_matches('\'').to_owned())
        .filter(|w| !w.is_empty())
        .collect()
}

/// Whether `w` can begin a noun phrase (an article, a colour, an object word, a pronoun).
fn starts_object(w: &str) -> bool {
    matches!(w, "the" | "a" | "an" | "this" | "that" | "it" | "them")
        || color_word(w).is_some()
        || category_word(w).is_some()
}

/// Rewrites the many ways people say a relation or a clause into the forms the parser reads,
/// so that rarer phrasings mean what the common ones do: "in back of", "at the rear of" and
/// "on the far side of" become "behind"; "on the left-hand side of", "left side of" and
/// "left to" become "to the left of"; "on the near side of" and "at the front of" become
/// "in front of"; "above" and "over the" become "on top of"; "next to", "close to", "near
/// the" and "alongside" become "beside"; "the bowl's left" becomes "to the left of the
/// bowl"; "right" before a relation ("right behind") and the relative pronouns of "that is
/// red" are dropped.
///
/// # Examples
/// ```
/// use pickplace::lang::parse::{normalize, tokenize};
/// let n = |s: &str| normalize(tokenize(s)).join(" ");
/// assert_eq!(n("put it in back of the bowl"), "put it behind the bowl");
/// assert_eq!(n("on the right-hand side of the box"), "to the right of the box");
/// assert_eq!(n("put it to the bowl's left"), "put it to the left of the bowl");
/// assert_eq!(n("the mug that is red right next to the can"), "the mug red beside the can");
/// ```
pub fn normalize(t: Vec<String>) -> Vec<String> {
    let side = |w: &str| matches!(w, "left" | "right");
    let mut out: Vec<String> = Vec::with_capacity(t.len());
    let w = |i: usize| t.get(i).map(String::as_str).unwrap_or("");
    let mut i = 0;
    while i < t.len() {
        let at = |k: usize| w(i + k);
        let emit = |out: &mut Vec<String>, words: &[&str]| {
            out.extend(words.iter().map(|x| (*x).to_owned()));
        };
        // A possessive side: "the (red) bowl's left (side)" -> "to the left of the (red) bowl".
        if let Some(stem) = at(0).strip_suffix("'s")
            && (category_word(stem).is_some() || color_word(stem).is_some())
            && matches!(at(1), "left" | "right" | "front" | "back" | "rear")
        {
            // The noun phrase before it, and the preposition before that.
            let mut start = out.len();
            while start > 0
                && (color_word(&out[start - 1]).is_some()
                    || location_word(&out[start - 1]).is_some()
                    || matches!(out[start - 1].as_str(), "the" | "a" | "an"))
            {
                start -= 1;
            }
            let np: Vec<String> = out[start..]
                .iter()
                .filter(|x| !matches!(x.as_str(), "the" | "a" | "an"))
                .cloned()
                .collect();
            if start > 0 && matches!(out[start - 1].as_str(), "to" | "on" | "at" | "in" | "by") {
                start -= 1;
            }
            out.truncate(start);
            match at(1) {
                "left" | "right" => emit(&mut out, &["to", "the", at(1), "of"]),
                "front" => emit(&mut out, &["in", "front", "of"]),
                _ => emit(&mut out, &["behind"]),
            }
            out.push("the".into());
            out.extend(np);
            out.push(stem.to_owned());
            i += match (at(2), at(3)) {
                ("hand", "side") => 4,
                ("side", _) => 3,
                _ => 2,
            };
            continue;
        }
        let prep = matches!(
            at(0),
            "on" | "to" | "at" | "by" | "in" | "towards" | "toward"
        );
        // "(on|to|at) the left(-hand) side of", "left(-hand) side of".
        let (lead, s) = if prep && at(1) == "the" {
            (2, at(2))
        } else {
            (0, at(0))
        };
        if side(s) || matches!(s, "lefthand" | "righthand") {
            let word = if s.starts_with("left") {
                "left"
            } else {
                "right"
            };
            let k = i + lead + 1;
            let used = match (w(k), w(k + 1), w(k + 2)) {
                ("hand", "side", "of") => Some(lead + 4),
                ("side", "of", _) => Some(lead + 3),
                _ if s.ends_with("hand") && w(k) == "side" && w(k + 1) == "of" => Some(lead + 3),
                // "left to the bowl" (not "to the left to").
                ("to", next, _) if lead == 0 && s == word && starts_object(next) => Some(1 + 1),
                _ => None,
            };
            if let Some(used) = used {
                emit(&mut out, &["to", "the", word, "of"]);
                i += used;
                continue;
            }
        }
        // Behind.
        let behind = if at(0) == "in" && at(1) == "back" && at(2) == "of" {
            Some(3)
        } else if prep && at(1) == "the" && matches!(at(2), "back" | "rear") && at(3) == "of" {
            Some(4)
        } else if prep
            && at(1) == "the"
            && matches!(at(2), "far" | "other" | "opposite" | "farther" | "further")
            && at(3) == "side"
            && at(4) == "of"
        {
            Some(5)
        } else if at(0) == "beyond" {
            Some(1)
        } else {
            None
        };
        if let Some(used) = behind {
            emit(&mut out, &["behind"]);
            i += used;
            continue;
        }
        // In front.
        let front = if prep
            && at(1) == "the"
            && matches!(at(2), "near" | "nearer" | "close" | "closer" | "front")
            && at(3) == "side"
            && at(4) == "of"
        {
            Some(5)
        } else if (prep && at(1) == "this" && at(2) == "side" && at(3) == "of")
            || (matches!(at(0), "at" | "to" | "in")
                && at(1) == "the"
                && at(2) == "front"
                && at(3) == "of")
        {
            Some(4)
        } else {
            None
        };
        if let Some(used) = front {
            emit(&mut out, &["in", "front", "of"]);
            i += used;
            continue;
        }
        // "put the cup back on the plate": a return, not the back row.
        if at(0) == "back"
            && matches!(
                at(1),
                "on" | "in" | "into" | "onto" | "inside" | "behind" | "beside" | "next" | "to"
            )
            && out
                .last()
                .is_some_and(|p| is_pronoun(p) || category_word(p).is_some_and(|c| !c.is_empty()))
        {
            i += 1;
            continue;
        }
        // "the mug in red": a colour, not a container.
        if at(0) == "in" && color_word(at(1)).is_some() && category_word(at(2)).is_none() {
            i += 1;
            continue;
        }
        // On top.
        if at(0) == "above" || (at(0) == "over" && starts_object(at(1)) && at(1) != "that") {
            emit(&mut out, &["on", "top", "of"]);
            i += 1;
            continue;
        }
        if at(0) == "on" && at(1) == "the" && at(2) == "top" && at(3) == "of" {
            emit(&mut out, &["on", "top", "of"]);
            i += 4;
            continue;
        }
        if (at(0) == "on" || at(0) == "up") && at(1) == "to" && starts_object(at(2)) {
            emit(&mut out, &["onto"]);
            i += 2;
            continue;
        }
        if at(0) == "in" && at(1) == "to" && starts_object(at(2)) {
            emit(&mut out, &["into"]);
            i += 2;
            continue;
        }
        // "the far left": the leftmost, not the back.
        if matches!(at(0), "far" | "very" | "extreme") && side(at(1)) {
            i += 1;
            continue;
        }
        // "the cup closest to the bowl" (not "closest to you", "nearest to the robot").
        if matches!(at(0), "closest" | "nearest")
            && at(1) == "to"
            && starts_object(at(2))
            && !matches!(at(2), "it" | "them" | "this" | "that")
            && !(at(2) == "the" && matches!(at(3), "robot" | "camera" | "edge"))
        {
            emit(&mut out, &["beside"]);
            i += 2;
            continue;
        }
        // Beside.
        let beside = match (at(0), at(1)) {
            ("next" | "close" | "closer" | "adjacent" | "near" | "nearer", "to") => Some(2),
            ("beside" | "besides" | "alongside", _) => Some(1),
            // "near the bowl" (not "the near cup").
            ("near" | "nearby" | "by", "the" | "a" | "an" | "it" | "this" | "that" | "them")
                if !out.is_empty() =>
            {
                Some(1)
            }
            _ => None,
        };
        if let Some(used) = beside {
            emit(&mut out, &["beside"]);
            i += used;
            continue;
        }
        // "right behind", "right next to": "right" only stresses the relation.
        if matches!(at(0), "right" | "just" | "directly" | "immediately")
            && (matches!(
                at(1),
                "behind"
                    | "beside"
                    | "besides"
                    | "next"
                    | "above"
                    | "over"
                    | "inside"
                    | "into"
                    | "onto"
                    | "alongside"
                    | "beyond"
            ) || (at(1) == "in" && at(2) == "front")
                || (at(1) == "on" && at(2) == "top"))
        {
            i += 1;
            continue;
        }
        // "the mug that is red", "the one which is on the left".
        if matches!(at(0), "that" | "which" | "who")
            && matches!(at(1), "is" | "are" | "was" | "stands" | "sits" | "lies")
            && !out.is_empty()
        {
            i += 2;
            continue;
        }
        if matches!(at(0), "that's" | "which's")
            && !out.is_empty()
            && at(1) != "it"
            && !at(1).is_empty()
        {
            i += 1;
            continue;
        }
        out.push(t[i].clone());
        i += 1;
    }
    out
}

/// Relation phrases at token position `i`: the relation and the number of tokens used.
fn relation_at(t: &[String], i: usize) -> Option<(Relation, usize)> {
    let w = |k: usize| t.get(i + k).map(String::as_str).unwrap_or("");
    // Longest phrases first.
    let phrases: [(&[&str], Relation); 20] = [
        (&["to", "the", "left", "of"], Relation::Left),
        (&["to", "the", "right", "of"], Relation::Right),
        (&["on", "the", "left", "of"], Relation::Left),
        (&["on", "the", "right", "of"], Relation::Right),
        (&["in", "front", "of"], Relation::InFront),
        (&["on", "top", "of"], Relation::OnTop),
        (&["left", "of"], Relation::Left),
        (&["right", "of"], Relation::Right),
        (&["in", "the"], Relation::Inside),
        (&["on", "the"], Relation::OnTop),
        (&["inside", "of"], Relation::Inside),
        (&["behind"], Relation::Behind),
        (&["inside"], Relation::Inside),
        (&["into"], Relation::Inside),
        (&["onto"], Relation::OnTop),
        (&["before"], Relation::InFront),
        (&["atop"], Relation::OnTop),
        (&["within"], Relation::Inside),
        (&["in"], Relation::Inside),
        (&["on"], Relation::OnTop),
    ];
    // "on the left", "in the middle", "in the front": locations, not relations.
    if matches!(w(0), "on" | "in" | "at")
        && w(1) == "the"
        && (location_word(w(2)).is_some() || w(2) == "top" || w(2) == "front")
        && !matches!(w(3), "of")
        && color_word(w(3)).is_none()
        && category_word(w(3)).is_none_or(|c| c.is_empty())
    {
        return None;
    }
    for (p, r) in phrases {
        if p.iter().enumerate().all(|(k, x)| w(k) == *x) {
            // "in the" only when an object follows (not "in the middle", "on the left").
            if p.len() == 2 && p[1] == "the" {
                if location_word(w(2)).is_some() || w(2) == "top" || w(2) == "front" {
                    continue;
                }
                return Some((r, 1));
            }
            // "behind" at the end of a phrase is a location ("the cup behind").
            if p == ["behind"] && i + 1 == t.len() {
                continue;
            }
            return Some((r, p.len()));
        }
    }
    None
}

fn is_pronoun(w: &str) -> bool {
    matches!(w, "it" | "that" | "this" | "them" | "its")
}

/// Parses a noun phrase's tokens into an expression.
fn expr_of(t: &[String], unknown: &mut Vec<String>) -> Expr {
    let mut e = Expr {
        text: t.join(" "),
        ..Expr::default()
    };
    let mut i = 0;
    // Whether a noun (a generic one too: "the thing left of the bowl"), a colour or a
    // pronoun came already: what follows a relation word is then another object.
    let mut head = false;
    while i < t.len() {
        let has_head = head || e.color.is_some() || !e.categories.is_empty() || e.pronoun;
        // A relation to another object: the rest is its expression.
        if let Some((rel, used)) = relation_at(t, i)
            && has_head
        {
            let rest = &t[i + used..];
            let sub = expr_of(rest, unknown);
            if !sub.is_empty() {
                e.related = Some((rel, Box::new(sub)));
                break;
            }
        }
        // "the cup off the plate", "the cup from the box": where it is taken from, which
        // describes nothing the rest does not (and must not take over the head noun).
        if matches!(t[i].as_str(), "off" | "from") && has_head {
            let np = t[i + 1..]
                .iter()
                .take_while(|x| {
                    matches!(x.as_str(), "the" | "a" | "an" | "of")
                        || color_word(x).is_some()
                        || category_word(x).is_some_and(|c| !c.is_empty())
                })
                .count();
            if t[i + 1..i + 1 + np]
                .iter()
                .any(|x| category_word(x).is_some_and(|c| !c.is_empty()))
            {
                i += 1 + np;
                continue;
            }
        }
        // "beside" (the normal form of "next to", "close to"): either side of another object.
        if t[i] == "beside" && has_head {
            let sub = expr_of(&t[i + 1..], unknown);
            if !sub.is_empty() {
                e.beside = Some(Box::new(sub));
                break;
            }
        }
        let w = t[i].as_str();
        // "the second cup (from the left)": an ordinal before a noun, a colour or "from".
        if let Some(n) = ordinal_word(w)
            && t.get(i + 1).is_some_and(|x| {
                category_word(x).is_some()
                    || color_word(x).is_some()
                    || size_word(x).is_some()
                    || x == "from"
            })
        {
            e.nth = Some((n, Location::Left));
            i += 1;
            continue;
        }
        // "can you ...", "could you ...": the verb, not the object.
        if w == "can" && t.get(i + 1).map(String::as_str) == Some("you") {
            i += 2;
            continue;
        }
        if let Some(c) = color_word(w) {
            e.color = Some(c);
        } else if let Some(c) = category_word(w) {
            head = true;
            if !c.is_empty() {
                e.categories = c;
            }
        } else if let Some(l) = location_word(w) {
            // The side an ordinal counts from ("second from the left").
            match &mut e.nth {
                Some((_, side)) if *side == Location::Left && l != Location::Middle => *side = l,
                _ => e.locations.push(l),
            }
        } else if let Some(z) = size_word(w) {
            e.sizes.push(z);
        } else if matches!(w, "that" | "this")
            && t.get(i + 1).is_some_and(|n| {
                color_word(n).is_some()
                    || category_word(n).is_some()
                    || size_word(n).is_some()
                    || location_word(n).is_some()
            })
        {
            // "that red mug": a determiner, not "it".
        } else if is_pronoun(w) {
            e.pronoun = true;
        } else if w == "top" || w == "bottom" {
            // "on the top" of something, or "top" as in "the top one": ignore.
        } else if !filler(w)
            && !matches!(
                w,
                "next" | "beside" | "besides" | "in" | "inside" | "into" | "onto"
            )
        {
            unknown.push(w.to_owned());
        }
        i += 1;
    }
    e
}

/// Parses a referring expression ("the left red bowl").
///
/// # Examples
/// ```
/// use pickplace::lang::parse::{parse_expression, Location};
/// use pickplace::world::{Category, Color};
/// let e = parse_expression("the middle red bowl").unwrap();
/// assert_eq!((e.color, e.categories.clone(), e.locations.clone()), (Some(Color::Red), vec![Category::Bowl], vec![Location::Middle]));
/// assert!(parse_expression("the glorp").is_err());
/// ```
pub fn parse_expression(s: &str) -> Result<Expr, ParseError> {
    screen(s)?;
    let t = normalize(tokenize(s));
    if t.is_empty() {
        return Err(ParseError::Empty);
    }
    let mut unknown = Vec::new();
    let e = expr_of(&t, &mut unknown);
    if !unknown.is_empty() {
        return Err(ParseError::UnknownWords(unknown));
    }
    Ok(e)
}

const PLACE_VERBS: [&str; 28] = [
    "place", "put", "set", "drop", "move", "leave", "lay", "position", "bring", "carry", "stick",
    "stand", "store", "insert", "transfer", "relocate", "shift", "slide", "pop", "stash", "throw",
    "toss", "chuck", "dump", "plop", "deposit", "goes", "belongs",
];

/// Splits a sentence into steps at "then", "after that", "next" and sentence ends.
fn split_steps(s: &str) -> Vec<Vec<String>> {
    let mut steps: Vec<Vec<String>> = Vec::new();
    for sentence in s.split(['.', ';', '!', '?', '\n']) {
        let t = tokenize(sentence);
        let mut cur: Vec<String> = Vec::new();
        let mut i = 0;
        while i < t.len() {
            let w = t[i].as_str();
            let next = t.get(i + 1).map(String::as_str);
            let boundary = w == "then"
                || (w == "after" && next == Some("that"))
                || (w == "afterwards")
                || (w == "next" && next != Some("to"))
                || (w == "finally");
            if boundary {
                while cur.last().map(String::as_str) == Some("and") {
                    cur.pop();
                }
                if !cur.is_empty() {
                    steps.push(std::mem::take(&mut cur));
                }
                i += if w == "after" { 2 } else { 1 };
                continue;
            }
            cur.push(t[i].clone());
            i += 1;
        }
        if !cur.is_empty() {
            steps.push(cur);
        }
    }
    steps
}

/// Relation phrases in `t` after the first object word: (position, tokens used).
fn relation_positions(t: &[String]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut seen_object = false;
    let mut i = 0;
    while i < t.len() {
        if category_word(&t[i]).is_some() || color_word(&t[i]).is_some() || is_pronoun(&t[i]) {
            seen_object = true;
        }
        if seen_object
            && i > 0
            && let Some((_, used)) =
                relation_at(t, i).or((t[i] == "beside").then_some((Relation::Left, 1)))
        {
            out.push((i, used));
            i += used;
            continue;
        }
        i += 1;
    }
    out
}

/// Parses a place clause (after the place verb): optional pronoun, relation, reference.
fn place_clause(
    p: &[String],
    unknown: &mut Vec<String>,
) -> Result<Option<(Relation, Expr)>, ParseError> {
    let mut i = 0;
    while i < p.len()
        && (is_pronoun(&p[i]) || filler(&p[i]) && relation_at(p, i).is_none() && p[i] != "beside")
    {
        i += 1;
    }
    let beside = (p.get(i).map(String::as_str) == Some("beside")).then_some((Relation::Left, 1));
    match relation_at(p, i).or(beside) {
        Some((rel, used)) => {
            let reference = expr_of(&p[i + used..], unknown);
            if reference.is_empty() {
                return Err(ParseError::NoReference(excerpt(&p.join(" "))));
            }
            Ok(Some((rel, reference)))
        }
        None => {
            let _ = expr_of(&p[i..], unknown);
            if unknown.is_empty() {
                return Err(ParseError::NoReference(excerpt(&p.join(" "))));
            }
            Ok(None)
        }
    }
}

/// Parses one step's tokens (normalised), said as `text`.
fn step_of(t: &[String], text: String) -> Result<Step, ParseError> {
    let mut unknown = Vec::new();
    // Politeness before the verb ("could you put ...", "I would like you to put ...").
    let lead = t
        .iter()
        .enumerate()
        .take_while(|(k, w)| {
            matches!(
                w.as_str(),
                "could"
                    | "would"
                    | "will"
                    | "you"
                    | "please"
                    | "pls"
                    | "kindly"
                    | "robot"
                    | "hey"
                    | "now"
                    | "i"
                    | "want"
                    | "like"
                    | "need"
                    | "to"
                    | "first"
                    | "ok"
                    | "okay"
                    | "so"
                    | "let's"
                    | "let"
                    | "us"
                    | "go"
                    | "ahead"
                    | "just"
                    | "also"
                    | "should"
                    | "must"
                    | "try"
                    | "able"
                    | "and"
            ) || (w.as_str() == "can" && t.get(k + 1).map(String::as_str) == Some("you"))
        })
        .count();
    // "I want the cube behind the bottle": a wish for where it goes, with no verb.
    let wish = t[..lead]
        .iter()
        .any(|w| matches!(w.as_str(), "want" | "need" | "like"));
    let t = &t[lead..];
    // The place clause starts at a place verb that follows the pick clause ("... and put it
    // behind ..."), or, with a single leading place verb, at a relation phrase: every such
    // split is a reading, the last one first.
    let mut verb_at = t
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, w)| PLACE_VERBS.contains(&w.as_str()))
        .map(|(i, _)| i);
    // Nothing but fillers before the place verb ("carefully place ..."): it leads.
    let mut t = t;
    if let Some(i) = verb_at
        && t[..i]
            .iter()
            .all(|w| filler(w) && category_word(w).is_none())
    {
        t = &t[i..];
        verb_at = t
            .iter()
            .enumerate()
            .skip(1)
            .find(|(_, w)| PLACE_VERBS.contains(&w.as_str()))
            .map(|(i, _)| i);
    }
    let leading_place_verb = t.first().is_some_and(|w| PLACE_VERBS.contains(&w.as_str()))
        || (wish && verb_at.is_none() && !relation_positions(t).is_empty());
    let mut readings: Vec<(Expr, Option<(Relation, Expr)>)> = Vec::new();
    // Whether each reading's place clause said "beside".
    let mut beside: Vec<bool> = Vec::new();
    let says_beside = |p: &[String]| {
        p.iter()
            .find(|w| !(is_pronoun(w) || filler(w) && w.as_str() != "beside"))
            .is_some_and(|w| w == "beside")
    };
    match verb_at {
        Some(i) => {
            let target = expr_of(&t[..i], &mut unknown);
            let place = place_clause(&t[i + 1..], &mut unknown)?;
            beside.push(place.is_some() && says_beside(&t[i + 1..]));
            readings.push((target, place));
        }
        None if leading_place_verb => {
            let splits = relation_positions(t);
            if splits.is_empty() {
                beside.push(false);
                readings.push((expr_of(t, &mut unknown), None));
            }
            for &(i, _) in splits.iter().rev() {
                let mut u = Vec::new();
                let target = expr_of(&t[..i], &mut u);
                let place = place_clause(&t[i..], &mut u);
                match place {
                    Ok(Some(p)) if u.is_empty() && !target.is_empty() => {
                        beside.push(says_beside(&t[i..]));
                        readings.push((target, Some(p)))
                    }
                    Ok(_) | Err(_) if readings.is_empty() && i == splits[splits.len() - 1].0 => {
                        // Keep the diagnosis of the main reading.
                        unknown.extend(u);
                        place?;
                    }
                    _ => {}
                }
            }
        }
        None => {
            beside.push(false);
            readings.push((expr_of(t, &mut unknown), None));
        }
    }
    if !unknown.is_empty() {
        return Err(ParseError::UnknownWords(unknown));
    }
    if readings.is_empty() {
        return Err(ParseError::NoTarget(excerpt(&text)));
    }
    // "put the cup" says where not.
    if leading_place_verb && readings.iter().all(|r| r.1.is_none()) {
        return Err(ParseError::NoReference(excerpt(&text)));
    }
    let (target, place) = readings.remove(0);
    if target.is_empty() {
        return Err(ParseError::NoTarget(excerpt(&text)));
    }
    Ok(Step {
        target,
        place,
        text,
        alternatives: readings,
        beside: beside.first().copied().unwrap_or(false),
    })
}

/// "Put the cup left of the bowl and the ball in the box": two place steps sharing the verb,
/// where both halves read as a complete step with a place clause; else the tokens as one
/// step. Each with its text (the words said: `said` when not split).
fn conjoined(t: Vec<String>, said: &[String]) -> Vec<(Vec<String>, String)> {
    let complete = |x: &[String]| step_of(x, String::new()).is_ok_and(|s| s.place.is_some());
    for j in 2..t.len().saturating_sub(2) {
        if t[j] != "and" || !starts_object(&t[j + 1]) || is_pronoun(&t[j + 1]) {
            continue;
        }
        // The place verb the second half shares: the last one before the "and" ("pick up
        // the mug and put it in the box, and the cup next to it").
        let Some(verb) = t[..j]
            .iter()
            .rev()
            .find(|w| PLACE_VERBS.contains(&w.as_str()))
            .cloned()
        else {
            continue;
        };
        {
            let first = t[..j].to_vec();
            let rest: Vec<String> = std::iter::once(verb.clone())
                .chain(t[j + 1..].iter().cloned())
                .collect();
            if complete(&first) && complete(&rest) {
                let text = first.join(" ");
                let mut out = vec![(first, text)];
                let rest_said = rest.clone();
                out.extend(conjoined(rest, &rest_said));
                return out;
            }
        }
    }
    vec![(t, said.join(" "))]
}

/// Parses an instruction into steps.
///
/// # Examples
/// ```
/// use pickplace::lang::parse::parse_instruction;
/// use pickplace::place::Relation;
/// let i = parse_instruction("pick up the yellow thing and place it behind the middle red bowl").unwrap();
/// assert_eq!(i.steps.len(), 1);
/// assert_eq!(i.steps[0].place.as_ref().unwrap().0, Relation::Behind);
/// let two = parse_instruction("put the can in the box, then put the ball left of it").unwrap();
/// assert_eq!(two.steps.len(), 2);
/// assert!(two.steps[1].place.as_ref().unwrap().1.pronoun);
/// ```
pub fn parse_instruction(s: &str) -> Result<Instruction, ParseError> {
    screen(s)?;
    let parts = split_steps(&s.replace(',', " , "));
    let mut steps = Vec::new();
    for p in parts {
        let p: Vec<String> = p.into_iter().filter(|w| w != ",").collect();
        if p.is_empty() {
            continue;
        }
        for (t, text) in conjoined(normalize(p.clone()), &p) {
            steps.push(step_of(&t, text)?);
        }
    }
    if steps.is_empty() {
        return Err(ParseError::Empty);
    }
    // "pick up the cup, then put it in the box": one step whose place clause came after
    // "then".
    let mut merged: Vec<Step> = Vec::new();
    let bare =
        |e: &Expr| e.pronoun && e.color.is_none() && e.categories.is_empty() && e.related.is_none();
    for mut s in steps {
        // "Put the mug in the box, then the cup": a step of an object alone, with no verb,
        // goes where the step before it went.
        if s.place.is_none()
            && let Some(prev) = merged.last()
            && prev.place.is_some()
            && !s.target.pronoun
            && !tokenize(&s.text).iter().any(|w| {
                PLACE_VERBS.contains(&w.as_str())
                    || matches!(
                        w.as_str(),
                        "pick" | "grab" | "take" | "lift" | "get" | "fetch" | "grasp" | "hold"
                    )
            })
        {
            s.place = prev.place.clone();
            s.beside = prev.beside;
        }
        if let Some(prev) = merged.last_mut()
            && prev.place.is_none()
        {
            // The reading of the later step whose object is just "it".
            let reading = std::iter::once((s.target.clone(), s.place.clone()))
                .chain(s.alternatives.iter().cloned())
                .find(|(t, p)| bare(t) && p.is_some());
            if let Some((t, place)) = reading {
                prev.beside = s.beside && place == s.place && t == s.target;
                prev.place = place;
                prev.text = format!("{} then {}", prev.text, s.text);
                continue;
            }
        }
        merged.push(s);
    }
    Ok(Instruction { steps: merged })
}

/// Parses an operator's reply.
///
/// # Examples
/// ```
/// use pickplace::lang::parse::{parse_reply, Reply};
/// assert_eq!(parse_reply("yes please").unwrap(), Reply::Yes);
/// assert_eq!(parse_reply("nope").unwrap(), Reply::No);
/// assert!(matches!(parse_reply("no, the banana on the right").unwrap(), Reply::Correction(_)));
/// ```
pub fn parse_reply(s: &str) -> Result<Reply, ParseError> {
    screen(s)?;
    let t = tokenize(s);
    if t.is_empty() {
        return Err(ParseError::Empty);
    }
    let yes = [
        "yes",
        "yeah",
        "yep",
        "yup",
        "correct",
        "sure",
        "exactly",
        "affirmative",
        "indeed",
        "right",
        "absolutely",
        "definitely",
        "certainly",
        "ok",
        "okay",
        "yea",
        "ya",
        "aye",
        "perfect",
    ];
    let no = ["no", "nope", "nah", "wrong", "incorrect", "not", "negative"];
    let first = t[0].as_str();
    let any_no = t.iter().any(|w| no.contains(&w.as_str()));
    // "yes", "yes please", and "yes, the red one" (the description only agrees).
    if yes.contains(&first) && !any_no {
        return Ok(Reply::Yes);
    }
    // "that one", "that's the one", "this one".
    if t.iter().any(|w| w == "one")
        && t.iter().all(|w| {
            matches!(
                w.as_str(),
                "that" | "that's" | "this" | "the" | "one" | "it" | "is" | "exactly" | "just"
            )
        })
    {
        return Ok(Reply::Yes);
    }
    if t.iter().all(|w| {
        yes.contains(&w.as_str())
            || filler(w)
            || w == "it"
            || w == "is"
            || w == "one"
            || w == "that"
    }) && t.iter().any(|w| yes.contains(&w.as_str()))
    {
        return Ok(Reply::Yes);
    }
    let rest: Vec<String> = t
        .iter()
        .skip_while(|w| {
            no.contains(&w.as_str())
                || matches!(
                    w.as_str(),
                    "i" | "mean"
                        | "meant"
                        | "it's"
                        | "that"
                        | "this"
                        | "one"
                        | "is"
                        | "isn't"
                        | "but"
                        | "rather"
                        | "instead"
                )
        })
        .cloned()
        .collect();
    let rest = normalize(rest);
    let said_no = no.contains(&first) || t.iter().any(|w| no.contains(&w.as_str()));
    let mut unknown = Vec::new();
    let e = expr_of(&rest, &mut unknown);
    if !e.is_empty() && unknown.is_empty() && !e.pronoun {
        return Ok(Reply::Correction(e));
    }
    if said_no {
        return Ok(Reply::No);
    }
    if !unknown.is_empty() {
        return Err(ParseError::UnknownWords(unknown));
    }
    Err(ParseError::NoTarget(excerpt(s)))
}
