//! Property-based fuzzing of the file parsers: meshes (STL, OBJ, COLLADA), point clouds
//! (PLY, PCD), the convex-pieces text, the spheres JSON, and convex hulls and
//! decomposition of degenerate meshes. Every input gives `Ok` or a typed error, never a
//! panic, a hang or a huge allocation; every `Ok` has finite coordinates and indices in
//! range.

use std::sync::OnceLock;

use nalgebra::Point3;
use pickplace::collision::decompose::{DecomposeOptions, decompose};
use pickplace::collision::{CollisionError, PointCloud, RobotSpheres, TriMesh, convex_hull};
use pickplace::kinematics::Robot;
use pickplace::robots::{ConvexPieces, PR2_CONVEX, PR2_SPHERES, parse_convex};
use proptest::prelude::*;

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(cases)
    }
}

// ---------------------------------------------------------------------------------------
// Valid inputs to mutate.

/// A unit cube: 8 vertices, 12 outward triangles.
fn cube() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64])
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, t)
}

fn cube_ascii_stl() -> Vec<u8> {
    let (v, t) = cube();
    let mut s = String::from("solid cube\n");
    for tri in &t {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for &i in tri {
            s.push_str(&format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid cube\n");
    s.into_bytes()
}

fn binary_stl(tris: &[[[f32; 3]; 3]], count: u32) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&count.to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn cube_binary_stl() -> Vec<u8> {
    let (v, t) = cube();
    let tris: Vec<[[f32; 3]; 3]> = t
        .iter()
        .map(|tri| tri.map(|i| v[i].map(|c| c as f32)))
        .collect();
    binary_stl(&tris, tris.len() as u32)
}

fn cube_obj() -> Vec<u8> {
    let (v, t) = cube();
    let mut s = String::new();
    for p in &v {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for tri in &t {
        s.push_str(&format!("f {} {} {}\n", tri[0] + 1, tri[1] + 1, tri[2] + 1));
    }
    s.into_bytes()
}

/// A minimal COLLADA document: one mesh whose `<triangles>` (or `<polylist>`) has the given
/// inputs, `vcount` and `p` text.
fn dae(positions: &str, prim: &str, inputs: &str, vcount: Option<&str>, p: &str) -> String {
    let vc = vcount.map_or(String::new(), |c| format!("<vcount>{c}</vcount>"));
    format!(
        r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit meter="1"/></asset>
<library_geometries><geometry id="g"><mesh>
<source id="pos"><float_array id="pos-array" count="24">{positions}</float_array></source>
<vertices id="verts"><input semantic="POSITION" source="#pos"/></vertices>
<{prim} count="12">{inputs}{vc}<p>{p}</p></{prim}>
</mesh></geometry></library_geometries>
</COLLADA>
"##
    )
}

fn cube_dae() -> Vec<u8> {
    let (v, t) = cube();
    let pos: Vec<String> = v.iter().flatten().map(|c| c.to_string()).collect();
    let p: Vec<String> = t.iter().flatten().map(|i| i.to_string()).collect();
    dae(
        &pos.join(" "),
        "triangles",
        r##"<input semantic="VERTEX" source="#verts" offset="0"/>"##,
        None,
        &p.join(" "),
    )
    .into_bytes()
}

const PLY_HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty int label\nend_header\n";

fn ply_ascii() -> Vec<u8> {
    let mut s = PLY_HEADER.to_string();
    s.push_str("0 0 1 255 0 0 1\n1 0 1 0 255 0 2\n0 1 1 0 0 255 0\n0.5 0.5 0.5 9 9 9 3\n");
    s.into_bytes()
}

fn ply_binary(count: &str, points: &[[f32; 3]], big: bool) -> Vec<u8> {
    let fmt = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = format!(
        "ply\nformat {fmt} 1.0\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for p in points {
        for c in p {
            b.extend_from_slice(&if big {
                c.to_be_bytes()
            } else {
                c.to_le_bytes()
            });
        }
    }
    b
}

fn pcd_header(data: &str, fields: &str, size: &str, ty: &str, count: &str, n: &str) -> String {
    format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {ty}\nCOUNT {count}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    )
}

fn sample_cloud() -> PointCloud {
    PointCloud {
        points: vec![
            Point3::new(0.5, -0.25, 0.75),
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(-1.0, 2.0, 0.125),
        ],
        normals: None,
        colors: Some(vec![[200, 30, 30], [0, 0, 0], [1, 2, 3]]),
        labels: Some(vec![2, 0, 7]),
    }
}

/// LZF "compression" with literal runs only (each at most 32 bytes), a valid
/// `binary_compressed` body for [`PointCloud::from_pcd`].
fn lzf_literals(raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for chunk in raw.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}

/// A field-major (`binary_compressed`) PCD of x y z floats.
fn pcd_compressed(points: &[[f32; 3]], n: &str, size_word: Option<u32>) -> Vec<u8> {
    let mut raw = Vec::new();
    for k in 0..3 {
        for p in points {
            raw.extend_from_slice(&p[k].to_le_bytes());
        }
    }
    let packed = lzf_literals(&raw);
    let mut b = pcd_header("binary_compressed", "x y z", "4 4 4", "F F F", "1 1 1", n).into_bytes();
    b.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    b.extend_from_slice(&size_word.unwrap_or(raw.len() as u32).to_le_bytes());
    b.extend_from_slice(&packed);
    b
}

// ---------------------------------------------------------------------------------------
// Mutations and invariants.

/// One edit of a byte string: positions are fractions of its length.
#[derive(Debug, Clone)]
enum Edit {
    Truncate(f64),
    Flip(f64, u8),
    Insert(f64, u8),
    Delete(f64, usize),
    /// A token that parsers treat specially, spliced in.
    Splice(f64, &'static str),
}

const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "0",
    "-1",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "99999999999999999999999",
    " ",
    "\n",
    "\r\n",
    "/",
    "#",
    "<",
    ">",
    "\"",
    "&amp;",
    "\u{0}",
    "\u{feff}",
    "é",
];

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0.0..1.0f64;
    prop_oneof![
        at.clone().prop_map(Edit::Truncate),
        (at.clone(), any::<u8>()).prop_map(|(a, b)| Edit::Flip(a, b)),
        (at.clone(), any::<u8>()).prop_map(|(a, b)| Edit::Insert(a, b)),
        (at.clone(), 1..40usize).prop_map(|(a, n)| Edit::Delete(a, n)),
        (at, proptest::sample::select(TOKENS)).prop_map(|(a, t)| Edit::Splice(a, t)),
    ]
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..6)
}

fn apply(bytes: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let pos = |b: &Vec<u8>, f: f64| ((b.len() as f64) * f) as usize;
    for e in edits {
        match *e {
            Edit::Truncate(f) => {
                let p = pos(&b, f);
                b.truncate(p);
            }
            Edit::Flip(f, x) => {
                let p = pos(&b, f);
                if p < b.len() {
                    b[p] ^= x.max(1);
                }
            }
            Edit::Insert(f, x) => {
                let p = pos(&b, f);
                b.insert(p, x);
            }
            Edit::Delete(f, n) => {
                let p = pos(&b, f);
                let end = (p + n).min(b.len());
                b.drain(p..end);
            }
            Edit::Splice(f, t) => {
                let p = pos(&b, f);
                b.splice(p..p, t.bytes());
            }
        }
    }
    b
}

fn check_mesh(r: &Result<TriMesh, CollisionError>) {
    if let Ok(m) = r {
        assert!(!m.triangles.is_empty(), "Ok mesh without triangles");
        assert!(
            m.vertices
                .iter()
                .all(|p| p.coords.iter().all(|c| c.is_finite())),
            "Ok mesh with a non-finite vertex"
        );
        let n = m.vertices.len() as u32;
        assert!(
            m.triangles.iter().flatten().all(|&i| i < n),
            "Ok mesh with a triangle index out of range"
        );
    }
}

fn check_cloud(r: &Result<PointCloud, CollisionError>) {
    if let Ok(c) = r {
        let n = c.points.len();
        assert!(
            c.points
                .iter()
                .all(|p| p.coords.iter().all(|v| v.is_finite())),
            "Ok cloud with a non-finite point"
        );
        assert!(c.normals.as_ref().is_none_or(|v| v.len() == n));
        assert!(c.colors.as_ref().is_none_or(|v| v.len() == n));
        assert!(c.labels.as_ref().is_none_or(|v| v.len() == n));
    }
}

fn check_pieces(r: &Result<ConvexPieces, CollisionError>) {
    if let Ok(m) = r {
        for pieces in m.values() {
            for p in pieces.iter().flatten() {
                assert!(
                    p.coords.iter().all(|c| c.is_finite()),
                    "non-finite piece point"
                );
            }
        }
    }
}

fn robot() -> &'static Robot {
    static R: OnceLock<Robot> = OnceLock::new();
    R.get_or_init(Robot::pr2)
}

