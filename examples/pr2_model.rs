//! Builds `robots/pr2/` from the reference PR2 description.
//!
//! `cargo run --release --example pr2_model -- [--reference DIR] [--out robots/pr2] [--samples 10000]`
//!
//! 1. Copies every joint of the reference URDF verbatim (origins, axes, limits, safety
//!    controllers, mimics) and every link's inertial.
//! 2. Replaces each collision mesh by primitives fitted to it (boxes, cylinders, capsules
//!    written as a cylinder plus two spheres so that any URDF parser reads them), covering
//!    every vertex and dense surface samples; writes `FIT.md` with the coverage and the
//!    volume over the meshes' convex hulls, and `pr2_spheres.json`, a covering sphere set
//!    per link.
//! 3. Computes the SRDF's disabled collision pairs by seeded sampling (adjacent, default,
//!    always, never) and writes `pr2.srdf` with the groups, states and end effectors.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::{Isometry3, Point3};
use pickplace::collision::TriMesh;
use pickplace::collision::acm::compute_disabled_pairs;
use pickplace::collision::fit::{Primitive, Shape, cover_with_spheres, fit_points};
use pickplace::kinematics::{DisableReason, Robot};

const SPACING: f64 = 0.003;
const SPHERE_EXCESS: f64 = 0.03;
/// Pairs closer than this count as colliding in the collision-matrix sampling.
const ACM_MARGIN: f64 = 0.01;

fn parse_xyz(s: Option<&str>) -> [f64; 3] {
    let mut v = [0.0; 3];
    if let Some(s) = s {
        for (i, t) in s.split_whitespace().take(3).enumerate() {
            v[i] = t.parse().expect("number in reference URDF");
        }
    }
    v
}

