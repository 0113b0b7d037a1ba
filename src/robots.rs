//! Robot models shipped with the crate.

/// The project's PR2 URDF (`robots/pr2/pr2.urdf`): reference joints, fitted primitive collision geometry.
pub const PR2_URDF: &str = include_str!("../robots/pr2/pr2.urdf");
/// The project's PR2 SRDF (`robots/pr2/pr2.srdf`): groups, named states, computed disabled pairs.
pub const PR2_SRDF: &str = include_str!("../robots/pr2/pr2.srdf");
/// Covering spheres per PR2 link (`robots/pr2/pr2_spheres.json`, generated with the URDF).
pub const PR2_SPHERES: &str = include_str!("../robots/pr2/pr2_spheres.json");
