//! The immutable robot model: links, joints, limits and collision geometry, loaded from URDF.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::error::KinematicsError;
use super::srdf::{Group, NamedState, Semantic};

/// Index of a link in a [`Robot`]. Resolved once at load time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LinkId(pub u16);

/// Index of a joint in a [`Robot`]. Resolved once at load time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub u16);

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// No motion.
    Fixed,
    /// Rotation about `axis` within limits.
    Revolute,
    /// Unlimited rotation about `axis`; values wrap to [-pi, pi].
    Continuous,
    /// Translation along `axis` within limits.
    Prismatic,
}

/// Position, velocity and effort limits of a joint.
///
/// `lower`/`upper` are the limits the library enforces: the `safety_controller`
/// soft limits where the URDF gives them (as MoveIt and TRAC-IK use them), else the
/// hard `<limit>`. Continuous joints get [-pi, pi] and wrap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Enforced lower position limit (rad or m).
    pub lower: f64,
    /// Enforced upper position limit (rad or m).
    pub upper: f64,
    /// Hard lower limit from `<limit>`.
    pub hard_lower: f64,
    /// Hard upper limit from `<limit>`.
    pub hard_upper: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
}

/// A joint that copies another: `q = multiplier * q_master + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// The joint copied.
    pub joint: JointId,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset.
    pub offset: f64,
}

/// A joint of the kinematic tree.
#[derive(Debug, Clone)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Motion type.
    pub kind: JointType,
    /// Parent link.
    pub parent: LinkId,
    /// Child link.
    pub child: LinkId,
    /// `x_parent_joint`: the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits (see [`Limits`]).
    pub limits: Limits,
    /// Mimic relation, if any.
    pub mimic: Option<Mimic>,
    /// Index into the state vector for independent movable joints.
    pub variable: Option<usize>,
}

impl Joint {
    /// The joint's motion for value `q`: rotation about or translation along the axis.
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointType::Fixed => Isometry3::identity(),
            JointType::Revolute | JointType::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointType::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }

    /// True for revolute, continuous and prismatic joints.
    pub fn is_movable(&self) -> bool {
        self.kind != JointType::Fixed
    }
}

/// Collision or visual geometry in a link frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with full extents.
    Box {
        /// Full extents (m).
        size: Vector3<f64>,
    },
    /// Cylinder along z, centred.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Capsule along z, centred; `length` excludes the caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part (m).
        length: f64,
    },
    /// Sphere, centred.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A convex piece: the convex hull of `points` (a piece of a collision mesh, see
    /// [`Robot::from_urdf_srdf_with_meshes`]). Shared, so cloning a model is cheap.
    Convex {
        /// Points whose hull is the piece (m, in the collision element's frame).
        points: std::sync::Arc<[nalgebra::Point3<f64>]>,
    },
    /// A mesh file not resolved into convex pieces (a model loaded without a mesh
    /// resolver); collision checks skip it.
    Mesh {
        /// File name as written in the URDF.
        filename: String,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// One collision element of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// `x_link_shape`.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// A rigid link.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF name.
    pub name: String,
    /// The joint whose child this link is (none for the root).
    pub parent_joint: Option<JointId>,
    /// Joints whose parent this link is.
    pub child_joints: Vec<JointId>,
    /// Collision elements.
    pub collisions: Vec<Collision>,
}

/// An immutable robot model: URDF tree plus SRDF semantics.
///
/// Built once, never mutated; hot functions take `&Robot` and a caller-owned workspace.
#[derive(Debug, Clone)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) links: Vec<Link>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) root: LinkId,
    /// Joints in topological order (parents before children).
    pub(crate) joint_order: Vec<JointId>,
    /// Independent movable joints, in state-vector order.
    pub(crate) variables: Vec<JointId>,
    pub(crate) link_index: HashMap<String, LinkId>,
    pub(crate) joint_index: HashMap<String, JointId>,
    pub(crate) semantic: Semantic,
}

pub(crate) fn iso_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn finite3(v: [f64; 3], what: &str) -> Result<[f64; 3], KinematicsError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(KinematicsError::MalformedUrdf(format!("non-finite {what}")))
    }
}

