//! Minimal STL reader (binary and ASCII), used by the model-fitting tool and the tests that
//! check our primitives against the reference meshes.

use nalgebra::Point3;

use super::CollisionError;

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
