//! Mesh readers: STL (binary and ASCII), Wavefront OBJ and COLLADA (`.dae`, triangles and
//! polylists of its first geometries, without scene transforms), for URDF collision meshes.

use nalgebra::Point3;

use super::CollisionError;

/// The largest COLLADA input offset plus one: primitives interleave one index per offset,
/// and real files use a handful.
const MAX_DAE_INPUT_OFFSET: usize = 1024;

/// A triangle mesh: vertices and index triples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertices (m).
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Reads binary or ASCII STL bytes; duplicate vertices are merged exactly.
    ///
    /// # Examples
    /// ```
    /// let ascii = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    /// let m = pickplace::collision::TriMesh::from_stl(ascii).unwrap();
    /// assert_eq!((m.vertices.len(), m.triangles.len()), (3, 1));
    /// assert!(pickplace::collision::TriMesh::from_stl(b"garbage").is_err());
    /// ```
    pub fn from_stl(bytes: &[u8]) -> Result<TriMesh, CollisionError> {
        let mut tris: Vec<[[f64; 3]; 3]> = Vec::new();
        let binary = bytes.len() >= 84 && {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
            n.checked_mul(50).and_then(|x| x.checked_add(84)) == Some(bytes.len())
        };
        if binary {
            let n = (bytes.len() - 84) / 50;
            for i in 0..n {
                let base = 84 + i * 50 + 12;
                let mut t = [[0.0; 3]; 3];
                for (v, tv) in t.iter_mut().enumerate() {
                    for (c, tc) in tv.iter_mut().enumerate() {
                        let o = base + (v * 3 + c) * 4;
                        *tc = f32::from_le_bytes([
                            bytes[o],
                            bytes[o + 1],
                            bytes[o + 2],
                            bytes[o + 3],
                        ]) as f64;
                    }
                }
                tris.push(t);
            }
        } else {
            let text = std::str::from_utf8(bytes).map_err(|_| {
                CollisionError::MalformedMesh("not binary STL and not UTF-8 text".into())
            })?;
            if !text.trim_start().starts_with("solid") {
                return Err(CollisionError::MalformedMesh(
                    "neither binary nor ASCII STL".into(),
                ));
            }
            let mut cur: Vec<[f64; 3]> = Vec::new();
            for line in text.lines() {
                let mut it = line.split_whitespace();
                if it.next() == Some("vertex") {
                    let mut v = [0.0; 3];
                    for c in &mut v {
                        *c = it.next().and_then(|s| s.parse().ok()).ok_or_else(|| {
                            CollisionError::MalformedMesh(format!("bad vertex line `{line}`"))
                        })?;
                    }
                    cur.push(v);
                    if cur.len() == 3 {
                        tris.push([cur[0], cur[1], cur[2]]);
                        cur.clear();
                    }
                }
            }
        }
        if tris.is_empty() {
            return Err(CollisionError::MalformedMesh("no triangles".into()));
        }
        let mut mesh = TriMesh::default();
        let mut index: std::collections::HashMap<[u64; 3], u32> = std::collections::HashMap::new();
        for t in &tris {
            let mut tri = [0u32; 3];
            for (k, v) in t.iter().enumerate() {
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(CollisionError::MalformedMesh("non-finite vertex".into()));
                }
                let key = [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
                let id = *index.entry(key).or_insert_with(|| {
                    mesh.vertices.push(Point3::new(v[0], v[1], v[2]));
                    (mesh.vertices.len() - 1) as u32
                });
                tri[k] = id;
            }
            mesh.triangles.push(tri);
        }
        Ok(mesh)
    }

    /// Reads Wavefront OBJ text (`v` and `f` lines; faces fanned into triangles, negative
    /// indices relative, `v/vt/vn` forms accepted).
    ///
    /// # Examples
    /// ```
    /// let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    /// let m = pickplace::collision::TriMesh::from_obj(obj).unwrap();
    /// assert_eq!((m.vertices.len(), m.triangles.len()), (4, 4));
    /// assert!(pickplace::collision::TriMesh::from_obj(b"f 1 2 3\n").is_err());
    /// ```
    pub fn from_obj(bytes: &[u8]) -> Result<TriMesh, CollisionError> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| CollisionError::MalformedMesh("OBJ is not UTF-8 text".into()))?;
        let mut mesh = TriMesh::default();
        for (ln, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            match it.next() {
                Some("v") => {
                    let mut v = [0.0; 3];
                    for c in &mut v {
                        *c = it
                            .next()
                            .and_then(|s| s.parse::<f64>().ok())
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| {
                                CollisionError::MalformedMesh(format!(
                                    "OBJ line {}: bad vertex",
                                    ln + 1
                                ))
                            })?;
                    }
                    mesh.vertices.push(Point3::new(v[0], v[1], v[2]));
                }
                Some("f") => {
                    let n = mesh.vertices.len() as i64;
                    let idx: Result<Vec<u32>, CollisionError> = it
                        .map(|tok| {
                            let first = tok.split('/').next().unwrap_or("");
                            let i: i64 = first.parse().map_err(|_| {
                                CollisionError::MalformedMesh(format!(
                                    "OBJ line {}: bad face index `{tok}`",
                                    ln + 1
                                ))
                            })?;
                            let i = if i < 0 { n + i } else { i - 1 };
                            if i < 0 || i >= n {
                                return Err(CollisionError::MalformedMesh(format!(
                                    "OBJ line {}: face index {first} out of range",
                                    ln + 1
                                )));
                            }
                            Ok(i as u32)
                        })
                        .collect();
                    let idx = idx?;
                    if idx.len() < 3 {
                        return Err(CollisionError::MalformedMesh(format!(
                            "OBJ line {}: a face needs three vertices",
                            ln + 1
                        )));
                    }
                    for k in 1..idx.len() - 1 {
                        mesh.triangles.push([idx[0], idx[k], idx[k + 1]]);
                    }
                }
                _ => {}
            }
        }
        if mesh.triangles.is_empty() {
            return Err(CollisionError::MalformedMesh("OBJ has no faces".into()));
        }
        Ok(mesh)
    }

    /// Reads COLLADA (`.dae`) text: the `<triangles>`, `<polylist>` and `<polygons>` of every
    /// `<geometry>`, with positions from each primitive's `VERTEX` input, scaled by the
    /// asset's `<unit meter>`. Node transforms are not applied (collision meshes exported
    /// for URDFs keep their geometry in the link frame). Errors: XML that is not COLLADA,
    /// missing sources, non-finite positions, an input offset of 1024 or more, `<p>` or
    /// `<vcount>` entries that are not non-negative integers, counts past the index list,
    /// indices past the positions.
    pub fn from_dae(bytes: &[u8]) -> Result<TriMesh, CollisionError> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| CollisionError::MalformedMesh("COLLADA is not UTF-8 text".into()))?;
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| CollisionError::MalformedMesh(format!("COLLADA XML: {e}")))?;
        let bad = |m: &str| CollisionError::MalformedMesh(format!("COLLADA: {m}"));
        let unit = doc
            .descendants()
            .find(|n| n.has_tag_name("unit"))
            .and_then(|n| n.attribute("meter"))
            .and_then(|m| m.parse::<f64>().ok())
            .filter(|m| m.is_finite() && *m > 0.0)
            .unwrap_or(1.0);
        // `<p>` and `<vcount>`: non-negative integers.
        let ints = |n: roxmltree::Node| -> Result<Vec<usize>, CollisionError> {
            n.text()
                .unwrap_or("")
                .split_whitespace()
                .map(|s| {
                    s.parse::<usize>()
                        .map_err(|_| bad(&format!("`{s}` is not an index or count")))
                })
                .collect()
        };
        let floats = |n: roxmltree::Node| -> Result<Vec<f64>, CollisionError> {
            n.text()
                .unwrap_or("")
                .split_whitespace()
                .map(|s| {
                    s.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| bad("bad number"))
                })
                .collect()
        };
        let by_id = |id: &str| doc.descendants().find(|n| n.attribute("id") == Some(id));
        let mut mesh = TriMesh::default();
        for m in doc.descendants().filter(|n| n.has_tag_name("mesh")) {
            for prim in m.children().filter(|n| {
                n.has_tag_name("triangles")
                    || n.has_tag_name("polylist")
                    || n.has_tag_name("polygons")
            }) {
                let inputs: Vec<roxmltree::Node> = prim
                    .children()
                    .filter(|n| n.has_tag_name("input"))
                    .collect();
                // Each vertex of a primitive is a tuple of one index per input offset.
                let max_offset = inputs
                    .iter()
                    .filter_map(|i| i.attribute("offset")?.parse::<usize>().ok())
                    .max()
                    .unwrap_or(0);
                if max_offset >= MAX_DAE_INPUT_OFFSET {
                    return Err(bad(&format!(
                        "input offset {max_offset} (at most {} taken)",
                        MAX_DAE_INPUT_OFFSET - 1
                    )));
                }
                let stride = max_offset + 1;
                let Some(vin) = inputs
                    .iter()
                    .find(|i| i.attribute("semantic") == Some("VERTEX"))
                else {
                    continue;
                };
                let voff: usize = vin
                    .attribute("offset")
                    .and_then(|o| o.parse().ok())
                    .unwrap_or(0);
                let vid = vin
                    .attribute("source")
                    .unwrap_or("")
                    .trim_start_matches('#');
                let verts = by_id(vid).ok_or_else(|| bad("missing vertices"))?;
                let pos_src = verts
                    .children()
                    .find(|n| {
                        n.has_tag_name("input") && n.attribute("semantic") == Some("POSITION")
                    })
                    .and_then(|n| n.attribute("source"))
                    .map(|s| s.trim_start_matches('#'))
                    .ok_or_else(|| bad("missing positions"))?;
                let src = by_id(pos_src).ok_or_else(|| bad("missing position source"))?;
                let arr = src
                    .descendants()
                    .find(|n| n.has_tag_name("float_array"))
                    .ok_or_else(|| bad("missing float_array"))?;
                let xyz = floats(arr)?;
                let base = mesh.vertices.len() as u32;
                for c in xyz.chunks_exact(3) {
                    mesh.vertices
                        .push(Point3::new(c[0] * unit, c[1] * unit, c[2] * unit));
                }
                let nverts = (xyz.len() / 3) as u32;
                let polys: Vec<Vec<usize>> = if prim.has_tag_name("polygons") {
                    prim.children()
                        .filter(|n| n.has_tag_name("p"))
                        .map(ints)
                        .collect::<Result<_, CollisionError>>()?
                } else {
                    let p = prim
                        .children()
                        .find(|n| n.has_tag_name("p"))
                        .map(ints)
                        .transpose()?
                        .unwrap_or_default();
                    let counts: Vec<usize> =
                        match prim.children().find(|n| n.has_tag_name("vcount")) {
                            Some(vc) => ints(vc)?,
                            None => vec![3; p.len() / (3 * stride)],
                        };
                    let mut out = Vec::new();
                    let mut at = 0;
                    for c in counts {
                        let end = c
                            .checked_mul(stride)
                            .and_then(|n| n.checked_add(at))
                            .filter(|&end| end <= p.len())
                            .ok_or_else(|| bad("index list shorter than its counts"))?;
                        out.push(p[at..end].to_vec());
                        at = end;
                    }
                    out
                };
                for poly in polys {
                    let idx: Vec<u32> = poly
                        .chunks(stride)
                        .filter_map(|c| c.get(voff).copied())
                        .map(|i| u32::try_from(i).ok().filter(|&i| i < nverts))
                        .collect::<Option<_>>()
                        .ok_or_else(|| bad("vertex index out of range"))?;
                    for k in 1..idx.len().saturating_sub(1) {
                        mesh.triangles
                            .push([base + idx[0], base + idx[k], base + idx[k + 1]]);
                    }
                }
            }
        }
        if mesh.triangles.is_empty() {
            return Err(bad("no triangles"));
        }
        Ok(mesh)
    }

    /// Reads a mesh file by its extension (`.stl`, `.obj`, `.dae`; case ignored).
    pub fn from_file(path: &std::path::Path) -> Result<TriMesh, CollisionError> {
        let bytes = std::fs::read(path).map_err(|e| {
            CollisionError::MalformedMesh(format!("cannot read {}: {e}", path.display()))
        })?;
        if bytes.is_empty() {
            return Err(CollisionError::MalformedMesh(format!(
                "{} is empty",
                path.display()
            )));
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let r = match ext.as_str() {
            "stl" => TriMesh::from_stl(&bytes),
            "obj" => TriMesh::from_obj(&bytes),
            "dae" => TriMesh::from_dae(&bytes),
            other => Err(CollisionError::MalformedMesh(format!(
                "unsupported mesh format `.{other}` (STL, OBJ and COLLADA are read)"
            ))),
        };
        r.map_err(|e| match e {
            CollisionError::MalformedMesh(m) => {
                CollisionError::MalformedMesh(format!("{}: {m}", path.display()))
            }
            e => e,
        })
    }

    /// Points covering the surface: the vertices plus samples on every triangle such that
    /// no surface point is farther than about `spacing` from a sample.
    pub fn surface_samples(&self, spacing: f64) -> Vec<Point3<f64>> {
        let mut out = self.vertices.clone();
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
            let n = (longest / spacing).ceil() as usize;
            if n <= 1 {
                continue;
            }
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let corner = (i == 0 || i == n) && j == 0 || (i == 0 && j == n);
                    if corner {
                        continue;
                    }
                    let u = i as f64 / n as f64;
                    let v = j as f64 / n as f64;
                    out.push(a + (b - a) * u + (c - a) * v);
                }
            }
        }
        out
    }
}