fn iso(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        nalgebra::Translation3::new(xyz[0], xyz[1], xyz[2]),
        nalgebra::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn fmt_origin(x: &Isometry3<f64>) -> String {
    let t = x.translation.vector;
    let (r, p, y) = x.rotation.euler_angles();
    format!(
        "<origin xyz=\"{:.6} {:.6} {:.6}\" rpy=\"{:.9} {:.9} {:.9}\"/>",
        t.x, t.y, t.z, r, p, y
    )
}

/// URDF geometry elements for one primitive (capsules become a cylinder and two spheres).
fn primitive_xml(p: &Primitive) -> Vec<String> {
    let z = |d: f64| p.pose * Isometry3::translation(0.0, 0.0, d);
    match p.shape {
        Shape::Box { half } => vec![format!(
            "{}<geometry><box size=\"{:.6} {:.6} {:.6}\"/></geometry>",
            fmt_origin(&p.pose),
            2.0 * half.x,
            2.0 * half.y,
            2.0 * half.z
        )],
        Shape::Cylinder {
            radius,
            half_length,
        } => vec![format!(
            "{}<geometry><cylinder radius=\"{:.6}\" length=\"{:.6}\"/></geometry>",
            fmt_origin(&p.pose),
            radius,
            2.0 * half_length
        )],
        Shape::Sphere { radius } => vec![format!(
            "{}<geometry><sphere radius=\"{:.6}\"/></geometry>",
            fmt_origin(&p.pose),
            radius
        )],
        Shape::Capsule {
            radius,
            half_length,
        } => vec![
            format!(
                "{}<geometry><cylinder radius=\"{:.6}\" length=\"{:.6}\"/></geometry>",
                fmt_origin(&p.pose),
                radius,
                2.0 * half_length
            ),
            format!(
                "{}<geometry><sphere radius=\"{:.6}\"/></geometry>",
                fmt_origin(&z(half_length)),
                radius
            ),
            format!(
                "{}<geometry><sphere radius=\"{:.6}\"/></geometry>",
                fmt_origin(&z(-half_length)),
                radius
            ),
        ],
    }
}

fn round_up_primitive(p: &Primitive) -> Primitive {
    // Written with 6 decimals: grow by 2e-6 so rounding never uncovers a point.
    let g = 2e-6;
    let shape = match p.shape {
        Shape::Box { half } => Shape::Box {
            half: half.add_scalar(g),
        },
        Shape::Cylinder {
            radius,
            half_length,
        } => Shape::Cylinder {
            radius: radius + g,
            half_length: half_length + g,
        },
        Shape::Capsule {
            radius,
            half_length,
        } => Shape::Capsule {
            radius: radius + g,
            half_length,
        },
        Shape::Sphere { radius } => Shape::Sphere { radius: radius + g },
    };
    Primitive {
        pose: p.pose,
        shape,
    }
}

fn hull_volume(points: &[Point3<f64>]) -> f64 {
    let pts: Vec<parry3d::math::Vector> = points
        .iter()
        .map(pickplace::collision::convert::point_to_parry)
        .collect();
    let (v, idx) = parry3d::transformation::convex_hull(&pts);
    let c = v.iter().fold(parry3d::math::Vector::ZERO, |a, b| a + *b) / v.len() as f32;
    idx.iter()
        .map(|t| {
            let (a, b, d) = (
                v[t[0] as usize] - c,
                v[t[1] as usize] - c,
                v[t[2] as usize] - c,
            );
            (a.dot(b.cross(d)) as f64) / 6.0
        })
        .sum::<f64>()
        .abs()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut reference: Option<PathBuf> = std::env::var_os("PICKPLACE_REFERENCE").map(PathBuf::from);
    let mut out = PathBuf::from("robots/pr2");
    let mut samples = 10000usize;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reference" => reference = args.next().map(PathBuf::from),
            "--out" => out = PathBuf::from(args.next().expect("--out DIR")),
            "--samples" => {
                samples = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--samples N")
            }
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    let reference = reference.unwrap_or_else(|| PathBuf::from("../shared/reference"));
    let desc = reference.join("pr2_description");
    let urdf_path = desc.join("urdf/pr2.urdf");
    let text = std::fs::read_to_string(&urdf_path).unwrap_or_else(|e| {
        eprintln!("cannot read {}: {e}", urdf_path.display());
        std::process::exit(1)
    });
    let doc = roxmltree::Document::parse(&text).expect("reference URDF is XML");
    let root = doc.root_element();

    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<!-- Generated by the pr2_model example (cargo run, release, example pr2_model). Joints are the reference PR2\n");
    xml.push_str(
        "     description's, copied verbatim; collision geometry is primitives fitted by\n",
    );
    xml.push_str(
        "     pickplace::collision::fit to the reference collision meshes (see FIT.md). -->\n",
    );
    xml.push_str("<robot name=\"pr2\">\n");
    let mut report = String::new();
    writeln!(report, "# PR2 collision primitives: fit report\n").unwrap();
    writeln!(report, "Generated by `cargo run --release --example pr2_model`. Each reference collision mesh is covered by").unwrap();
    writeln!(
        report,
        "primitives; coverage is checked on every vertex and on surface samples every {:.0} mm.",
        SPACING * 1000.0
    )
    .unwrap();
    writeln!(report, "`max outside` is the largest distance of any vertex or sample outside all of its link's primitives").unwrap();
    writeln!(report, "(negative: inside). Volumes are sums of primitive volumes over the mesh's convex hull volume.\n").unwrap();
    writeln!(report, "| link | mesh | primitives | max outside (mm) | hull (cm^3) | primitives (cm^3) | ratio | spheres |").unwrap();
    writeln!(report, "|---|---|---|---|---|---|---|---|").unwrap();
    let mut spheres: BTreeMap<String, Vec<[f64; 4]>> = BTreeMap::new();
    let mut tot_hull = 0.0;
    let mut tot_prim = 0.0;
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut cache: BTreeMap<String, (Vec<Primitive>, f64, f64, f64)> = BTreeMap::new();
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "joint" => {
                xml.push_str("  ");
                xml.push_str(&text[node.range()]);
                xml.push('\n');
            }
            "link" => {
                let name = node.attribute("name").expect("link name");
                writeln!(xml, "  <link name=\"{name}\">").unwrap();
                if let Some(inertial) = node.children().find(|c| c.has_tag_name("inertial")) {
                    writeln!(xml, "    {}", &text[inertial.range()]).unwrap();
                }
                let mut elems: Vec<String> = Vec::new();
                let mut link_prims: Vec<Primitive> = Vec::new();
                for col in node.children().filter(|c| c.has_tag_name("collision")) {
                    let origin = col.children().find(|c| c.has_tag_name("origin"));
                    let o = iso(
                        parse_xyz(origin.and_then(|o| o.attribute("xyz"))),
                        parse_xyz(origin.and_then(|o| o.attribute("rpy"))),
                    );
                    let geom = col
                        .children()
                        .find(|c| c.has_tag_name("geometry"))
                        .expect("geometry");
                    let g = geom.children().find(|c| c.is_element()).expect("shape");
                    if g.tag_name().name() != "mesh" {
                        // Already a primitive: keep it as the reference gives it.
                        elems.push(text[col.range()].to_owned());
                        if g.tag_name().name() == "box" {
                            let s = parse_xyz(g.attribute("size"));
                            link_prims.push(Primitive {
                                pose: o,
                                shape: Shape::Box {
                                    half: nalgebra::Vector3::new(s[0], s[1], s[2]) * 0.5,
                                },
                            });
                        }
                        continue;
                    }
                    let file = g.attribute("filename").expect("mesh filename");
                    let rel = file.trim_start_matches("package://pr2_description/");
                    let scale = g
                        .attribute("scale")
                        .map(|s| parse_xyz(Some(s)))
                        .unwrap_or([1.0; 3]);
                    let key = format!(
                        "{rel}|{:?}|{:?}",
                        scale,
                        (o.translation.vector, o.rotation.coords)
                    );
                    let (prims, hull, prim_vol, outside) = cache
                        .entry(key)
                        .or_insert_with(|| {
                            let bytes = std::fs::read(desc.join(rel)).expect("reference mesh");
                            let mesh = TriMesh::from_stl(&bytes).expect("valid STL");
                            let pts: Vec<Point3<f64>> = mesh
                                .surface_samples(SPACING)
                                .iter()
                                .map(|p| {
                                    o * Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2])
                                })
                                .collect();
                            let verts: Vec<Point3<f64>> = mesh
                                .vertices
                                .iter()
                                .map(|p| {
                                    o * Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2])
                                })
                                .collect();
                            let prims: Vec<Primitive> = fit_points(&pts, 3, SPACING)
                                .iter()
                                .map(round_up_primitive)
                                .collect();
                            let outside = pickplace::collision::fit::max_outside(&pts, &prims);
                            let hull = hull_volume(&verts);
                            let vol: f64 = prims.iter().map(Primitive::volume).sum();
                            (prims, hull, vol, outside)
                        })
                        .clone();
                    tot_hull += hull;
                    tot_prim += prim_vol;
                    worst = worst.max(outside);
                    let kinds: Vec<&str> = prims
                        .iter()
                        .map(|p| match p.shape {
                            Shape::Box { .. } => "box",
                            Shape::Cylinder { .. } => "cylinder",
                            Shape::Capsule { .. } => "capsule",
                            Shape::Sphere { .. } => "sphere",
                        })
                        .collect();
                    let nspheres: usize = prims
                        .iter()
                        .map(|p| cover_with_spheres(p, SPHERE_EXCESS).len())
                        .sum();
                    writeln!(
                        report,
                        "| {name} | {rel} | {} | {:.2} | {:.1} | {:.1} | {:.2} | {nspheres} |",
                        kinds.join(" + "),
                        outside * 1000.0,
                        hull * 1e6,
                        prim_vol * 1e6,
                        prim_vol / hull
                    )
                    .unwrap();
                    for p in &prims {
                        for e in primitive_xml(p) {
                            elems.push(format!("<collision>{e}</collision>"));
                        }
                    }
                    link_prims.extend(prims);
                }
                for e in &elems {
                    // Visual = collision primitives (the project ships no meshes).
                    if e.starts_with("<collision>") {
                        let inner = &e["<collision>".len()..e.len() - "</collision>".len()];
                        writeln!(xml, "    <visual>{inner}</visual>").unwrap();
                    }
                }
                for e in &elems {
                    writeln!(xml, "    {e}").unwrap();
                }
                xml.push_str("  </link>\n");
                if !link_prims.is_empty() {
                    let s: Vec<[f64; 4]> = link_prims
                        .iter()
                        .flat_map(|p| cover_with_spheres(p, SPHERE_EXCESS))
                        .map(|s| {
                            let r = |v: f64| (v * 1e6).round() / 1e6;
                            [
                                r(s.centre.x),
                                r(s.centre.y),
                                r(s.centre.z),
                                r(s.radius + 2e-6),
                            ]
                        })
                        .collect();
                    spheres.insert(name.to_owned(), s);
                }
            }
            _ => {}
        }
    }
    xml.push_str("</robot>\n");
    writeln!(
        report,
        "\nAll meshes: worst max outside {:.3} mm; primitives {:.0} cm^3 over hulls {:.0} cm^3 = {:.2}.",
        worst * 1000.0,
        tot_prim * 1e6,
        tot_hull * 1e6,
        tot_prim / tot_hull
    )
    .unwrap();
    std::fs::create_dir_all(&out).expect("output dir");
    std::fs::write(out.join("pr2.urdf"), &xml).expect("write urdf");
    let sj = serde_json::json!({
        "comment": "Covering spheres per link [x, y, z, r] in the link frame, generated by the pr2_model example",
        "excess": SPHERE_EXCESS,
        "links": spheres,
    });
    std::fs::write(
        out.join("pr2_spheres.json"),
        serde_json::to_string_pretty(&sj).unwrap(),
    )
    .expect("write spheres");

    // Step 3: the SRDF.
    let srdf_head = srdf_semantics();
    let robot = Robot::from_urdf_srdf(&xml, &format!("{srdf_head}</robot>\n"))
        .expect("generated model loads");
    let acm = compute_disabled_pairs(&robot, samples, 0.95, ACM_MARGIN, 0);
    let mut srdf = srdf_head;
    writeln!(
        srdf,
        "    <!-- Disabled pairs from pickplace::collision::acm::compute_disabled_pairs: {} random states, seed 0, margin {} m,\n         'always' at >= 95% of samples; {} pairs with geometry, {} left enabled. -->",
        acm.samples, acm.margin, acm.pairs_considered, acm.enabled
    )
    .unwrap();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for p in &acm.disabled {
        let reason = match p.reason {
            DisableReason::Adjacent => "Adjacent",
            DisableReason::Default => "Default",
            DisableReason::Always => "Always",
            DisableReason::Never => "Never",
            DisableReason::User => "User",
        };
        *counts.entry(reason).or_default() += 1;
        writeln!(
            srdf,
            "    <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{reason}\" />",
            robot.link(p.a).name,
            robot.link(p.b).name
        )
        .unwrap();
    }
    srdf.push_str("</robot>\n");
    std::fs::write(out.join("pr2.srdf"), &srdf).expect("write srdf");
    writeln!(
        report,
        "\nCollision matrix: {} samples, {:?}, {} pairs left enabled.",
        acm.samples, counts, acm.enabled
    )
    .unwrap();
    std::fs::write(out.join("FIT.md"), &report).expect("write report");
    print!("{report}");
}