impl Robot {
    /// The PR2 as modelled by this project (`robots/pr2/pr2.urdf` and `pr2.srdf`, embedded).
    ///
    /// # Examples
    /// ```
    /// let pr2 = pickplace::kinematics::Robot::pr2();
    /// assert!(pr2.group("right_arm").is_some());
    /// ```
    pub fn pr2() -> Robot {
        Self::from_urdf_srdf(crate::robots::PR2_URDF, crate::robots::PR2_SRDF)
            .expect("the embedded PR2 model is valid (checked by tests)")
    }

    /// The PR2 with its collision geometry exact to the reference meshes: each official
    /// collision mesh as convex pieces within about 1 mm of it (`robots/pr2/exact/`, see
    /// `FIT.md` there), with the collision matrix computed on them. Loaded once per
    /// process.
    ///
    /// # Examples
    /// ```
    /// let pr2 = pickplace::kinematics::Robot::pr2_exact();
    /// let forearm = pr2.link(pr2.link_id("r_forearm_link").unwrap());
    /// assert!(forearm.collisions.len() > 10);
    /// ```
    pub fn pr2_exact() -> Robot {
        static PR2: std::sync::OnceLock<Robot> = std::sync::OnceLock::new();
        PR2.get_or_init(|| {
            let pieces = crate::robots::parse_convex(crate::robots::PR2_CONVEX)
                .expect("the embedded PR2 pieces parse (checked by tests)");
            Self::from_urdf_srdf_with_meshes(
                crate::robots::PR2_EXACT_URDF,
                crate::robots::PR2_EXACT_SRDF,
                &mut |file| {
                    let rel = file
                        .strip_prefix("package://pr2_description/")
                        .unwrap_or(file);
                    pieces
                        .get(rel)
                        .cloned()
                        .ok_or_else(|| "not among the embedded PR2 pieces".to_owned())
                },
            )
            .expect("the embedded exact PR2 model is valid (checked by tests)")
        })
        .clone()
    }

    /// Loads a URDF without semantics (no groups, no disabled collisions).
    ///
    /// # Examples
    /// ```
    /// let urdf = r#"<robot name="r"><link name="a"/><link name="b"/>
    ///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    ///   <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    /// let robot = pickplace::kinematics::Robot::from_urdf(urdf).unwrap();
    /// assert_eq!(robot.num_variables(), 1);
    /// assert!(pickplace::kinematics::Robot::from_urdf("<robot").is_err());
    /// ```
    pub fn from_urdf(urdf: &str) -> Result<Robot, KinematicsError> {
        Self::from_urdf_srdf(urdf, "")
    }

    /// Loads a URDF and an SRDF (the SRDF may be empty), turning every collision mesh into
    /// convex pieces with `resolve`: given the file name as the URDF writes it, it returns
    /// the pieces (each a point set whose hull is the piece, in the mesh's own frame,
    /// unscaled) or the reason it cannot. The element's `scale` is applied here; a mesh
    /// named by several links is resolved once.
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::{Geometry, Robot};
    /// use pickplace::nalgebra::Point3;
    /// let urdf = r#"<robot name="r"><link name="a"><collision><geometry>
    ///   <mesh filename="package://r/m.stl" scale="2 2 2"/></geometry></collision></link></robot>"#;
    /// let cube: Vec<Point3<f64>> = (0..8)
    ///     .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64))
    ///     .collect();
    /// let r = Robot::from_urdf_srdf_with_meshes(urdf, "", &mut |_| Ok(vec![cube.clone()])).unwrap();
    /// let Geometry::Convex { points } = &r.links()[0].collisions[0].geometry else { panic!() };
    /// assert_eq!(points[7], Point3::new(2.0, 2.0, 2.0));
    /// let missing = Robot::from_urdf_srdf_with_meshes(urdf, "", &mut |_| Err("not found".into()));
    /// assert!(missing.unwrap_err().to_string().contains("m.stl"));
    /// ```
    pub fn from_urdf_srdf_with_meshes(
        urdf: &str,
        srdf: &str,
        resolve: &mut dyn FnMut(&str) -> Result<Vec<Vec<nalgebra::Point3<f64>>>, String>,
    ) -> Result<Robot, KinematicsError> {
        let mut robot = Self::from_urdf_srdf(urdf, srdf)?;
        let mut cache: HashMap<String, Vec<std::sync::Arc<[nalgebra::Point3<f64>]>>> =
            HashMap::new();
        for link in &mut robot.links {
            let mut out = Vec::with_capacity(link.collisions.len());
            for c in link.collisions.drain(..) {
                let Geometry::Mesh { filename, scale } = &c.geometry else {
                    out.push(c);
                    continue;
                };
                let err = |reason: String| KinematicsError::Mesh {
                    link: link.name.clone(),
                    file: filename.clone(),
                    reason,
                };
                if scale.iter().any(|s| *s == 0.0) {
                    return Err(err(format!("zero scale {:?}", scale.as_slice())));
                }
                let key = format!("{filename}|{} {} {}", scale.x, scale.y, scale.z);
                if !cache.contains_key(&key) {
                    let pieces = resolve(filename).map_err(err)?;
                    if pieces.is_empty() {
                        return Err(err("no convex pieces".into()));
                    }
                    let mut scaled = Vec::with_capacity(pieces.len());
                    for p in pieces {
                        if p.len() < 4 || p.iter().any(|q| !q.coords.iter().all(|v| v.is_finite()))
                        {
                            return Err(err(
                                "a piece with fewer than four points or a non-finite point".into(),
                            ));
                        }
                        scaled.push(
                            p.iter()
                                .map(|q| nalgebra::Point3::from(q.coords.component_mul(scale)))
                                .collect::<Vec<_>>()
                                .into(),
                        );
                    }
                    cache.insert(key.clone(), scaled);
                }
                for points in &cache[&key] {
                    out.push(Collision {
                        origin: c.origin,
                        geometry: Geometry::Convex {
                            points: points.clone(),
                        },
                    });
                }
            }
            link.collisions = out;
        }
        Ok(robot)
    }

