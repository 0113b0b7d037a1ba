//! MoveIt's YAML scene and motion-plan request files, as MotionBenchMaker writes them.
//!
//! [`parse_yaml`] reads the YAML subset those files use: block mappings and sequences
//! (a sequence may sit at its key's indentation), flow sequences and mappings on one line,
//! plain and quoted scalars, `#` comments. Anchors, tags, multi-line scalars and flow
//! collections spanning lines are refused with an error naming the line.
//! [`scene_obstacles`] turns a scene's `world.collision_objects` (box, cylinder and sphere
//! primitives, each object's `pose` composed with its `primitive_poses`) into obstacles;
//! [`read_request`] takes a request's group, start joint state and joint goal.
//!
//! # Examples
//! ```
//! use pickplace::plan::moveit::{parse_yaml, read_request, scene_obstacles};
//! let scene = parse_yaml("world:\n  collision_objects:\n    - id: post\n      primitives:\n        - type: box\n          dimensions: [0.1, 0.1, 1]\n      primitive_poses:\n        - position: [0.3, 0, 0.5]\n          orientation: [0, 0, 0, 1]\n").unwrap();
//! let obstacles = scene_obstacles(&scene).unwrap();
//! assert_eq!(obstacles[0].id, "post");
//! let req = parse_yaml("group_name: arm\nstart_state:\n  joint_state:\n    name: [a, b]\n    position: [0.5, 1]\ngoal_constraints:\n  - joint_constraints:\n      - joint_name: a\n        position: -1\n").unwrap();
//! let r = read_request(&req).unwrap();
//! assert_eq!((r.group.as_str(), r.start[1].1, r.goal[0].1), ("arm", 1.0, -1.0));
//! ```

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::collision::{Obstacle, ObstacleShape};

/// A YAML value of the subset [`parse_yaml`] reads.
#[derive(Debug, Clone, PartialEq)]
pub enum Yaml {
    /// `~`, `null` or nothing.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A plain scalar that reads as a number.
    Num(f64),
    /// Any other scalar (quoted ones always).
    Str(String),
    /// A sequence.
    Seq(Vec<Yaml>),
    /// A mapping, keys in file order.
    Map(Vec<(String, Yaml)>),
}

impl Yaml {
    /// The value under `key` of a mapping.
    pub fn get(&self, key: &str) -> Option<&Yaml> {
        match self {
            Yaml::Map(m) => m.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// The number, if this is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Yaml::Num(v) => Some(*v),
            _ => None,
        }
    }

    /// The scalar as text (numbers and booleans as written back).
    pub fn as_str(&self) -> Option<String> {
        match self {
            Yaml::Str(s) => Some(s.clone()),
            Yaml::Num(v) => Some(v.to_string()),
            Yaml::Bool(b) => Some(b.to_string()),
            _ => None,
        }
    }

    /// The items, if this is a sequence.
    pub fn as_seq(&self) -> Option<&[Yaml]> {
        match self {
            Yaml::Seq(s) => Some(s),
            _ => None,
        }
    }
}

/// A file that is not in the subset, or lacks what a scene or request needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MoveItError {
    /// The YAML could not be read.
    #[error("YAML line {line}: {message}")]
    Yaml {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A field is missing or of the wrong kind.
    #[error("{0}")]
    Field(String),
}

struct Line<'a> {
    no: usize,
    indent: usize,
    text: &'a str,
}

/// Parses YAML text of the subset described in the [module](self) documentation.
pub fn parse_yaml(text: &str) -> Result<Yaml, MoveItError> {
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let body = strip_comment(raw);
        let trimmed = body.trim_end();
        if trimmed.trim().is_empty() || trimmed.trim() == "---" {
            continue;
        }
        if raw.starts_with('\t') {
            return Err(err(i + 1, "tab indentation"));
        }
        let indent = trimmed.len() - trimmed.trim_start().len();
        lines.push(Line {
            no: i + 1,
            indent,
            text: trimmed.trim_start(),
        });
    }
    if lines.is_empty() {
        return Ok(Yaml::Null);
    }
    let mut i = 0;
    let indent = lines[0].indent;
    let v = block(&mut lines, &mut i, indent)?;
    if i < lines.len() {
        return Err(err(lines[i].no, "unexpected indentation"));
    }
    Ok(v)
}

fn err(line: usize, m: &str) -> MoveItError {
    MoveItError::Yaml {
        line,
        message: m.to_owned(),
    }
}

