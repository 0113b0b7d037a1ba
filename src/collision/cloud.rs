//! Point clouds: PLY reading and writing, and a uniform grid for sphere queries.

use std::io::Write;

use nalgebra::{Point3, Vector3};

use super::CollisionError;

/// A point cloud with optional per-point normals, colours and integer labels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// Points (m).
    pub points: Vec<Point3<f64>>,
    /// Unit normals, when known.
    pub normals: Option<Vec<Vector3<f64>>>,
    /// RGB colours, when known.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Integer labels (0 = table/background), when known.
    pub labels: Option<Vec<u32>>,
}

#[derive(Clone, Copy, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
    fn read(self, b: &[u8], big: bool) -> f64 {
        macro_rules! rd {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 => b[0] as f64,
            Ty::I16 => rd!(i16, 2),
            Ty::U16 => rd!(u16, 2),
            Ty::I32 => rd!(i32, 4),
            Ty::U32 => rd!(u32, 4),
            Ty::F32 => rd!(f32, 4),
            Ty::F64 => rd!(f64, 8),
        }
    }
}

fn err(m: impl Into<String>) -> CollisionError {
    CollisionError::MalformedCloud(m.into())
}

/// The positions of three named fields (as `find` looks them up), when all three exist.
pub(crate) fn fields3(
    find: impl Fn(&str) -> Option<usize>,
    names: [&str; 3],
) -> Option<[usize; 3]> {
    Some([find(names[0])?, find(names[1])?, find(names[2])?])
}

