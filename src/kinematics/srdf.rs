//! SRDF semantics: planning groups, named states, end effectors, disabled collision pairs.

use super::error::KinematicsError;
use super::model::{JointId, LinkId, Robot};

/// A planning group, flattened: its independent movable joints and its links.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Group name.
    pub name: String,
    /// Independent movable joints in tree order.
    pub joints: Vec<JointId>,
    /// Links of the group.
    pub links: Vec<LinkId>,
    /// `(base, tip)` when the group is defined as one chain.
    pub chain: Option<(LinkId, LinkId)>,
}

/// A named joint configuration of a group (`group_state`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedState {
    /// State name.
    pub name: String,
    /// Group name.
    pub group: String,
    /// Joint values.
    pub values: Vec<(JointId, f64)>,
}

/// An end effector declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct EndEffector {
    /// Name.
    pub name: String,
    /// Link it is attached to.
    pub parent_link: LinkId,
    /// Group of the end effector's links.
    pub group: String,
}

/// Why a link pair never needs checking (MoveIt setup-assistant vocabulary).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DisableReason {
    /// Connected by a joint (possibly through geometry-less links).
    Adjacent,
    /// In collision in the default state.
    Default,
    /// In collision in (nearly) every sample.
    Always,
    /// Never in collision in any sample.
    Never,
    /// Anything else the file says.
    User,
}

/// A pair of links whose collisions are ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DisabledPair {
    /// First link (the smaller id).
    pub a: LinkId,
    /// Second link.
    pub b: LinkId,
    /// Why.
    pub reason: DisableReason,
}

/// Everything the SRDF says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Semantic {
    /// Groups.
    pub groups: Vec<Group>,
    /// Named states.
    pub states: Vec<NamedState>,
    /// End effectors.
    pub end_effectors: Vec<EndEffector>,
    /// Disabled collision pairs.
    pub disabled: Vec<DisabledPair>,
    /// Names of virtual joints (not part of the URDF).
    pub virtual_joints: Vec<String>,
}

fn attr<'a>(n: &roxmltree::Node<'a, 'a>, name: &str) -> Result<&'a str, KinematicsError> {
    n.attribute(name).ok_or_else(|| {
        KinematicsError::MalformedSrdf(format!(
            "<{}> lacks attribute `{}`",
            n.tag_name().name(),
            name
        ))
    })
}