/// The line without a `#` comment (a `#` outside quotes, at the start or after a space).
fn strip_comment(s: &str) -> &str {
    let (mut sq, mut dq) = (false, false);
    let mut prev = ' ';
    for (i, c) in s.char_indices() {
        match c {
            '\'' if !dq => sq = !sq,
            '"' if !sq => dq = !dq,
            '#' if !sq && !dq && prev.is_whitespace() => return &s[..i],
            _ => {}
        }
        prev = c;
    }
    s
}

fn is_item(text: &str) -> bool {
    text == "-" || text.starts_with("- ")
}

/// A block (mapping or sequence) whose lines sit at `indent`.
fn block(lines: &mut [Line], i: &mut usize, indent: usize) -> Result<Yaml, MoveItError> {
    if is_item(lines[*i].text) {
        sequence(lines, i, indent)
    } else {
        mapping(lines, i, indent)
    }
}

fn sequence(lines: &mut [Line], i: &mut usize, indent: usize) -> Result<Yaml, MoveItError> {
    let mut items = Vec::new();
    while *i < lines.len() && lines[*i].indent == indent && is_item(lines[*i].text) {
        let line = &lines[*i];
        let rest = line.text[1..].trim_start();
        if rest.is_empty() {
            *i += 1;
            items.push(nested(lines, i, indent, false)?);
        } else if split_key(rest).is_some() {
            // `- key: value`: a mapping whose keys align with `key`.
            let offset = line.text.len() - rest.len();
            let l = &mut lines[*i];
            l.indent += offset;
            l.text = &l.text[offset..];
            let inner = l.indent;
            items.push(mapping(lines, i, inner)?);
        } else {
            let no = line.no;
            items.push(scalar_or_flow(rest, no)?);
            *i += 1;
        }
    }
    Ok(Yaml::Seq(items))
}

/// The value on the lines after a key or `-` with nothing after it: a deeper block, a
/// sequence at the key's own indentation (`same_ok`), or null.
fn nested(
    lines: &mut [Line],
    i: &mut usize,
    indent: usize,
    same_ok: bool,
) -> Result<Yaml, MoveItError> {
    if *i >= lines.len() {
        return Ok(Yaml::Null);
    }
    let next = lines[*i].indent;
    if next > indent {
        block(lines, i, next)
    } else if same_ok && next == indent && is_item(lines[*i].text) {
        sequence(lines, i, indent)
    } else {
        Ok(Yaml::Null)
    }
}

fn mapping(lines: &mut [Line], i: &mut usize, indent: usize) -> Result<Yaml, MoveItError> {
    let mut map: Vec<(String, Yaml)> = Vec::new();
    while *i < lines.len() && lines[*i].indent == indent && !is_item(lines[*i].text) {
        let (no, text) = (lines[*i].no, lines[*i].text);
        let Some((key, rest)) = split_key(text) else {
            return Err(err(no, "expected `key: value`"));
        };
        if map.iter().any(|(k, _)| *k == key) {
            return Err(err(no, &format!("key `{key}` given twice")));
        }
        *i += 1;
        let v = if rest.is_empty() {
            nested(lines, i, indent, true)?
        } else {
            scalar_or_flow(rest, no)?
        };
        map.push((key, v));
    }
    Ok(Yaml::Map(map))
}

/// `key: rest` (rest may be empty) for a line that starts with a mapping key.
fn split_key(text: &str) -> Option<(String, &str)> {
    let first = text.chars().next()?;
    if matches!(first, '[' | '{' | '&' | '*' | '!' | '|' | '>') {
        return None;
    }
    if first == '"' || first == '\'' {
        let end = text[1..].find(first)? + 1;
        let after = &text[end + 1..];
        let rest = after.strip_prefix(':')?;
        if !(rest.is_empty() || rest.starts_with(' ')) {
            return None;
        }
        return Some((text[1..end].to_owned(), rest.trim()));
    }
    let pos = text
        .match_indices(':')
        .map(|(p, _)| p)
        .find(|&p| p + 1 == text.len() || text[p + 1..].starts_with(' '))?;
    Some((text[..pos].trim().to_owned(), text[pos + 1..].trim()))
}

