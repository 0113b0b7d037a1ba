//! Robot models shipped with the crate.

use crate::collision::CollisionError;

/// Convex pieces by mesh file name: each piece a point set whose convex hull it is.
pub type ConvexPieces = std::collections::HashMap<String, Vec<Vec<nalgebra::Point3<f64>>>>;

/// The project's PR2 URDF (`robots/pr2/pr2.urdf`): reference joints, fitted primitive collision geometry.
pub const PR2_URDF: &str = include_str!("../robots/pr2/pr2.urdf");
/// The project's PR2 SRDF (`robots/pr2/pr2.srdf`): groups, named states, computed disabled pairs.
pub const PR2_SRDF: &str = include_str!("../robots/pr2/pr2.srdf");
/// The exact PR2 (`robots/pr2/exact/pr2.urdf`, made by the `pr2_model` example): the
/// reference description's joints and collision elements, whose meshes resolve to
/// [`PR2_CONVEX`]'s pieces.
pub const PR2_EXACT_URDF: &str = include_str!("../robots/pr2/exact/pr2.urdf");
/// The exact PR2's SRDF: groups, states, and disabled pairs computed on the convex pieces.
pub const PR2_EXACT_SRDF: &str = include_str!("../robots/pr2/exact/pr2.srdf");
/// The exact PR2's culling spheres, covering its convex pieces.
pub const PR2_EXACT_SPHERES: &str = include_str!("../robots/pr2/exact/pr2_spheres.json");
/// Convex pieces of the reference PR2 collision meshes (`robots/pr2/exact/pr2_convex.txt`,
/// made by the `pr2_model` example with `collision::decompose`): lines `mesh FILE`,
/// `piece N`, then `N` lines `x y z`.
pub const PR2_CONVEX: &str = include_str!("../robots/pr2/exact/pr2_convex.txt");
/// Covering spheres per PR2 link (`robots/pr2/pr2_spheres.json`, generated with the URDF).
pub const PR2_SPHERES: &str = include_str!("../robots/pr2/pr2_spheres.json");

/// Parses [`PR2_CONVEX`]-style text into file name -> pieces. Errors
/// ([`CollisionError::MalformedMesh`], naming the line): a piece before any mesh or
/// without a count, fewer point lines than the count, a point line that is not three
/// finite numbers, any other line that is not blank or a `#` comment.
///
/// # Examples
/// ```
/// let p = pickplace::robots::parse_convex(pickplace::robots::PR2_CONVEX).unwrap();
/// assert!(p["meshes/forearm_v0/forearm.stl"].len() > 1);
/// assert!(pickplace::robots::parse_convex("piece 3").is_err());
/// ```
pub fn parse_convex(text: &str) -> Result<ConvexPieces, CollisionError> {
    let bad = |ln: usize, m: &str| {
        CollisionError::MalformedMesh(format!("convex pieces line {}: {m}", ln + 1))
    };
    let mut out = ConvexPieces::new();
    let mut cur: Option<String> = None;
    let mut lines = text.lines().enumerate();
    while let Some((ln, line)) = lines.next() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("mesh") => {
                let name = it.next().ok_or_else(|| bad(ln, "mesh without a name"))?;
                out.entry(name.to_owned()).or_default();
                cur = Some(name.to_owned());
            }
            Some("piece") => {
                let n: usize = it
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad(ln, "piece without a count"))?;
                let mesh = cur.as_ref().ok_or_else(|| bad(ln, "piece before mesh"))?;
                // The count is checked against the lines that follow, not trusted to size
                // the allocation.
                let mut pts = Vec::with_capacity(n.min(1024));
                for k in 0..n {
                    let (ln, l) = lines.next().ok_or_else(|| {
                        bad(ln, &format!("piece of {n} points truncated after {k}"))
                    })?;
                    let v: Vec<f64> = l
                        .split_whitespace()
                        .map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite()))
                        .collect::<Option<_>>()
                        .ok_or_else(|| bad(ln, "expected three finite numbers x y z"))?;
                    if v.len() != 3 {
                        return Err(bad(ln, "expected three finite numbers x y z"));
                    }
                    pts.push(nalgebra::Point3::new(v[0], v[1], v[2]));
                }
                out.get_mut(mesh).expect("inserted").push(pts);
            }
            Some(w) if !w.starts_with('#') => {
                return Err(bad(ln, &format!("unexpected `{w}`")));
            }
            _ => {}
        }
    }
    Ok(out)
}