impl PointCloud {
    /// Reads a PLY file (ASCII, binary little or big endian) with a `vertex` element having
    /// `x y z` and optionally `nx ny nz`, `red green blue`, `label`. Other elements after
    /// the vertices are ignored; non-finite coordinates are an error.
    ///
    /// # Examples
    /// ```
    /// let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty int label\nend_header\n0 0 1 3\n1 0 1 0\n";
    /// let c = pickplace::collision::PointCloud::from_ply(ply).unwrap();
    /// assert_eq!(c.points.len(), 2);
    /// assert_eq!(c.labels.unwrap(), vec![3, 0]);
    /// assert!(pickplace::collision::PointCloud::from_ply(b"ply\nformat ascii 1.0\n").is_err());
    /// ```
    pub fn from_ply(bytes: &[u8]) -> Result<PointCloud, CollisionError> {
        let end = b"end_header";
        let pos = bytes
            .windows(end.len())
            .position(|w| w == end)
            .ok_or_else(|| err("no end_header"))?;
        let mut body = pos + end.len();
        while body < bytes.len() && (bytes[body] == b'\r' || bytes[body] == b' ') {
            body += 1;
        }
        if body < bytes.len() && bytes[body] == b'\n' {
            body += 1;
        }
        let header = std::str::from_utf8(&bytes[..pos]).map_err(|_| err("header is not text"))?;
        let mut lines = header.lines();
        if lines.next().map(str::trim) != Some("ply") {
            return Err(err("not a PLY file"));
        }
        let mut format = None;
        let mut elements: Vec<(String, usize, Vec<(String, Ty)>)> = Vec::new();
        for line in lines {
            let t: Vec<&str> = line.split_whitespace().collect();
            match t.as_slice() {
                ["format", f, _] => format = Some(f.to_string()),
                ["element", name, n] => {
                    let n: usize = n
                        .parse()
                        .map_err(|_| err(format!("bad element count `{n}`")))?;
                    elements.push((name.to_string(), n, Vec::new()));
                }
                ["property", "list", ..] => {
                    let e = elements
                        .last_mut()
                        .ok_or_else(|| err("property before element"))?;
                    if e.0 == "vertex" {
                        return Err(err("list properties on vertices are not supported"));
                    }
                    e.2.push(("list".into(), Ty::U8));
                }
                ["property", ty, name] => {
                    let ty = Ty::parse(ty)
                        .ok_or_else(|| err(format!("unknown property type `{ty}`")))?;
                    elements
                        .last_mut()
                        .ok_or_else(|| err("property before element"))?
                        .2
                        .push((name.to_string(), ty));
                }
                ["comment", ..] | ["obj_info", ..] | [] => {}
                _ => return Err(err(format!("unexpected header line `{line}`"))),
            }
        }
        let format = format.ok_or_else(|| err("no format line"))?;
        let first = elements.first().ok_or_else(|| err("no elements"))?;
        if first.0 != "vertex" {
            return Err(err("the first element must be `vertex`"));
        }
        let (n, props) = (first.1, &first.2);
        let idx = |name: &str| props.iter().position(|p| p.0 == name);
        let [ix, iy, iz] =
            fields3(idx, ["x", "y", "z"]).ok_or_else(|| err("vertex lacks x, y or z"))?;
        let normals = fields3(idx, ["nx", "ny", "nz"]);
        let colors = fields3(idx, ["red", "green", "blue"]);
        let label = idx("label");
        // (Each vertex takes a byte at least: a header's count alone allocates nothing.)
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(n.min(bytes.len() - body));
        match format.as_str() {
            "ascii" => {
                let text = std::str::from_utf8(&bytes[body..])
                    .map_err(|_| err("ASCII body is not text"))?;
                let mut it = text.lines().filter(|l| !l.trim().is_empty());
                for i in 0..n {
                    let line = it
                        .next()
                        .ok_or_else(|| err(format!("only {i} of {n} vertices")))?;
                    let vals: Result<Vec<f64>, _> =
                        line.split_whitespace().map(str::parse::<f64>).collect();
                    let vals = vals.map_err(|_| err(format!("bad number in vertex {i}")))?;
                    if vals.len() < props.len() {
                        return Err(err(format!(
                            "vertex {i} has {} values, expected {}",
                            vals.len(),
                            props.len()
                        )));
                    }
                    rows.push(vals);
                }
            }
            "binary_little_endian" | "binary_big_endian" => {
                let big = format == "binary_big_endian";
                let stride: usize = props.iter().map(|p| p.1.size()).sum();
                let need = n
                    .checked_mul(stride)
                    .ok_or_else(|| err("vertex count overflows"))?;
                if bytes.len() - body < need {
                    return Err(err(format!(
                        "binary body has {} bytes, expected {need}",
                        bytes.len() - body
                    )));
                }
                for i in 0..n {
                    let mut o = body + i * stride;
                    let mut row = Vec::with_capacity(props.len());
                    for p in props {
                        row.push(p.1.read(&bytes[o..], big));
                        o += p.1.size();
                    }
                    rows.push(row);
                }
            }
            f => return Err(err(format!("unknown format `{f}`"))),
        }
        let mut cloud = PointCloud::default();
        for (i, r) in rows.iter().enumerate() {
            let p = Point3::new(r[ix], r[iy], r[iz]);
            if !p.coords.iter().all(|v| v.is_finite()) {
                return Err(err(format!("vertex {i} is not finite")));
            }
            cloud.points.push(p);
        }
        if let Some([a, b, c]) = normals {
            cloud.normals = Some(
                rows.iter()
                    .map(|r| Vector3::new(r[a], r[b], r[c]))
                    .collect(),
            );
        }
        if let Some([a, b, c]) = colors {
            cloud.colors = Some(
                rows.iter()
                    .map(|r| [r[a] as u8, r[b] as u8, r[c] as u8])
                    .collect(),
            );
        }
        if let Some(l) = label {
            cloud.labels = Some(rows.iter().map(|r| r[l].max(0.0) as u32).collect());
        }
        Ok(cloud)
    }