fn scalar_or_flow(text: &str, no: usize) -> Result<Yaml, MoveItError> {
    let first = text.chars().next().unwrap_or(' ');
    if matches!(first, '&' | '*' | '!' | '|' | '>') {
        return Err(err(
            no,
            "anchors, aliases, tags and block scalars are not read",
        ));
    }
    if first == '[' || first == '{' {
        let chars: Vec<char> = text.chars().collect();
        let mut p = 0;
        let v = flow(&chars, &mut p, no)?;
        skip_ws(&chars, &mut p);
        if p != chars.len() {
            return Err(err(no, "text after a flow collection"));
        }
        return Ok(v);
    }
    if first == '"' || first == '\'' {
        let chars: Vec<char> = text.chars().collect();
        let mut p = 0;
        let s = quoted(&chars, &mut p, no)?;
        if p != chars.len() {
            return Err(err(no, "text after a quoted scalar"));
        }
        return Ok(Yaml::Str(s));
    }
    Ok(plain(text))
}

fn plain(s: &str) -> Yaml {
    let s = s.trim();
    match s {
        "" | "~" | "null" | "Null" | "NULL" => Yaml::Null,
        "true" | "True" | "TRUE" => Yaml::Bool(true),
        "false" | "False" | "FALSE" => Yaml::Bool(false),
        ".nan" | ".NaN" | ".NAN" => Yaml::Num(f64::NAN),
        ".inf" | "+.inf" | ".Inf" => Yaml::Num(f64::INFINITY),
        "-.inf" | "-.Inf" => Yaml::Num(f64::NEG_INFINITY),
        _ => {
            let numeric = s
                .chars()
                .all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E'));
            match s.parse::<f64>() {
                Ok(v) if numeric => Yaml::Num(v),
                _ => Yaml::Str(s.to_owned()),
            }
        }
    }
}

fn skip_ws(c: &[char], p: &mut usize) {
    while *p < c.len() && c[*p].is_whitespace() {
        *p += 1;
    }
}

fn quoted(c: &[char], p: &mut usize, no: usize) -> Result<String, MoveItError> {
    let q = c[*p];
    *p += 1;
    let mut s = String::new();
    while *p < c.len() {
        let ch = c[*p];
        *p += 1;
        if ch == q {
            if q == '\'' && c.get(*p) == Some(&'\'') {
                s.push('\'');
                *p += 1;
                continue;
            }
            return Ok(s);
        }
        if ch == '\\' && q == '"' {
            let e = *c.get(*p).ok_or_else(|| err(no, "unfinished escape"))?;
            *p += 1;
            s.push(match e {
                'n' => '\n',
                't' => '\t',
                '0' => '\0',
                other => other,
            });
        } else {
            s.push(ch);
        }
    }
    Err(err(no, "unclosed quote (multi-line scalars are not read)"))
}

/// A flow collection or scalar inside one, at `c[*p]`.
fn flow(c: &[char], p: &mut usize, no: usize) -> Result<Yaml, MoveItError> {
    skip_ws(c, p);
    let Some(&first) = c.get(*p) else {
        return Err(err(no, "unclosed flow collection (one line only)"));
    };
    match first {
        '[' => {
            *p += 1;
            let mut items = Vec::new();
            loop {
                skip_ws(c, p);
                match c.get(*p) {
                    Some(']') => {
                        *p += 1;
                        return Ok(Yaml::Seq(items));
                    }
                    None => return Err(err(no, "unclosed `[` (one line only)")),
                    _ => {}
                }
                items.push(flow(c, p, no)?);
                skip_ws(c, p);
                match c.get(*p) {
                    Some(',') => *p += 1,
                    Some(']') => {}
                    _ => return Err(err(no, "expected `,` or `]`")),
                }
            }
        }
        '{' => {
            *p += 1;
            let mut map: Vec<(String, Yaml)> = Vec::new();
            loop {
                skip_ws(c, p);
                match c.get(*p) {
                    Some('}') => {
                        *p += 1;
                        return Ok(Yaml::Map(map));
                    }
                    None => return Err(err(no, "unclosed `{` (one line only)")),
                    _ => {}
                }
                let key = match flow(c, p, no)? {
                    Yaml::Str(s) => s,
                    Yaml::Num(v) => v.to_string(),
                    _ => return Err(err(no, "a flow mapping key must be a scalar")),
                };
                skip_ws(c, p);
                if c.get(*p) != Some(&':') {
                    return Err(err(no, "expected `:` in a flow mapping"));
                }
                *p += 1;
                let v = flow(c, p, no)?;
                map.push((key, v));
                skip_ws(c, p);
                match c.get(*p) {
                    Some(',') => *p += 1,
                    Some('}') => {}
                    _ => return Err(err(no, "expected `,` or `}`")),
                }
            }
        }
        '"' | '\'' => Ok(Yaml::Str(quoted(c, p, no)?)),
        _ => {
            let start = *p;
            while *p < c.len() && !matches!(c[*p], ',' | ']' | '}') {
                // `key: value` inside a flow mapping: the key ends at `: `.
                if c[*p] == ':' && c.get(*p + 1).is_none_or(|n| n.is_whitespace()) {
                    break;
                }
                *p += 1;
            }
            let s: String = c[start..*p].iter().collect();
            Ok(plain(&s))
        }
    }
}