fn check_spheres<E>(r: &Result<RobotSpheres, E>) {
    if let Ok(s) = r {
        assert_eq!(s.links.len(), robot().links().len());
        for l in &s.links {
            assert_eq!(l.centres.len(), l.radii.len());
            assert!(l.radii.iter().all(|r| r.is_finite() && *r >= 0.0));
            assert!(l.centres.iter().all(|c| c.iter().all(|v| v.is_finite())));
        }
    }
}

/// A float that is often special: NaN, infinities, huge, tiny, or ordinary.
fn wild_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => any::<f64>(),
    ]
}

fn wild_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -2.0..2.0f32,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<f32>(),
    ]
}

// ---------------------------------------------------------------------------------------
// Meshes.

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn mesh_readers_take_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check_mesh(&TriMesh::from_stl(&bytes));
        check_mesh(&TriMesh::from_obj(&bytes));
        check_mesh(&TriMesh::from_dae(&bytes));
    }

    #[test]
    fn mesh_readers_take_arbitrary_text_with_keywords(
        words in proptest::collection::vec(
            prop_oneof![
                proptest::sample::select(&[
                    "solid", "vertex", "facet", "endloop", "v", "f", "vt", "vn", "\n", "1", "2", "3",
                    "-1", "0", "1/2/3", "-2//1", "nan", "inf", "1e400", "4294967297",
                ][..]).prop_map(str::to_owned),
                "[ -~]{0,6}",
            ],
            0..60,
        )
    ) {
        let text = words.join(" ");
        check_mesh(&TriMesh::from_stl(text.as_bytes()));
        check_mesh(&TriMesh::from_obj(text.as_bytes()));
    }

    #[test]
    fn ascii_stl_mutated(e in edits()) {
        check_mesh(&TriMesh::from_stl(&apply(&cube_ascii_stl(), &e)));
    }

    #[test]
    fn binary_stl_mutated(e in edits()) {
        check_mesh(&TriMesh::from_stl(&apply(&cube_binary_stl(), &e)));
    }

    /// Any header count with any number of triangles of any bits (NaN, infinities): binary
    /// only when the count matches the length, and never an allocation from the count.
    #[test]
    fn binary_stl_counts_and_coordinates(
        count in prop_oneof![any::<u32>(), 0..16u32, Just(u32::MAX), Just(4_000_000_000u32)],
        tris in proptest::collection::vec(
            proptest::array::uniform3(proptest::array::uniform3(wild_f32())), 0..8),
    ) {
        let b = binary_stl(&tris, count);
        let r = TriMesh::from_stl(&b);
        check_mesh(&r);
        let finite = tris.iter().flatten().flatten().all(|c| c.is_finite());
        if count as usize == tris.len() && !tris.is_empty() {
            prop_assert_eq!(r.is_ok(), finite);
        } else {
            // A zero header: not text, not a binary file of this length.
            prop_assert!(r.is_err());
        }
    }

    /// A cube in ASCII STL with one coordinate replaced by a non-finite number is an error.
    #[test]
    fn ascii_stl_non_finite_coordinate(
        k in 0..(12usize * 9),
        tok in proptest::sample::select(&["nan", "NaN", "inf", "-inf", "infinity", "1e400", "-1e999"][..]),
    ) {
        let text = String::from_utf8(cube_ascii_stl()).unwrap();
        let mut seen = 0;
        let mut out = String::new();
        for line in text.lines() {
            if let Some(rest) = line.strip_prefix("vertex ") {
                let mut cs: Vec<String> = rest.split(' ').map(str::to_owned).collect();
                for c in cs.iter_mut() {
                    if seen == k {
                        *c = tok.to_string();
                    }
                    seen += 1;
                }
                out.push_str(&format!("vertex {}\n", cs.join(" ")));
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        prop_assert!(TriMesh::from_stl(out.as_bytes()).is_err());
    }

    #[test]
    fn obj_mutated(e in edits()) {
        check_mesh(&TriMesh::from_obj(&apply(&cube_obj(), &e)));
    }

    /// Faces with any indices (zero, negative, past the end, beyond i64): Ok exactly when
    /// every index names a vertex.
    #[test]
    fn obj_face_indices(
        nv in 0..6usize,
        faces in proptest::collection::vec(
            proptest::collection::vec(
                prop_oneof![-8..8i64, Just(i64::MIN), Just(i64::MAX), any::<i64>()], 3..6),
            1..4),
        slashes in any::<bool>(),
    ) {
        let mut s = String::new();
        for i in 0..nv {
            s.push_str(&format!("v {i} {} 0.5\n", i * i));
        }
        for f in &faces {
            let toks: Vec<String> = f
                .iter()
                .map(|i| if slashes { format!("{i}/1/{i}") } else { i.to_string() })
                .collect();
            s.push_str(&format!("f {}\n", toks.join(" ")));
        }
        let r = TriMesh::from_obj(s.as_bytes());
        check_mesh(&r);
        let n = nv as i64;
        let valid = faces
            .iter()
            .flatten()
            .all(|&i| (1..=n).contains(&i) || (i < 0 && i >= -n));
        prop_assert_eq!(r.is_ok(), valid, "{}", s);
        if let Ok(m) = r {
            let fanned: usize = faces.iter().map(|f| f.len() - 2).sum();
            prop_assert_eq!(m.triangles.len(), fanned);
        }
    }

    #[test]
    fn obj_non_finite_vertex(
        k in 0..24usize,
        tok in proptest::sample::select(&["nan", "inf", "-inf", "1e400", "x"][..]),
    ) {
        let text = String::from_utf8(cube_obj()).unwrap();
        let mut seen = 0;
        let mut out = String::new();
        for line in text.lines() {
            let mut toks: Vec<String> = line.split(' ').map(str::to_owned).collect();
            if toks[0] == "v" {
                for t in toks.iter_mut().skip(1) {
                    if seen == k {
                        *t = tok.to_string();
                    }
                    seen += 1;
                }
            }
            out.push_str(&toks.join(" "));
            out.push('\n');
        }
        prop_assert!(TriMesh::from_obj(out.as_bytes()).is_err());
    }

    #[test]
    fn dae_mutated(e in edits()) {
        check_mesh(&TriMesh::from_dae(&apply(&cube_dae(), &e)));
    }

    /// COLLADA primitives with any input offsets, vcounts and indices.
    #[test]
    fn dae_offsets_counts_and_indices(
        polylist in any::<bool>(),
        offsets in proptest::collection::vec(
            prop_oneof![
                (0..4u64).prop_map(|o| o.to_string()),
                Just("18446744073709551615".to_owned()),
                Just("9223372036854775807".to_owned()),
                Just("4294967295".to_owned()),
                Just("-1".to_owned()),
                Just("x".to_owned()),
            ],
            1..3),
        vcount in proptest::collection::vec(
            prop_oneof![
                (0..6u32).prop_map(|c| c.to_string()),
                Just("1e300".to_owned()),
                Just("-3".to_owned()),
                Just("4294967296".to_owned()),
            ],
            0..6),
        p in proptest::collection::vec(
            prop_oneof![
                (0..10u32).prop_map(|i| i.to_string()),
                Just("-1".to_owned()),
                Just("1.5".to_owned()),
                Just("1e300".to_owned()),
                Just("nan".to_owned()),
                Just("4294967295".to_owned()),
            ],
            0..30),
        positions in proptest::collection::vec(wild_f64(), 0..30),
    ) {
        let inputs: String = offsets
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let sem = if k == 0 { "VERTEX" } else { "NORMAL" };
                format!(r##"<input semantic="{sem}" source="#verts" offset="{o}"/>"##)
            })
            .collect();
        let pos: Vec<String> = positions.iter().map(|c| c.to_string()).collect();
        let vc = vcount.join(" ");
        let doc = dae(
            &pos.join(" "),
            if polylist { "polylist" } else { "triangles" },
            &inputs,
            polylist.then_some(vc.as_str()),
            &p.join(" "),
        );
        check_mesh(&TriMesh::from_dae(doc.as_bytes()));
    }
}