    /// Writes ASCII PLY with the fields present (`x y z [nx ny nz] [red green blue] [label]`).
    pub fn write_ply<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(
            w,
            "ply\nformat ascii 1.0\nelement vertex {}",
            self.points.len()
        )?;
        writeln!(w, "property float x\nproperty float y\nproperty float z")?;
        if self.normals.is_some() {
            writeln!(w, "property float nx\nproperty float ny\nproperty float nz")?;
        }
        if self.colors.is_some() {
            writeln!(
                w,
                "property uchar red\nproperty uchar green\nproperty uchar blue"
            )?;
        }
        if self.labels.is_some() {
            writeln!(w, "property int label")?;
        }
        writeln!(w, "end_header")?;
        for i in 0..self.points.len() {
            let p = self.points[i];
            write!(w, "{:.5} {:.5} {:.5}", p.x, p.y, p.z)?;
            if let Some(n) = &self.normals {
                write!(w, " {:.4} {:.4} {:.4}", n[i].x, n[i].y, n[i].z)?;
            }
            if let Some(c) = &self.colors {
                write!(w, " {} {} {}", c[i][0], c[i][1], c[i][2])?;
            }
            if let Some(l) = &self.labels {
                write!(w, " {}", l[i])?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

/// Points bucketed in a dense uniform grid (cells in compressed rows) for "any point
/// within r of c" queries.
#[derive(Debug, Clone, Default)]
pub struct PointGrid {
    cell: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    dims: [usize; 3],
    starts: Vec<u32>,
    points: Vec<Vector3<f64>>,
    /// Each bucketed point's index in the slice the grid was built from.
    ids: Vec<u32>,
}

impl PointGrid {
    /// Buckets `points` in cells of `cell` metres (grown when the cloud is very large, so
    /// that the grid has at most 2^22 cells).
    pub fn new(points: &[Point3<f64>], cell: f64) -> PointGrid {
        if points.is_empty() {
            return PointGrid::default();
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        let mut cell = cell.max(1e-3);
        let dims = loop {
            let d = (hi - lo).map(|e| (e / cell).floor() as usize + 1);
            if d.x * d.y * d.z <= 1 << 22 {
                break [d.x, d.y, d.z];
            }
            cell *= 1.5;
        };
        let index = |p: &Vector3<f64>| {
            let f = |v: f64, l: f64, n: usize| (((v - l) / cell).floor() as usize).min(n - 1);
            (f(p.z, lo.z, dims[2]) * dims[1] + f(p.y, lo.y, dims[1])) * dims[0]
                + f(p.x, lo.x, dims[0])
        };
        let n = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; n + 1];
        for p in points {
            counts[index(&p.coords) + 1] += 1;
        }
        for k in 0..n {
            counts[k + 1] += counts[k];
        }
        let mut fill = counts.clone();
        let mut sorted = vec![Vector3::zeros(); points.len()];
        let mut ids = vec![0u32; points.len()];
        for (i, p) in points.iter().enumerate() {
            let k = index(&p.coords);
            sorted[fill[k] as usize] = p.coords;
            ids[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        PointGrid {
            cell,
            lo,
            hi,
            dims,
            starts: counts,
            points: sorted,
            ids,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Whether some point lies within `r` of `c`.
    #[inline]
    pub fn any_within(&self, c: &Vector3<f64>, r: f64) -> bool {
        self.any_within_where(c, r, |_| true)
    }

    /// Whether some point within `r` of `c` satisfies `pred`.
    #[inline]
    pub fn any_within_where(
        &self,
        c: &Vector3<f64>,
        r: f64,
        mut pred: impl FnMut(&Vector3<f64>) -> bool,
    ) -> bool {
        self.any_within_indexed(c, r, |_, p| pred(p))
    }

    /// Whether some point within `r` of `c` satisfies `pred`, which is given the point's
    /// index in the slice the grid was built from and the point; points are visited cell
    /// by cell, in the order they were given within a cell.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// use pickplace::collision::PointGrid;
    /// let pts = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.02, 0.0, 0.0)];
    /// let grid = PointGrid::new(&pts, 0.05);
    /// let mut near = vec![];
    /// grid.any_within_indexed(&Vector3::zeros(), 0.05, |i, _| { near.push(i); false });
    /// near.sort();
    /// assert_eq!(near, vec![0, 2]);
    /// ```
    #[inline]
    pub fn any_within_indexed(
        &self,
        c: &Vector3<f64>,
        r: f64,
        mut pred: impl FnMut(usize, &Vector3<f64>) -> bool,
    ) -> bool {
        if self.points.is_empty()
            || c.x + r < self.lo.x
            || c.x - r > self.hi.x
            || c.y + r < self.lo.y
            || c.y - r > self.hi.y
            || c.z + r < self.lo.z
            || c.z - r > self.hi.z
        {
            return false;
        }
        let range = |v: f64, l: f64, n: usize| {
            let a = ((v - r - l) / self.cell).floor().max(0.0) as usize;
            let b = (((v + r - l) / self.cell).floor().max(0.0) as usize).min(n - 1);
            (a.min(n - 1), b)
        };
        let (x0, x1) = range(c.x, self.lo.x, self.dims[0]);
        let (y0, y1) = range(c.y, self.lo.y, self.dims[1]);
        let (z0, z1) = range(c.z, self.lo.z, self.dims[2]);
        let r2 = r * r;
        for z in z0..=z1 {
            for y in y0..=y1 {
                let row = (z * self.dims[1] + y) * self.dims[0];
                let (a, b) = (
                    self.starts[row + x0] as usize,
                    self.starts[row + x1 + 1] as usize,
                );
                if self.points[a..b]
                    .iter()
                    .zip(&self.ids[a..b])
                    .any(|(p, &i)| (p - c).norm_squared() <= r2 && pred(i as usize, p))
                {
                    return true;
                }
            }
        }
        false
    }
}

/// Keeps the first point of every `voxel`-metre cell (order kept): a cheap thinning that
/// leaves extreme points where they were.
///
/// # Examples
/// ```
/// use nalgebra::Point3;
/// let pts = [Point3::new(0.001, 0.0, 0.0), Point3::new(0.002, 0.0, 0.0), Point3::new(0.5, 0.0, 0.0)];
/// assert_eq!(pickplace::collision::voxel_filter(&pts, 0.01).len(), 2);
/// ```
pub fn voxel_filter(points: &[Point3<f64>], voxel: f64) -> Vec<Point3<f64>> {
    let v = voxel.max(1e-6);
    let inv = 1.0 / v;
    // Floor without libm (the default x86-64 target has no SSE4.1 `roundsd`) and a
    // multiplicative hash instead of SipHash: a 640 x 480 cloud took 10 ms here.
    let floor = |x: f64| {
        let t = x as i64;
        t - ((t as f64) > x) as i64
    };
    let mut seen: std::collections::HashSet<(i64, i64, i64), FastHash> =
        std::collections::HashSet::with_capacity_and_hasher(points.len() / 4, FastHash);
    points
        .iter()
        .filter(|p| seen.insert((floor(p.x * inv), floor(p.y * inv), floor(p.z * inv))))
        .copied()
        .collect()
}

/// The first point of each `voxel`-sized cube per label (all one label when the cloud
/// has none), with its normal, colour and label: a labelled cloud reduced for collision
/// checks, from which any label's points, or all but one label's, are the same reduction
/// as filtering first would give, a point or two more where labels share a voxel.
///
/// # Examples
/// ```
/// use nalgebra::Point3;
/// use pickplace::collision::{PointCloud, voxel_filter_labelled};
/// // Two labels in one 1 cm voxel, and a second point of label 1 there.
/// let cloud = PointCloud {
///     points: vec![
///         Point3::new(0.001, 0.001, 0.751),
///         Point3::new(0.002, 0.001, 0.751),
///         Point3::new(0.003, 0.002, 0.752),
///     ],
///     normals: None,
///     colors: None,
///     labels: Some(vec![1, 2, 1]),
/// };
/// let coarse = voxel_filter_labelled(&cloud, 0.01);
/// assert_eq!(coarse.labels, Some(vec![1, 2]));
/// assert_eq!(coarse.points, cloud.points[..2].to_vec());
/// ```
pub fn voxel_filter_labelled(cloud: &PointCloud, voxel: f64) -> PointCloud {
    let inv = 1.0 / voxel.max(1e-6);
    let floor = |x: f64| {
        let t = x as i64;
        t - ((t as f64) > x) as i64
    };
    let labels = cloud.labels.as_deref();
    let mut seen: std::collections::HashSet<(i64, i64, i64, u32), FastHash> =
        std::collections::HashSet::with_capacity_and_hasher(cloud.points.len() / 4, FastHash);
    // A camera's neighbouring pixels mostly share a voxel: a key the same as the last
    // point's was seen already, without a look-up.
    let mut last = None;
    let keep: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            let p = &cloud.points[i];
            let l = labels.map_or(0, |l| l[i]);
            let key = (floor(p.x * inv), floor(p.y * inv), floor(p.z * inv), l);
            if last == Some(key) {
                return false;
            }
            last = Some(key);
            seen.insert(key)
        })
        .collect();
    PointCloud {
        points: keep.iter().map(|&i| cloud.points[i]).collect(),
        normals: cloud
            .normals
            .as_ref()
            .map(|n| keep.iter().map(|&i| n[i]).collect()),
        colors: cloud
            .colors
            .as_ref()
            .map(|c| keep.iter().map(|&i| c[i]).collect()),
        labels: labels.map(|l| keep.iter().map(|&i| l[i]).collect()),
    }
}

/// A multiplicative (Fx-style) hasher for integer keys: not DoS-resistant, for the
/// crate's own voxel keys only.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FastHash;

impl std::hash::BuildHasher for FastHash {
    type Hasher = FastHasher;
    fn build_hasher(&self) -> FastHasher {
        FastHasher(0)
    }
}

/// The hasher of [`FastHash`].
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
}