fn field<'a>(v: &'a Yaml, key: &str, at: &str) -> Result<&'a Yaml, MoveItError> {
    v.get(key)
        .ok_or_else(|| MoveItError::Field(format!("{at}: missing `{key}`")))
}

fn numbers(v: &Yaml, at: &str) -> Result<Vec<f64>, MoveItError> {
    v.as_seq()
        .and_then(|s| s.iter().map(Yaml::as_f64).collect::<Option<Vec<_>>>())
        .filter(|s| s.iter().all(|x| x.is_finite()))
        .ok_or_else(|| MoveItError::Field(format!("{at}: expected a list of finite numbers")))
}

/// A `geometry_msgs/Pose` (`position` and `orientation` x, y, z, w, as lists or mappings).
fn pose(v: &Yaml, at: &str) -> Result<Isometry3<f64>, MoveItError> {
    let vec = |key: &str, n: usize| -> Result<Vec<f64>, MoveItError> {
        let f = field(v, key, at)?;
        let xs = match f {
            Yaml::Map(_) => ["x", "y", "z", "w"][..n]
                .iter()
                .map(|k| f.get(k).and_then(Yaml::as_f64))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| MoveItError::Field(format!("{at}.{key}: needs x, y, z(, w)")))?,
            _ => numbers(f, &format!("{at}.{key}"))?,
        };
        if xs.len() != n {
            return Err(MoveItError::Field(format!(
                "{at}.{key}: expected {n} numbers"
            )));
        }
        Ok(xs)
    };
    let t = vec("position", 3)?;
    let q = vec("orientation", 4)?;
    let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
    if quat.norm() < 1e-9 {
        return Err(MoveItError::Field(format!(
            "{at}.orientation: zero quaternion"
        )));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(quat),
    ))
}

/// The obstacles of a MoveIt scene (`world.collision_objects`): one per primitive, named
/// `ID` (or `ID#k` for an object's k-th primitive, k >= 1), at the object's `pose` (when
/// given) times the primitive's pose. Boxes are `dimensions: [x, y, z]`, cylinders
/// `[height, radius]` along their z, spheres `[radius]`; meshes and planes are refused.
/// Frames (`header.frame_id`) are taken as the robot's root frame.
pub fn scene_obstacles(scene: &Yaml) -> Result<Vec<Obstacle>, MoveItError> {
    let Some(objects) = scene.get("world").and_then(|w| w.get("collision_objects")) else {
        return Ok(Vec::new());
    };
    let objects = objects
        .as_seq()
        .ok_or_else(|| MoveItError::Field("world.collision_objects: expected a sequence".into()))?;
    let mut out = Vec::new();
    for (n, o) in objects.iter().enumerate() {
        let id = o
            .get("id")
            .and_then(Yaml::as_str)
            .unwrap_or_else(|| format!("object{n}"));
        let at = format!("collision object `{id}`");
        if o.get("meshes")
            .and_then(Yaml::as_seq)
            .is_some_and(|m| !m.is_empty())
            || o.get("planes")
                .and_then(Yaml::as_seq)
                .is_some_and(|m| !m.is_empty())
        {
            return Err(MoveItError::Field(format!(
                "{at}: meshes and planes are not read"
            )));
        }
        let base = match o.get("pose") {
            Some(p) => pose(p, &format!("{at}.pose"))?,
            None => Isometry3::identity(),
        };
        let prims = o.get("primitives").and_then(Yaml::as_seq).unwrap_or(&[]);
        let poses = o
            .get("primitive_poses")
            .and_then(Yaml::as_seq)
            .unwrap_or(&[]);
        if prims.len() != poses.len() {
            return Err(MoveItError::Field(format!(
                "{at}: {} primitives, {} primitive_poses",
                prims.len(),
                poses.len()
            )));
        }
        for (k, (prim, pp)) in prims.iter().zip(poses).enumerate() {
            let at = format!("{at}.primitives[{k}]");
            let kind = field(prim, "type", &at)?.as_str().unwrap_or_default();
            let dims = numbers(field(prim, "dimensions", &at)?, &format!("{at}.dimensions"))?;
            let need = |n: usize| -> Result<(), MoveItError> {
                if dims.len() != n || dims.iter().any(|d| *d <= 0.0) {
                    return Err(MoveItError::Field(format!(
                        "{at}: a {kind} needs {n} positive dimensions, got {dims:?}"
                    )));
                }
                Ok(())
            };
            let shape = match kind.as_str() {
                "box" => {
                    need(3)?;
                    ObstacleShape::Box {
                        size: Vector3::new(dims[0], dims[1], dims[2]),
                    }
                }
                "cylinder" => {
                    need(2)?;
                    ObstacleShape::Cylinder {
                        length: dims[0],
                        radius: dims[1],
                    }
                }
                "sphere" => {
                    need(1)?;
                    ObstacleShape::Sphere { radius: dims[0] }
                }
                other => {
                    return Err(MoveItError::Field(format!(
                        "{at}: primitive type `{other}` (box, cylinder, sphere)"
                    )));
                }
            };
            out.push(Obstacle {
                id: if k == 0 {
                    id.clone()
                } else {
                    format!("{id}#{k}")
                },
                shape,
                pose: base * pose(pp, &format!("{at} pose"))?,
            });
        }
    }
    Ok(out)
}