fn srdf_semantics() -> String {
    let arm = |s: &str| {
        [
            "shoulder_pan",
            "shoulder_lift",
            "upper_arm_roll",
            "elbow_flex",
            "forearm_roll",
            "wrist_flex",
            "wrist_roll",
        ]
        .iter()
        .map(|j| format!("{s}_{j}_joint"))
        .collect::<Vec<_>>()
    };
    let state = |name: &str, group: &str, joints: &[String], vals: &[f64]| {
        let mut s = format!("    <group_state name=\"{name}\" group=\"{group}\">\n");
        for (j, v) in joints.iter().zip(vals) {
            s.push_str(&format!("        <joint name=\"{j}\" value=\"{v}\" />\n"));
        }
        s.push_str("    </group_state>\n");
        s
    };
    let r = arm("r");
    let l = arm("l");
    let gripper = |s: &str| {
        let links = [
            "gripper_palm_link",
            "gripper_led_frame",
            "gripper_motor_accelerometer_link",
            "gripper_tool_frame",
            "gripper_l_finger_link",
            "gripper_l_finger_tip_link",
            "gripper_r_finger_link",
            "gripper_r_finger_tip_link",
            "gripper_l_finger_tip_frame",
        ];
        let mut g = format!(
            "    <group name=\"{}_gripper\">\n",
            if s == "r" { "right" } else { "left" }
        );
        for k in links {
            g.push_str(&format!("        <link name=\"{s}_{k}\" />\n"));
        }
        g.push_str("    </group>\n");
        g
    };
    let tuck_r = [
        -0.023593, 1.10728, -1.55669, -2.12441, -1.4175, -1.8417, 0.21436,
    ];
    let tuck_l = [
        0.06024, 1.24853, 1.78907, -1.68339, -1.73434, -0.0962141, -0.0864407,
    ];
    let side_r = [-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0];
    let side_l = [2.0, 1.1, 1.6, -1.9, 0.0, -0.5, 0.0];
    let home = [0.0, 0.0, 0.0, -0.15, 0.0, -0.1, 0.0];
    let both: Vec<String> = r.iter().chain(l.iter()).cloned().collect();
    let cat = |a: &[f64], b: &[f64]| a.iter().chain(b).copied().collect::<Vec<f64>>();
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" ?>\n");
    s.push_str("<!-- Generated by the pr2_model example (cargo run, release, example pr2_model): groups as in the reference PR2 SRDF,\n");
    s.push_str("     named states, and disabled collision pairs computed by our own collision-matrix tool. -->\n");
    s.push_str("<robot name=\"pr2\">\n");
    s.push_str("    <group name=\"base\">\n        <joint name=\"world_joint\" />\n    </group>\n");
    for (side, name) in [("l", "left"), ("r", "right")] {
        s.push_str(&format!(
            "    <group name=\"{name}_arm\">\n        <chain base_link=\"torso_lift_link\" tip_link=\"{side}_wrist_roll_link\" />\n    </group>\n"
        ));
        s.push_str(&format!(
            "    <group name=\"{name}_arm_and_torso\">\n        <chain base_link=\"base_link\" tip_link=\"{side}_wrist_roll_link\" />\n    </group>\n"
        ));
    }
    s.push_str("    <group name=\"arms\">\n        <group name=\"left_arm\" />\n        <group name=\"right_arm\" />\n    </group>\n");
    s.push_str("    <group name=\"head\">\n        <joint name=\"head_pan_joint\" />\n        <joint name=\"head_tilt_joint\" />\n    </group>\n");
    s.push_str(
        "    <group name=\"torso\">\n        <joint name=\"torso_lift_joint\" />\n    </group>\n",
    );
    s.push_str("    <group name=\"whole_body\">\n        <group name=\"base\" />\n        <group name=\"arms\" />\n        <group name=\"torso\" />\n    </group>\n");
    s.push_str(&gripper("r"));
    s.push_str(&gripper("l"));
    s.push_str(&state("tuck_right_arm", "right_arm", &r, &tuck_r));
    s.push_str(&state("tuck_left_arm", "left_arm", &l, &tuck_l));
    s.push_str(&state("tuck", "arms", &both, &cat(&tuck_r, &tuck_l)));
    s.push_str(&state("home", "arms", &both, &cat(&home, &home)));
    s.push_str(&state("right_arm_to_side", "right_arm", &r, &side_r));
    s.push_str(&state("left_arm_to_side", "left_arm", &l, &side_l));
    s.push_str(&state(
        "arms_to_side",
        "arms",
        &both,
        &cat(&side_r, &side_l),
    ));
    s.push_str("    <end_effector name=\"right_eef\" parent_link=\"r_wrist_roll_link\" group=\"right_gripper\" />\n");
    s.push_str("    <end_effector name=\"left_eef\" parent_link=\"l_wrist_roll_link\" group=\"left_gripper\" />\n");
    s.push_str("    <virtual_joint name=\"world_joint\" type=\"planar\" parent_frame=\"odom_combined\" child_link=\"base_footprint\" />\n");
    s.push_str("    <passive_joint name=\"world_joint\" />\n");
    s
}