/// `count` in the header far beyond the file: a typed error, at once.
#[test]
fn binary_stl_with_four_billion_triangles_in_a_short_file() {
    let (v, t) = cube();
    let tris: Vec<[[f32; 3]; 3]> = t
        .iter()
        .map(|tri| tri.map(|i| v[i].map(|c| c as f32)))
        .collect();
    for count in [4_000_000_000u32, u32::MAX, 13, 11] {
        let b = binary_stl(&tris, count);
        let r = TriMesh::from_stl(&b);
        assert!(matches!(r, Err(CollisionError::MalformedMesh(_))), "{r:?}");
    }
    assert_eq!(
        TriMesh::from_stl(&cube_binary_stl())
            .unwrap()
            .triangles
            .len(),
        12
    );
}

#[test]
fn valid_meshes_parse() {
    for m in [
        TriMesh::from_stl(&cube_ascii_stl()),
        TriMesh::from_stl(&cube_binary_stl()),
        TriMesh::from_obj(&cube_obj()),
        TriMesh::from_dae(&cube_dae()),
    ] {
        let m = m.unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12));
    }
}

// ---------------------------------------------------------------------------------------
// Point clouds.

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn cloud_readers_take_arbitrary_bytes(
        prefix in proptest::sample::select(&["", "ply\n", "ply\nformat ascii 1.0\n", "VERSION 0.7\n", "FIELDS x y z\n"][..]),
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
        end in proptest::sample::select(&["", "end_header\n", "DATA ascii\n", "DATA binary\n", "DATA binary_compressed\n"][..]),
    ) {
        let mut b = prefix.as_bytes().to_vec();
        b.extend_from_slice(&bytes);
        let mut with_end = b.clone();
        with_end.splice(with_end.len() / 2..with_end.len() / 2, end.bytes());
        for b in [&b, &with_end] {
            check_cloud(&PointCloud::from_ply(b));
            check_cloud(&PointCloud::from_pcd(b));
        }
    }

    #[test]
    fn ply_ascii_mutated(e in edits()) {
        check_cloud(&PointCloud::from_ply(&apply(&ply_ascii(), &e)));
    }

    #[test]
    fn ply_binary_mutated(e in edits(), big in any::<bool>()) {
        let pts = [[0.0, 0.5, 1.0], [1.0, 2.0, 3.0], [-1.0, 0.25, 0.0]];
        check_cloud(&PointCloud::from_ply(&apply(&ply_binary("3", &pts, big), &e)));
    }

    /// Vertex counts at or past the data (up to usize::MAX and beyond): Ok exactly when the
    /// data holds that many finite points.
    #[test]
    fn ply_counts_and_coordinates(
        count in prop_oneof![
            (0..8u64).prop_map(|n| n.to_string()),
            Just(u32::MAX.to_string()),
            Just(usize::MAX.to_string()),
            Just(format!("{}0", usize::MAX)),
            Just((usize::MAX / 12 + 1).to_string()),
            Just("-1".to_owned()),
        ],
        pts in proptest::collection::vec(proptest::array::uniform3(wild_f32()), 0..6),
        big in any::<bool>(),
        ascii in any::<bool>(),
    ) {
        let b = if ascii {
            let mut s = format!("ply\nformat ascii 1.0\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
            for p in &pts {
                s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
            }
            s.into_bytes()
        } else {
            ply_binary(&count, &pts, big)
        };
        let r = PointCloud::from_ply(&b);
        check_cloud(&r);
        if let Ok(n) = count.parse::<usize>() {
            let enough = n <= pts.len();
            let finite = pts[..n.min(pts.len())].iter().flatten().all(|c| c.is_finite());
            prop_assert_eq!(r.is_ok(), enough && finite, "{:?}", r);
            if let Ok(c) = r {
                prop_assert_eq!(c.points.len(), n);
            }
        } else {
            prop_assert!(r.is_err());
        }
    }

    #[test]
    fn pcd_ascii_and_binary_mutated(e in edits(), binary in any::<bool>()) {
        let mut b = Vec::new();
        sample_cloud().write_pcd(&mut b, binary).unwrap();
        check_cloud(&PointCloud::from_pcd(&apply(&b, &e)));
    }

    #[test]
    fn pcd_compressed_mutated(e in edits()) {
        let pts = [[0.0, 0.5, 1.0], [1.0, 2.0, 3.0], [-1.0, 0.25, 0.0]];
        check_cloud(&PointCloud::from_pcd(&apply(&pcd_compressed(&pts, "3", None), &e)));
    }

    /// Any SIZE, TYPE, COUNT and point count in a header over a body of any length.
    #[test]
    fn pcd_headers_over_short_bodies(
        data in proptest::sample::select(&["ascii", "binary", "binary_compressed"][..]),
        sizes in proptest::collection::vec(prop_oneof![
            6 => Just("4"),
            1 => proptest::sample::select(&["0", "1", "2", "8", "3", "18446744073709551615"][..]),
        ], 3),
        types in proptest::collection::vec(prop_oneof![
            6 => Just("F"),
            1 => proptest::sample::select(&["U", "I", "X"][..]),
        ], 3),
        counts in proptest::collection::vec(prop_oneof![
            4 => Just("1"),
            1 => proptest::sample::select(&["0", "2", "4611686018427387904", "18446744073709551615"][..]),
        ], 3),
        n in prop_oneof![
            4 => proptest::sample::select(&["0", "1", "2", "3"][..]),
            1 => proptest::sample::select(&["100000000", "100000001", "4294967296", "18446744073709551615"][..]),
        ],
        body in proptest::collection::vec(any::<u8>(), 0..120),
        text_body in proptest::collection::vec(
            proptest::sample::select(&["0", "1.5", "-2", "nan", "inf", "1e400", "\n", "x"][..]), 0..40),
    ) {
        let mut b = pcd_header(data, "x y z", &sizes.join(" "), &types.join(" "), &counts.join(" "), n)
            .into_bytes();
        if data == "ascii" {
            b.extend_from_slice(text_body.join(" ").as_bytes());
        } else {
            b.extend_from_slice(&body);
        }
        check_cloud(&PointCloud::from_pcd(&b));
    }

    /// WIDTH times HEIGHT without POINTS, any values.
    #[test]
    fn pcd_width_times_height(
        w in prop_oneof![0..4u64, Just(u64::MAX), Just(1u64 << 32), Just(1u64 << 40)],
        h in prop_oneof![0..4u64, Just(u64::MAX), Just(1u64 << 32), Just(1u64 << 40)],
    ) {
        let b = format!("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH {w}\nHEIGHT {h}\nDATA ascii\n1 2 3\n4 5 6\n7 8 9\n");
        let r = PointCloud::from_pcd(b.as_bytes());
        check_cloud(&r);
        let n = w.checked_mul(h);
        prop_assert_eq!(r.is_ok(), n.is_some_and(|n| n <= 3), "{}x{}: {:?}", w, h, r);
    }

    /// NaN and infinite points are left out, the rest kept in order.
    #[test]
    fn pcd_non_finite_points_are_dropped(
        pts in proptest::collection::vec(proptest::array::uniform3(wild_f32()), 0..8),
        binary in any::<bool>(),
        compressed in any::<bool>(),
    ) {
        let b = if compressed {
            pcd_compressed(&pts, &pts.len().to_string(), None)
        } else {
            let n = pts.len().to_string();
            let mut b = pcd_header(if binary { "binary" } else { "ascii" }, "x y z", "4 4 4", "F F F", "1 1 1", &n)
                .into_bytes();
            for p in &pts {
                if binary {
                    for c in p {
                        b.extend_from_slice(&c.to_le_bytes());
                    }
                } else {
                    b.extend_from_slice(format!("{} {} {}\n", p[0], p[1], p[2]).as_bytes());
                }
            }
            b
        };
        let c = PointCloud::from_pcd(&b).unwrap();
        let want: Vec<Point3<f64>> = pts
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .map(|p| {
                // ASCII values are read as written, binary ones as stored.
                let v = |c: f32| if binary || compressed { c as f64 } else { c.to_string().parse().unwrap() };
                Point3::new(v(p[0]), v(p[1]), v(p[2]))
            })
            .collect();
        prop_assert_eq!(c.points, want);
    }

    /// A compressed body whose size word does not match the header's points.
    #[test]
    fn pcd_compressed_size_words(size_word in any::<u32>(), n in 0..5usize) {
        let pts = [[0.0, 0.5, 1.0], [1.0, 2.0, 3.0], [-1.0, 0.25, 0.0]];
        let r = PointCloud::from_pcd(&pcd_compressed(&pts, &n.to_string(), Some(size_word)));
        check_cloud(&r);
        if size_word != 36 || n != 3 {
            prop_assert!(r.is_err());
        }
    }
}