/// What a MoveIt motion-plan request asks for, as [`read_request`] reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveItRequest {
    /// `group_name`.
    pub group: String,
    /// `start_state.joint_state`: every joint named, with its position.
    pub start: Vec<(String, f64)>,
    /// The first goal constraint's `joint_constraints`: joint and position.
    pub goal: Vec<(String, f64)>,
}

/// The group, start state and joint goal of a request (the first of its
/// `goal_constraints`; position and orientation constraints are refused).
pub fn read_request(req: &Yaml) -> Result<MoveItRequest, MoveItError> {
    let group = field(req, "group_name", "request")?
        .as_str()
        .ok_or_else(|| MoveItError::Field("request: `group_name` is not a name".into()))?;
    let js = field(
        field(req, "start_state", "request")?,
        "joint_state",
        "start_state",
    )?;
    let names = field(js, "name", "start_state.joint_state")?
        .as_seq()
        .and_then(|s| s.iter().map(Yaml::as_str).collect::<Option<Vec<_>>>())
        .ok_or_else(|| MoveItError::Field("start_state.joint_state.name: not names".into()))?;
    let pos = numbers(
        field(js, "position", "start_state.joint_state")?,
        "start_state.joint_state.position",
    )?;
    if names.len() != pos.len() {
        return Err(MoveItError::Field(format!(
            "start_state.joint_state: {} names, {} positions",
            names.len(),
            pos.len()
        )));
    }
    let goals = field(req, "goal_constraints", "request")?
        .as_seq()
        .filter(|g| !g.is_empty())
        .ok_or_else(|| MoveItError::Field("request: `goal_constraints` is empty".into()))?;
    let g = &goals[0];
    for other in ["position_constraints", "orientation_constraints"] {
        if g.get(other)
            .and_then(Yaml::as_seq)
            .is_some_and(|s| !s.is_empty())
        {
            return Err(MoveItError::Field(format!(
                "goal_constraints[0]: `{other}` are not read (joint goals only)"
            )));
        }
    }
    let jc = field(g, "joint_constraints", "goal_constraints[0]")?
        .as_seq()
        .unwrap_or(&[]);
    let mut goal = Vec::new();
    for (k, c) in jc.iter().enumerate() {
        let at = format!("goal_constraints[0].joint_constraints[{k}]");
        let name = field(c, "joint_name", &at)?
            .as_str()
            .ok_or_else(|| MoveItError::Field(format!("{at}.joint_name: not a name")))?;
        let v = field(c, "position", &at)?
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| MoveItError::Field(format!("{at}.position: not a number")))?;
        goal.push((name, v));
    }
    Ok(MoveItRequest {
        group,
        start: names.into_iter().zip(pos).collect(),
        goal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "robot_state:
  joint_state:
    position: [0, 0]
    name: [j1, j2]
  multi_dof_joint_state:
    transforms: [{translation: [0, 0, 0], rotation: [0, 0, 0, 1]}]
    wrench: []
name: \"\"
fixed_frame_transforms:
  - transform:
      rotation: [0, 0, 0, 1]
      translation: [0, 0, 0]
    child_frame_id: world
world:
  collision_objects:
    - id: Can1  # a comment
      primitive_poses:
        - position: [0.5, 0.25, -0.375]
          orientation: [0, 0, 0.7071067811865476, 0.7071067811865476]
      primitives:
        - type: cylinder
          dimensions: [0.14, 0.03]
    - header:
        frame_id: base_link
      id: shelf
      pose:
        position: [1, 0, 0]
        orientation: [0, 0, 0, 1]
      primitives:
      - type: box
        dimensions: [0.7, 0.7, 0.04]
      - type: sphere
        dimensions: [0.1]
      primitive_poses:
      - position: [0, 0, 0.5]
        orientation: [0, 0, 0, 1]
      - position: {x: 0, y: 1, z: 0}
        orientation: {x: 0, y: 0, z: 0, w: 1}
";

    #[test]
    fn reads_a_scene() {
        let y = parse_yaml(SCENE).unwrap();
        assert_eq!(y.get("name"), Some(&Yaml::Str(String::new())));
        let t = &y
            .get("robot_state")
            .unwrap()
            .get("multi_dof_joint_state")
            .unwrap();
        assert_eq!(
            t.get("transforms").unwrap().as_seq().unwrap()[0]
                .get("rotation")
                .unwrap(),
            &Yaml::Seq(vec![
                Yaml::Num(0.0),
                Yaml::Num(0.0),
                Yaml::Num(0.0),
                Yaml::Num(1.0)
            ])
        );
        assert_eq!(t.get("wrench"), Some(&Yaml::Seq(vec![])));
        let fft = y.get("fixed_frame_transforms").unwrap().as_seq().unwrap();
        assert_eq!(
            fft[0]
                .get("child_frame_id")
                .and_then(Yaml::as_str)
                .as_deref(),
            Some("world")
        );
        let obs = scene_obstacles(&y).unwrap();
        assert_eq!(obs.len(), 3);
        assert_eq!(obs[0].id, "Can1");
        assert_eq!(
            obs[0].shape,
            ObstacleShape::Cylinder {
                radius: 0.03,
                length: 0.14
            }
        );
        assert!((obs[0].pose.translation.vector - Vector3::new(0.5, 0.25, -0.375)).norm() < 1e-12);
        let x = obs[0].pose.rotation * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-9, "a quarter turn about z");
        assert_eq!(obs[1].id, "shelf");
        assert!((obs[1].pose.translation.vector - Vector3::new(1.0, 0.0, 0.5)).norm() < 1e-12);
        assert_eq!(obs[2].id, "shelf#1");
        assert_eq!(obs[2].shape, ObstacleShape::Sphere { radius: 0.1 });
        assert!((obs[2].pose.translation.vector - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn reads_a_request() {
        let text = "group_name: panda_arm
allowed_planning_time: 60
goal_constraints:
  - joint_constraints:
      - joint_name: j1
        position: 0.45
      - position: -1.5e-1
        joint_name: j2
start_state:
  joint_state:
    position: [0, -0.785]
    name: [j1, j2]
";
        let r = read_request(&parse_yaml(text).unwrap()).unwrap();
        assert_eq!(r.group, "panda_arm");
        assert_eq!(r.start, vec![("j1".into(), 0.0), ("j2".into(), -0.785)]);
        assert_eq!(r.goal, vec![("j1".into(), 0.45), ("j2".into(), -0.15)]);
    }

    #[test]
    fn refuses_what_it_does_not_read_naming_the_line() {
        let e = parse_yaml("a: [1, 2\nb: 3\n").unwrap_err();
        assert!(matches!(e, MoveItError::Yaml { line: 1, .. }), "{e}");
        let e = parse_yaml("a: 1\na: 2\n").unwrap_err();
        assert!(e.to_string().contains("line 2") && e.to_string().contains("twice"));
        let e = parse_yaml("a: &x 1\n").unwrap_err();
        assert!(e.to_string().contains("line 1"));
        let y = parse_yaml("world:\n  collision_objects:\n    - id: m\n      primitives:\n        - type: cone\n          dimensions: [1, 1]\n      primitive_poses:\n        - position: [0, 0, 0]\n          orientation: [0, 0, 0, 1]\n").unwrap();
        let e = scene_obstacles(&y).unwrap_err().to_string();
        assert!(e.contains("`m`") && e.contains("cone"), "{e}");
        let y = parse_yaml("group_name: g\nstart_state:\n  joint_state:\n    name: [a]\n    position: [1, 2]\ngoal_constraints: []\n").unwrap();
        assert!(
            read_request(&y)
                .unwrap_err()
                .to_string()
                .contains("1 names, 2 positions")
        );
    }
}