impl Semantic {
    /// Parses SRDF text against a robot model. Every name must resolve.
    pub fn parse(text: &str, robot: &Robot) -> Result<Semantic, KinematicsError> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| KinematicsError::MalformedSrdf(e.to_string()))?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(KinematicsError::MalformedSrdf(
                "root element is not <robot>".into(),
            ));
        }
        let mut sem = Semantic::default();
        for n in root.children().filter(|n| n.is_element()) {
            if n.tag_name().name() == "virtual_joint" {
                sem.virtual_joints.push(attr(&n, "name")?.to_owned());
            }
        }
        let link = |name: &str| {
            robot
                .link_id(name)
                .ok_or_else(|| KinematicsError::MalformedSrdf(format!("unknown link `{name}`")))
        };
        // Groups may reference groups defined later: resolve iteratively.
        let group_nodes: Vec<_> = root
            .children()
            .filter(|n| n.has_tag_name("group"))
            .collect();
        let mut pending: Vec<usize> = (0..group_nodes.len()).collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut still = Vec::new();
            for &gi in &pending {
                let g = &group_nodes[gi];
                let name = attr(g, "name")?;
                let mut joints: Vec<JointId> = Vec::new();
                let mut links: Vec<LinkId> = Vec::new();
                let mut chain = None;
                let mut blocked = false;
                for c in g.children().filter(|c| c.is_element()) {
                    match c.tag_name().name() {
                        "joint" => {
                            let jn = attr(&c, "name")?;
                            if sem.virtual_joints.iter().any(|v| v == jn) {
                                continue;
                            }
                            let j = robot.joint_id(jn).ok_or_else(|| {
                                KinematicsError::MalformedSrdf(format!(
                                    "group `{name}`: unknown joint `{jn}`"
                                ))
                            })?;
                            joints.push(j);
                            links.push(robot.joint(j).child);
                        }
                        // A passive joint moves with the group (its child link is one
                        // of the group's) but is not one of its variables.
                        "passive_joint" => {
                            let jn = attr(&c, "name")?;
                            let j = robot.joint_id(jn).ok_or_else(|| {
                                KinematicsError::MalformedSrdf(format!(
                                    "group `{name}`: unknown passive joint `{jn}`"
                                ))
                            })?;
                            links.push(robot.joint(j).child);
                        }
                        "link" => {
                            let l = link(attr(&c, "name")?)?;
                            links.push(l);
                            if let Some(j) = robot.link(l).parent_joint {
                                joints.push(j);
                            }
                        }
                        "chain" => {
                            let b = link(attr(&c, "base_link")?)?;
                            let t = link(attr(&c, "tip_link")?)?;
                            let path = robot.path(b, t).map_err(|e| {
                                KinematicsError::MalformedSrdf(format!("group `{name}`: {e}"))
                            })?;
                            links.push(b);
                            for j in path {
                                joints.push(j);
                                links.push(robot.joint(j).child);
                            }
                            chain = Some((b, t));
                        }
                        "group" => {
                            let sub = attr(&c, "name")?;
                            match sem.groups.iter().find(|s| s.name == sub) {
                                Some(s) => {
                                    joints.extend(&s.joints);
                                    links.extend(&s.links);
                                }
                                None => blocked = true,
                            }
                        }
                        other => {
                            return Err(KinematicsError::MalformedSrdf(format!(
                                "group `{name}`: unexpected <{other}>"
                            )));
                        }
                    }
                }
                if blocked {
                    still.push(gi);
                    continue;
                }
                let mut vars: Vec<JointId> = joints
                    .into_iter()
                    .filter(|&j| robot.joint(j).variable.is_some())
                    .collect();
                vars.sort_by_key(|&j| robot.joint(j).variable);
                vars.dedup();
                links.sort();
                links.dedup();
                sem.groups.push(Group {
                    name: name.to_owned(),
                    joints: vars,
                    links,
                    chain,
                });
            }
            if still.len() == before {
                let names: Vec<_> = still
                    .iter()
                    .filter_map(|&i| group_nodes[i].attribute("name"))
                    .collect();
                return Err(KinematicsError::MalformedSrdf(format!(
                    "groups {names:?} reference undefined or cyclic subgroups"
                )));
            }
            pending = still;
        }
        let mut unknown_pairs = 0usize;
        for n in root.children().filter(|n| n.is_element()) {
            match n.tag_name().name() {
                "group_state" => {
                    let name = attr(&n, "name")?.to_owned();
                    let group = attr(&n, "group")?.to_owned();
                    if !sem.groups.iter().any(|g| g.name == group) {
                        return Err(KinematicsError::MalformedSrdf(format!(
                            "state `{name}` names unknown group `{group}`"
                        )));
                    }
                    let mut values = Vec::new();
                    for c in n.children().filter(|c| c.has_tag_name("joint")) {
                        let jn = attr(&c, "name")?;
                        let j = robot.joint_id(jn).ok_or_else(|| {
                            KinematicsError::MalformedSrdf(format!(
                                "state `{name}`: unknown joint `{jn}`"
                            ))
                        })?;
                        let v: f64 = attr(&c, "value")?.trim().parse().map_err(|_| {
                            KinematicsError::MalformedSrdf(format!(
                                "state `{name}`: bad value for `{jn}`"
                            ))
                        })?;
                        if !v.is_finite() {
                            return Err(KinematicsError::MalformedSrdf(format!(
                                "state `{name}`: non-finite value"
                            )));
                        }
                        values.push((j, v));
                    }
                    sem.states.push(NamedState {
                        name,
                        group,
                        values,
                    });
                }
                "end_effector" => {
                    sem.end_effectors.push(EndEffector {
                        name: attr(&n, "name")?.to_owned(),
                        parent_link: link(attr(&n, "parent_link")?)?,
                        group: attr(&n, "group")?.to_owned(),
                    });
                }
                "disable_collisions" => {
                    // A pair naming a link the URDF lacks allows nothing and is skipped,
                    // as MoveIt does (Fetch's SRDF names `bellows_link2`); an SRDF whose
                    // pairs all name unknown links is refused below.
                    let (Ok(a), Ok(b)) = (link(attr(&n, "link1")?), link(attr(&n, "link2")?))
                    else {
                        unknown_pairs += 1;
                        continue;
                    };
                    let reason = match n.attribute("reason").unwrap_or("") {
                        "Adjacent" => DisableReason::Adjacent,
                        "Default" => DisableReason::Default,
                        "Always" => DisableReason::Always,
                        "Never" => DisableReason::Never,
                        _ => DisableReason::User,
                    };
                    sem.disabled.push(DisabledPair {
                        a: a.min(b),
                        b: a.max(b),
                        reason,
                    });
                }
                _ => {}
            }
        }
        if unknown_pairs > 0 && sem.disabled.is_empty() {
            return Err(KinematicsError::MalformedSrdf(format!(
                "all {unknown_pairs} disable_collisions pairs name links the URDF lacks (an SRDF for another robot?)"
            )));
        }
        Ok(sem)
    }

    /// True when collisions between `a` and `b` are disabled.
    pub fn is_disabled(&self, a: LinkId, b: LinkId) -> bool {
        let (a, b) = (a.min(b), a.max(b));
        self.disabled.iter().any(|p| p.a == a && p.b == b)
    }
}
