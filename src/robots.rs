//! Robot models shipped with the crate.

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

/// Parses [`PR2_CONVEX`]-style text into file name -> pieces.
///
/// # Examples
/// ```
/// let p = pickplace::robots::parse_convex(pickplace::robots::PR2_CONVEX).unwrap();
/// assert!(p["meshes/forearm_v0/forearm.stl"].len() > 1);
/// assert!(pickplace::robots::parse_convex("piece 3").is_err());
/// ```
pub fn parse_convex(
    text: &str,
) -> Result<std::collections::HashMap<String, Vec<Vec<nalgebra::Point3<f64>>>>, String> {
    let mut out: std::collections::HashMap<String, Vec<Vec<nalgebra::Point3<f64>>>> =
        std::collections::HashMap::new();
    let mut cur: Option<String> = None;
    let mut lines = text.lines().enumerate();
    while let Some((ln, line)) = lines.next() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("mesh") => {
                let name = it
                    .next()
                    .ok_or(format!("line {}: mesh without a name", ln + 1))?;
                out.entry(name.to_owned()).or_default();
                cur = Some(name.to_owned());
            }
            Some("piece") => {
                let n: usize = it
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or(format!("line {}: piece without a count", ln + 1))?;
                let mesh = cur
                    .as_ref()
                    .ok_or(format!("line {}: piece before mesh", ln + 1))?;
                let mut pts = Vec::with_capacity(n);
                for _ in 0..n {
                    let (ln, l) = lines.next().ok_or("truncated piece")?;
                    let v: Vec<f64> = l
                        .split_whitespace()
                        .filter_map(|s| s.parse().ok())
                        .collect();
                    if v.len() != 3 {
                        return Err(format!("line {}: expected x y z", ln + 1));
                    }
                    pts.push(nalgebra::Point3::new(v[0], v[1], v[2]));
                }
                out.get_mut(mesh).expect("inserted").push(pts);
            }
            Some(w) if !w.starts_with('#') => {
                return Err(format!("line {}: unexpected `{w}`", ln + 1));
            }
            _ => {}
        }
    }
    Ok(out)
}