    /// Loads a URDF and an SRDF (the SRDF may be empty). Collision meshes stay
    /// [`Geometry::Mesh`] references that collision checks skip; use
    /// [`Robot::from_urdf_srdf_with_meshes`] (or `collision::load_robot`) to check them.
    pub fn from_urdf_srdf(urdf: &str, srdf: &str) -> Result<Robot, KinematicsError> {
        let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(urdf))
            .map_err(|_| KinematicsError::MalformedUrdf("parser panicked".into()))?
            .map_err(|e| KinematicsError::MalformedUrdf(e.to_string()))?;
        let mut robot = Self::from_parsed(&parsed)?;
        if !srdf.trim().is_empty() {
            robot.semantic = Semantic::parse(srdf, &robot)?;
        }
        Ok(robot)
    }

    fn from_parsed(u: &urdf_rs::Robot) -> Result<Robot, KinematicsError> {
        if u.links.is_empty() {
            return Err(KinematicsError::MalformedUrdf("no links".into()));
        }
        if u.links.len() > u16::MAX as usize || u.joints.len() > u16::MAX as usize {
            return Err(KinematicsError::MalformedUrdf(
                "too many links or joints".into(),
            ));
        }
        let mut link_index = HashMap::new();
        let mut links = Vec::with_capacity(u.links.len());
        for (i, l) in u.links.iter().enumerate() {
            if link_index
                .insert(l.name.clone(), LinkId(i as u16))
                .is_some()
            {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "duplicate link `{}`",
                    l.name
                )));
            }
            let mut collisions = Vec::new();
            for c in &l.collision {
                let origin = iso_from_xyz_rpy(
                    finite3(c.origin.xyz.0, "collision origin")?,
                    finite3(c.origin.rpy.0, "collision origin")?,
                );
                let geometry = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => {
                        let s = finite3(size.0, "box size")?;
                        Geometry::Box {
                            size: Vector3::from(s),
                        }
                    }
                    urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
                    urdf_rs::Geometry::Mesh { filename, scale } => Geometry::Mesh {
                        filename: filename.clone(),
                        scale: Vector3::from(scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3])),
                    },
                };
                let dims_ok = match &geometry {
                    Geometry::Box { size } => size.iter().all(|v| *v >= 0.0),
                    Geometry::Cylinder { radius, length }
                    | Geometry::Capsule { radius, length } => {
                        radius.is_finite() && length.is_finite() && *radius >= 0.0 && *length >= 0.0
                    }
                    Geometry::Sphere { radius } => radius.is_finite() && *radius >= 0.0,
                    Geometry::Convex { .. } => true,
                    Geometry::Mesh { scale, .. } => scale.iter().all(|v| v.is_finite()),
                };
                if !dims_ok {
                    return Err(KinematicsError::MalformedUrdf(format!(
                        "invalid collision geometry in link `{}`",
                        l.name
                    )));
                }
                collisions.push(Collision { origin, geometry });
            }
            links.push(Link {
                name: l.name.clone(),
                parent_joint: None,
                child_joints: Vec::new(),
                collisions,
            });
        }
        let mut joint_index = HashMap::new();
        let mut joints = Vec::with_capacity(u.joints.len());
        for (i, j) in u.joints.iter().enumerate() {
            let id = JointId(i as u16);
            if joint_index.insert(j.name.clone(), id).is_some() {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "duplicate joint `{}`",
                    j.name
                )));
            }
            let parent = *link_index.get(&j.parent.link).ok_or_else(|| {
                KinematicsError::MalformedUrdf(format!(
                    "joint `{}` names unknown parent link `{}`",
                    j.name, j.parent.link
                ))
            })?;
            let child = *link_index.get(&j.child.link).ok_or_else(|| {
                KinematicsError::MalformedUrdf(format!(
                    "joint `{}` names unknown child link `{}`",
                    j.name, j.child.link
                ))
            })?;
            if links[child.0 as usize].parent_joint.is_some() {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "link `{}` has two parent joints",
                    j.child.link
                )));
            }
            if parent == child {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "joint `{}` connects link `{}` to itself",
                    j.name, j.parent.link
                )));
            }
            links[child.0 as usize].parent_joint = Some(id);
            links[parent.0 as usize].child_joints.push(id);
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => JointType::Fixed,
                urdf_rs::JointType::Revolute => JointType::Revolute,
                urdf_rs::JointType::Continuous => JointType::Continuous,
                urdf_rs::JointType::Prismatic => JointType::Prismatic,
                ref other => {
                    return Err(KinematicsError::MalformedUrdf(format!(
                        "joint `{}` has unsupported type {other:?}",
                        j.name
                    )));
                }
            };
            let origin = iso_from_xyz_rpy(
                finite3(j.origin.xyz.0, "joint origin")?,
                finite3(j.origin.rpy.0, "joint origin")?,
            );
            let axis_v = Vector3::from(finite3(j.axis.xyz.0, "joint axis")?);
            let axis = if kind == JointType::Fixed {
                Unit::try_new(axis_v, 1e-12).unwrap_or(Vector3::x_axis())
            } else {
                Unit::try_new(axis_v, 1e-12).ok_or_else(|| {
                    KinematicsError::MalformedUrdf(format!("joint `{}` has a zero axis", j.name))
                })?
            };
            let lim = &j.limit;
            let limits = match kind {
                JointType::Continuous => Limits {
                    lower: -std::f64::consts::PI,
                    upper: std::f64::consts::PI,
                    hard_lower: f64::NEG_INFINITY,
                    hard_upper: f64::INFINITY,
                    velocity: lim.velocity,
                    effort: lim.effort,
                },
                JointType::Fixed => Limits {
                    lower: 0.0,
                    upper: 0.0,
                    hard_lower: 0.0,
                    hard_upper: 0.0,
                    velocity: 0.0,
                    effort: 0.0,
                },
                _ => {
                    let (mut lo, mut hi) = (lim.lower, lim.upper);
                    if let Some(s) = &j.safety_controller {
                        lo = lo.max(s.soft_lower_limit);
                        hi = hi.min(s.soft_upper_limit);
                    }
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        return Err(KinematicsError::MalformedUrdf(format!(
                            "joint `{}` has invalid limits [{lo}, {hi}]",
                            j.name
                        )));
                    }
                    Limits {
                        lower: lo,
                        upper: hi,
                        hard_lower: lim.lower,
                        hard_upper: lim.upper,
                        velocity: lim.velocity,
                        effort: lim.effort,
                    }
                }
            };
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent,
                child,
                origin,
                axis,
                limits,
                mimic: None,
                variable: None,
            });
        }
        for (i, j) in u.joints.iter().enumerate() {
            if let Some(m) = &j.mimic {
                let master = *joint_index.get(&m.joint).ok_or_else(|| {
                    KinematicsError::MalformedUrdf(format!(
                        "joint `{}` mimics unknown joint `{}`",
                        j.name, m.joint
                    ))
                })?;
                if master.0 as usize == i {
                    return Err(KinematicsError::MalformedUrdf(format!(
                        "joint `{}` mimics itself",
                        j.name
                    )));
                }
                joints[i].mimic = Some(Mimic {
                    joint: master,
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                });
            }
        }
        // Mimic masters must be independent joints.
        for j in &joints {
            if let Some(m) = j.mimic
                && joints[m.joint.0 as usize].mimic.is_some()
            {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "joint `{}` mimics a mimic joint",
                    j.name
                )));
            }
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| links[i].parent_joint.is_none())
            .collect();
        if roots.len() != 1 {
            return Err(KinematicsError::MalformedUrdf(format!(
                "expected one root link, found {}",
                roots.len()
            )));
        }
        let root = LinkId(roots[0] as u16);
        // Topological order by depth-first traversal from the root.
        let mut joint_order = Vec::with_capacity(joints.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            for &jid in links[l.0 as usize].child_joints.iter().rev() {
                joint_order.push(jid);
                stack.push(joints[jid.0 as usize].child);
            }
        }
        if joint_order.len() != joints.len() {
            return Err(KinematicsError::MalformedUrdf(
                "kinematic tree has a cycle".into(),
            ));
        }
        let mut variables = Vec::new();
        for &jid in &joint_order {
            let j = &mut joints[jid.0 as usize];
            if j.is_movable() && j.mimic.is_none() {
                j.variable = Some(variables.len());
                variables.push(jid);
            }
        }
        Ok(Robot {
            name: u.name.clone(),
            links,
            joints,
            root,
            joint_order,
            variables,
            link_index,
            joint_index,
            semantic: Semantic::default(),
        })
    }

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The root link.
    pub fn root(&self) -> LinkId {
        self.root
    }
    /// All links, indexed by [`LinkId`].
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// All joints, indexed by [`JointId`].
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// A link by id.
    pub fn link(&self, id: LinkId) -> &Link {
        &self.links[id.0 as usize]
    }
    /// A joint by id.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.0 as usize]
    }
    /// Looks a link up by name.
    pub fn link_id(&self, name: &str) -> Option<LinkId> {
        self.link_index.get(name).copied()
    }
    /// Looks a joint up by name.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joint_index.get(name).copied()
    }
    /// Looks a link up by name, with a typed error.
    pub fn require_link(&self, name: &str) -> Result<LinkId, KinematicsError> {
        self.link_id(name)
            .ok_or_else(|| KinematicsError::UnknownLink(name.to_owned()))
    }
    /// Looks a joint up by name, with a typed error.
    pub fn require_joint(&self, name: &str) -> Result<JointId, KinematicsError> {
        self.joint_id(name)
            .ok_or_else(|| KinematicsError::UnknownJoint(name.to_owned()))
    }
    /// Joints in topological order.
    pub fn joint_order(&self) -> &[JointId] {
        &self.joint_order
    }
    /// Number of independent movable joints (the state vector's length).
    pub fn num_variables(&self) -> usize {
        self.variables.len()
    }
    /// Independent movable joints in state-vector order.
    pub fn variables(&self) -> &[JointId] {
        &self.variables
    }
    /// State-vector index of a joint (none for fixed and mimic joints).
    pub fn variable_index(&self, id: JointId) -> Option<usize> {
        self.joints[id.0 as usize].variable
    }
    /// A group from the SRDF.
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.semantic.groups.iter().find(|g| g.name == name)
    }
    /// A group from the SRDF, with a typed error.
    pub fn require_group(&self, name: &str) -> Result<&Group, KinematicsError> {
        self.group(name)
            .ok_or_else(|| KinematicsError::UnknownGroup(name.to_owned()))
    }
    /// All SRDF groups.
    pub fn groups(&self) -> &[Group] {
        &self.semantic.groups
    }
    /// All SRDF named states.
    pub fn named_states(&self) -> &[NamedState] {
        &self.semantic.states
    }
    /// SRDF semantics (groups, states, disabled collision pairs).
    pub fn semantic(&self) -> &Semantic {
        &self.semantic
    }

    /// The default state: every variable at 0 clamped into its limits
    /// (so the PR2 torso sits at its lower soft limit, 0.0115 m).
    ///
    /// # Examples
    /// ```
    /// let pr2 = pickplace::kinematics::Robot::pr2();
    /// let q = pr2.default_state();
    /// let torso = pr2.variable_index(pr2.joint_id("torso_lift_joint").unwrap()).unwrap();
    /// assert!((q[torso] - 0.0115).abs() < 1e-12);
    /// ```
    pub fn default_state(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|&j| {
                let l = self.joints[j.0 as usize].limits;
                0.0f64.clamp(l.lower, l.upper)
            })
            .collect()
    }

    /// A state from a name -> value map over the default state. Unknown names, non-finite
    /// values and values outside a joint's limits are errors ([`KinematicsError::OutsideLimits`]
    /// names the joint and its limits); continuous joints take any finite value.
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::KinematicsError;
    /// let pr2 = pickplace::kinematics::Robot::pr2();
    /// let q = pr2.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
    /// assert!(pr2.state_from_map([("no_such_joint", 0.2)]).is_err());
    /// assert!(matches!(
    ///     pr2.state_from_map([("torso_lift_joint", 50.0)]),
    ///     Err(KinematicsError::OutsideLimits { joint, .. }) if joint == "torso_lift_joint"
    /// ));
    /// # let _ = q;
    /// ```
    pub fn state_from_map<'a, I>(&self, values: I) -> Result<Vec<f64>, KinematicsError>
    where
        I: IntoIterator<Item = (&'a str, f64)>,
    {
        let mut q = self.default_state();
        for (name, v) in values {
            let id = self.require_joint(name)?;
            if !v.is_finite() {
                return Err(KinematicsError::NonFinite(format!(
                    "state value of `{name}`"
                )));
            }
            let jt = &self.joints[id.0 as usize];
            // Mimic joints follow their masters and fixed joints have no value: only
            // independent joints take the given value.
            if let Some(i) = jt.variable {
                // The same tolerance as `check_state`: a value read back from a state
                // written at a limit is still inside.
                if jt.kind != JointType::Continuous
                    && (v < jt.limits.lower - 1e-9 || v > jt.limits.upper + 1e-9)
                {
                    return Err(KinematicsError::OutsideLimits {
                        joint: name.to_owned(),
                        value: v,
                        lower: jt.limits.lower,
                        upper: jt.limits.upper,
                    });
                }
                q[i] = v;
            }
        }
        Ok(q)
    }

    /// The value of any joint in a full state, following mimic relations (0 for fixed joints).
    #[inline]
    pub fn joint_value(&self, state: &[f64], id: JointId) -> f64 {
        let j = &self.joints[id.0 as usize];
        if let Some(i) = j.variable {
            state[i]
        } else if let Some(m) = j.mimic {
            match self.joints[m.joint.0 as usize].variable {
                Some(i) => m.multiplier * state[i] + m.offset,
                None => m.offset,
            }
        } else {
            0.0
        }
    }

    /// Links on the path from `base` down to `tip` (both included), or an error if `tip`
    /// is not below `base`.
    pub fn path(&self, base: LinkId, tip: LinkId) -> Result<Vec<JointId>, KinematicsError> {
        let mut joints = Vec::new();
        let mut l = tip;
        while l != base {
            match self.links[l.0 as usize].parent_joint {
                Some(j) => {
                    joints.push(j);
                    l = self.joints[j.0 as usize].parent;
                }
                None => {
                    return Err(KinematicsError::NotAChain {
                        base: self.links[base.0 as usize].name.clone(),
                        tip: self.links[tip.0 as usize].name.clone(),
                    });
                }
            }
        }
        joints.reverse();
        Ok(joints)
    }

    /// Checks a full state's length, finiteness and limits.
    pub fn check_state(&self, state: &[f64]) -> Result<(), KinematicsError> {
        if state.len() != self.variables.len() {
            return Err(KinematicsError::WrongLength {
                expected: self.variables.len(),
                got: state.len(),
            });
        }
        for (i, &jid) in self.variables.iter().enumerate() {
            let j = &self.joints[jid.0 as usize];
            let v = state[i];
            if !v.is_finite() {
                return Err(KinematicsError::NonFinite(format!("value of `{}`", j.name)));
            }
            if j.kind != JointType::Continuous
                && (v < j.limits.lower - 1e-9 || v > j.limits.upper + 1e-9)
            {
                return Err(KinematicsError::OutsideLimits {
                    joint: j.name.clone(),
                    value: v,
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                });
            }
        }
        Ok(())
    }
}