#[test]
fn valid_clouds_parse() {
    assert_eq!(PointCloud::from_ply(&ply_ascii()).unwrap().points.len(), 4);
    let pts = [[0.0, 0.5, 1.0], [1.0, 2.0, 3.0]];
    for big in [false, true] {
        let c = PointCloud::from_ply(&ply_binary("2", &pts, big)).unwrap();
        assert_eq!(c.points[1], Point3::new(1.0, 2.0, 3.0));
    }
    let c = PointCloud::from_pcd(&pcd_compressed(&pts, "2", None)).unwrap();
    assert_eq!(c.points[1], Point3::new(1.0, 2.0, 3.0));
}

// ---------------------------------------------------------------------------------------
// Convex pieces and spheres.

/// A JSON value in a sphere row: mostly a number, sometimes negative, huge, out of range
/// or not a number.
fn sphere_value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (-2.0..2.0f64).prop_map(|v| v.to_string()),
        1 => Just("-0.1".to_owned()),
        1 => Just("1e308".to_owned()),
        1 => Just("1e400".to_owned()),
        1 => Just("null".to_owned()),
        1 => Just("\"x\"".to_owned()),
    ]
}

/// The first whole pieces of [`PR2_CONVEX`], about 300 lines.
fn convex_prefix() -> String {
    let lines: Vec<&str> = PR2_CONVEX.lines().collect();
    let end = (300..lines.len())
        .find(|&i| lines[i].starts_with("piece") || lines[i].starts_with("mesh"))
        .unwrap_or(lines.len());
    lines[..end].join("\n") + "\n"
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn convex_pieces_take_arbitrary_text(text in "(mesh|piece|[ -~\n]){0,200}") {
        check_pieces(&parse_convex(&text));
    }

    #[test]
    fn convex_pieces_mutated(e in edits()) {
        let b = apply(convex_prefix().as_bytes(), &e);
        check_pieces(&parse_convex(&String::from_utf8_lossy(&b)));
    }

    /// Piece counts of any size, any coordinates: Ok exactly when every point is three
    /// finite numbers and there are as many as the count says.
    #[test]
    fn convex_piece_counts(
        count in prop_oneof![
            (0..6u64).prop_map(|n| n.to_string()),
            Just(usize::MAX.to_string()),
            Just((1u64 << 40).to_string()),
            Just("-1".to_owned()),
        ],
        pts in proptest::collection::vec(proptest::array::uniform3(wild_f64()), 0..6),
    ) {
        let mut s = format!("mesh a.stl\npiece {count}\n");
        for p in &pts {
            s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
        }
        let r = parse_convex(&s);
        check_pieces(&r);
        let finite = pts.iter().flatten().all(|c| c.is_finite());
        let ok = count.parse::<usize>().is_ok_and(|n| n == pts.len()) && finite;
        prop_assert_eq!(r.is_ok(), ok, "{}", s);
    }

    #[test]
    fn spheres_take_arbitrary_text(text in "[ -~\n]{0,200}") {
        check_spheres(&RobotSpheres::from_json(robot(), &text));
    }

    #[test]
    fn spheres_mutated(e in edits()) {
        let b = apply(PR2_SPHERES.as_bytes(), &e);
        check_spheres(&RobotSpheres::from_json(robot(), &String::from_utf8_lossy(&b)));
    }

    /// Sphere rows of any length and value, under known and unknown link names.
    #[test]
    fn spheres_rows(
        rows in proptest::collection::vec(
            prop_oneof![
                4 => proptest::collection::vec(sphere_value(), 4),
                1 => proptest::collection::vec(sphere_value(), 0..6),
            ],
            0..4),
        link in proptest::sample::select(&["base_link", "r_forearm_link", "no_such_link", ""][..]),
    ) {
        let rows: Vec<String> = rows.iter().map(|r| format!("[{}]", r.join(","))).collect();
        let text = format!(r#"{{"links": {{"{link}": [{}]}}}}"#, rows.join(","));
        check_spheres(&RobotSpheres::from_json(robot(), &text));
    }
}

#[test]
fn embedded_pieces_and_spheres_parse() {
    let p = parse_convex(&convex_prefix()).unwrap();
    assert!(!p.is_empty());
    check_spheres(&RobotSpheres::from_json(robot(), PR2_SPHERES));
    assert!(RobotSpheres::from_json(robot(), PR2_SPHERES).is_ok());
}

// ---------------------------------------------------------------------------------------
// Hulls and decomposition of degenerate meshes.

#[derive(Debug, Clone, Copy)]
enum Degenerate {
    Equal,
    Collinear,
    Coplanar,
    WithNan,
    WithInf,
}

fn degenerate_points(kind: Degenerate, seeds: &[[f64; 3]], n: usize) -> Vec<Point3<f64>> {
    let o = nalgebra::Vector3::from(seeds[0]);
    let u = nalgebra::Vector3::from(seeds[1]);
    let w = nalgebra::Vector3::from(seeds[2]);
    (0..n)
        .map(|i| {
            let s = seeds[3 + i % (seeds.len() - 3)];
            let p = match kind {
                Degenerate::Equal => o,
                Degenerate::Collinear => o + u * s[0],
                Degenerate::Coplanar => o + u * s[0] + w * s[1],
                Degenerate::WithNan | Degenerate::WithInf => {
                    o + u * s[0] + w * s[1] + u.cross(&w) * s[2]
                }
            };
            Point3::from(p)
        })
        .chain(match kind {
            Degenerate::WithNan => Some(Point3::new(f64::NAN, 0.0, 0.0)),
            Degenerate::WithInf => Some(Point3::new(0.0, f64::INFINITY, 0.0)),
            _ => None,
        })
        .collect()
}

fn degenerate() -> impl Strategy<Value = Degenerate> {
    proptest::sample::select(
        &[
            Degenerate::Equal,
            Degenerate::Collinear,
            Degenerate::Coplanar,
            Degenerate::WithNan,
            Degenerate::WithInf,
        ][..],
    )
}

fn seeds() -> impl Strategy<Value = Vec<[f64; 3]>> {
    proptest::collection::vec(proptest::array::uniform3(-0.1..0.1f64), 4..12)
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn hull_of_degenerate_points_is_none(kind in degenerate(), seeds in seeds(), n in 0..40usize) {
        let pts = degenerate_points(kind, &seeds, n);
        let h = convex_hull(&pts);
        prop_assert!(h.is_none(), "{:?}: {:?}", kind, h);
    }

    #[test]
    fn hull_of_any_points_is_sound(
        pts in proptest::collection::vec(proptest::array::uniform3(wild_f64()), 0..30),
    ) {
        let pts: Vec<Point3<f64>> = pts.iter().map(|p| Point3::from(*p)).collect();
        if let Some((v, f)) = convex_hull(&pts) {
            prop_assert!(v.iter().all(|p| p.coords.iter().all(|c| c.is_finite())));
            prop_assert!(f.iter().flatten().all(|&i| (i as usize) < v.len()));
            prop_assert!(f.len() >= 4);
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Meshes on degenerate vertices (flat, a line, a point, NaN) are typed errors.
    #[test]
    fn decompose_degenerate_meshes(
        kind in degenerate(),
        seeds in seeds(),
        tris in proptest::collection::vec(proptest::array::uniform3(0..12u32), 1..10),
    ) {
        let vertices = degenerate_points(kind, &seeds, 12);
        let mut triangles = tris.clone();
        if matches!(kind, Degenerate::WithNan | Degenerate::WithInf) {
            triangles.push([12, 0, 1]);
        }
        let mesh = TriMesh { vertices, triangles };
        let r = decompose(&mesh, &DecomposeOptions::default());
        prop_assert!(
            matches!(r, Err(CollisionError::DegenerateMesh(_) | CollisionError::MalformedMesh(_))),
            "{kind:?}: {r:?}"
        );
    }

    /// Small meshes of any triangles over any vertices, out-of-range indices included.
    #[test]
    fn decompose_small_meshes(
        verts in proptest::collection::vec(proptest::array::uniform3(-0.05..0.05f64), 0..8),
        tris in proptest::collection::vec(proptest::array::uniform3(0..9u32), 0..8),
    ) {
        let mesh = TriMesh {
            vertices: verts.iter().map(|p| Point3::from(*p)).collect(),
            triangles: tris,
        };
        if let Ok(d) = decompose(&mesh, &DecomposeOptions::default()) {
            prop_assert!(!d.pieces.is_empty());
            for p in d.pieces.iter().flatten() {
                prop_assert!(p.coords.iter().all(|c| c.is_finite()));
            }
            prop_assert!(d.max_deviation.is_finite());
        }
    }
}

// ---------------------------------------------------------------------------------------
// Regression inputs: each of these panicked, aborted or gave a wrong `Ok` in a reader
// without the check it tests.

/// Input offsets of 1024 and more are errors: `usize::MAX` plus one would wrap the tuple
/// stride to zero.
#[test]
fn dae_input_offset_of_usize_max_is_an_error() {
    let (v, t) = cube();
    let pos: Vec<String> = v.iter().flatten().map(|c| c.to_string()).collect();
    let p: Vec<String> = t.iter().flatten().map(|i| i.to_string()).collect();
    for (offset, prim, vcount) in [
        ("18446744073709551615", "triangles", None),
        ("18446744073709551615", "polylist", Some("3 3")),
        ("1024", "triangles", None),
    ] {
        let inputs = format!(r##"<input semantic="VERTEX" source="#verts" offset="{offset}"/>"##);
        let doc = dae(&pos.join(" "), prim, &inputs, vcount, &p.join(" "));
        let r = TriMesh::from_dae(doc.as_bytes());
        assert!(
            matches!(&r, Err(CollisionError::MalformedMesh(m)) if m.contains("offset")),
            "{r:?}"
        );
    }
}

/// A vcount whose product with the stride overflows, and indices that are not
/// non-negative integers, are errors.
#[test]
fn dae_counts_and_indices_that_are_not_indices_are_errors() {
    let (v, _) = cube();
    let pos: Vec<String> = v.iter().flatten().map(|c| c.to_string()).collect();
    let two = r##"<input semantic="VERTEX" source="#verts" offset="0"/><input semantic="NORMAL" source="#verts" offset="1"/>"##;
    for (vcount, p) in [
        (Some("18446744073709551615"), "0 0 1 1 2 2"),
        (Some("1e300"), "0 0 1 1 2 2"),
        (None, "0 0 1 1.5 2 2"),
        (None, "0 0 -1 1 2 2"),
    ] {
        let prim = if vcount.is_some() {
            "polylist"
        } else {
            "triangles"
        };
        let r = TriMesh::from_dae(dae(&pos.join(" "), prim, two, vcount, p).as_bytes());
        assert!(
            matches!(r, Err(CollisionError::MalformedMesh(_))),
            "{vcount:?} {p}: {r:?}"
        );
    }
    let ok = TriMesh::from_dae(
        dae(&pos.join(" "), "polylist", two, Some("3"), "0 0 1 1 2 2").as_bytes(),
    );
    assert_eq!(ok.unwrap().triangles, vec![[0, 1, 2]]);
}

/// COUNT 0 (an ascii row would be indexed past its values) and a COUNT whose bytes
/// overflow a row (the binary stride would wrap) are errors.
#[test]
fn pcd_zero_and_overflowing_counts_are_errors() {
    let zero = pcd_header("ascii", "x y z", "4 4 4", "F F F", "1 0 0", "1") + "1\n";
    let r = PointCloud::from_pcd(zero.as_bytes());
    assert!(
        matches!(&r, Err(CollisionError::MalformedCloud(m)) if m.contains("COUNT 0")),
        "{r:?}"
    );
    let mut wrap = pcd_header(
        "binary",
        "x y z",
        "4 4 4",
        "F F F",
        "1 1 4611686018427387904",
        "1",
    )
    .into_bytes();
    wrap.extend_from_slice(&[0u8; 8]);
    let r = PointCloud::from_pcd(&wrap);
    assert!(
        matches!(&r, Err(CollisionError::MalformedCloud(m)) if m.contains("overflows")),
        "{r:?}"
    );
}

/// WIDTH times HEIGHT past `usize` is an error, not a wrapped point count (here zero).
#[test]
fn pcd_width_times_height_overflow_is_an_error() {
    let b = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4294967296\nHEIGHT 4294967296\nDATA ascii\n1 2 3\n";
    let r = PointCloud::from_pcd(b.as_bytes());
    assert!(
        matches!(&r, Err(CollisionError::MalformedCloud(m)) if m.contains("overflows")),
        "{r:?}"
    );
}

/// A compressed body's size word is checked against what its bytes can unpack to before
/// anything is allocated for it (here 1.2 GB from a 50-byte file).
#[test]
fn pcd_compressed_size_beyond_its_data_is_an_error() {
    let mut b = pcd_header(
        "binary_compressed",
        "x y z",
        "4 4 4",
        "F F F",
        "1 1 1",
        "100000000",
    )
    .into_bytes();
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&1_200_000_000u32.to_le_bytes());
    b.extend_from_slice(&[0, 7]);
    let r = PointCloud::from_pcd(&b);
    assert!(
        matches!(&r, Err(CollisionError::MalformedCloud(m)) if m.contains("cannot unpack")),
        "{r:?}"
    );
}

/// A PLY vertex count far past its body is an error (and reserves nothing for it).
#[test]
fn ply_vertex_count_past_the_body_is_an_error() {
    for count in ["4294967295", "100000000000"] {
        let s = format!(
            "ply\nformat ascii 1.0\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n"
        );
        let r = PointCloud::from_ply(s.as_bytes());
        assert!(matches!(r, Err(CollisionError::MalformedCloud(_))), "{r:?}");
        let r = PointCloud::from_ply(&ply_binary(count, &[[1.0, 2.0, 3.0]], false));
        assert!(matches!(r, Err(CollisionError::MalformedCloud(_))), "{r:?}");
    }
}

/// Piece counts past the text are errors, whatever their size: the count does not size an
/// allocation (`usize::MAX` points would overflow its capacity, 2^40 would take 26 TB).
#[test]
fn convex_piece_counts_past_the_text_are_errors() {
    for count in ["18446744073709551615", "1099511627776"] {
        let r = parse_convex(&format!("mesh a.stl\npiece {count}\n0 0 0\n1 0 0\n"));
        assert!(
            matches!(&r, Err(CollisionError::MalformedMesh(m)) if m.contains("truncated")),
            "{r:?}"
        );
    }
}

/// A point line is exactly three finite numbers.
#[test]
fn convex_points_must_be_three_finite_numbers() {
    for line in [
        "nan 0 0",
        "0 inf 0",
        "0 0 1e400",
        "0 x 0 0",
        "0 0",
        "0 0 0 0",
    ] {
        let r = parse_convex(&format!("mesh a.stl\npiece 1\n{line}\n"));
        assert!(
            matches!(&r, Err(CollisionError::MalformedMesh(m)) if m.contains("line 3")),
            "{line}: {r:?}"
        );
    }
    assert_eq!(
        parse_convex("mesh a.stl\npiece 1\n0 1 2\n").unwrap()["a.stl"].len(),
        1
    );
}

/// A negative radius is an error; zero is a sphere.
#[test]
fn spheres_with_a_negative_radius_are_an_error() {
    let r = RobotSpheres::from_json(
        robot(),
        r#"{"links": {"base_link": [[0, 0, 0, 0.1], [0, 0, 0, -0.1]]}}"#,
    );
    assert!(
        matches!(&r, Err(pickplace::kinematics::KinematicsError::MalformedUrdf(m)) if m.contains("radius")),
        "{r:?}"
    );
    assert!(
        RobotSpheres::from_json(robot(), r#"{"links": {"base_link": [[0, 0, 0, 0]]}}"#).is_ok()
    );
}
