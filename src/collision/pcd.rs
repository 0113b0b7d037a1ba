//! PCD (the Point Cloud Library's format, v0.7) reading and writing for [`PointCloud`]:
//! `DATA ascii`, `binary` and `binary_compressed` (LZF) in, ascii and binary out. Fields
//! `x y z`, `normal_x normal_y normal_z`, `rgb` (a float holding `0x00RRGGBB`, as PCL
//! packs it) or `rgba` (an unsigned `0xAARRGGBB`) and `label`; other fields are skipped.
//! Points with a non-finite coordinate (an organised cloud's missing pixels) are left
//! out, as PCL's `removeNaNFromPointCloud` would.

use std::io::Write;

use nalgebra::{Point3, Vector3};

use super::CollisionError;
use super::cloud::{PointCloud, fields3};

fn err(m: impl Into<String>) -> CollisionError {
    CollisionError::MalformedCloud(format!("PCD: {}", m.into()))
}

/// A field's storage: kind (`F`, `U`, `I`) and size in bytes.
#[derive(Clone, Copy, PartialEq)]
struct FieldType {
    kind: u8,
    size: usize,
}

impl FieldType {
    /// The value at the start of `b` (little endian), as f64, and its raw bits.
    fn read(self, b: &[u8]) -> (f64, u64) {
        let mut a = [0u8; 8];
        a[..self.size].copy_from_slice(&b[..self.size]);
        let bits = u64::from_le_bytes(a);
        let v = match (self.kind, self.size) {
            (b'F', 4) => f32::from_bits(bits as u32) as f64,
            (b'F', 8) => f64::from_bits(bits),
            (b'U', _) => bits as f64,
            (b'I', n) => {
                // Sign-extend from n bytes.
                let shift = 64 - 8 * n as u32;
                (((bits << shift) as i64) >> shift) as f64
            }
            _ => f64::NAN,
        };
        (v, bits)
    }

    /// A value written as ascii text, as f64 and its bits in this storage.
    fn parse(self, s: &str) -> Option<(f64, u64)> {
        Some(match self.kind {
            b'F' => {
                let v: f64 = s.parse().ok()?;
                let bits = if self.size == 4 {
                    (v as f32).to_bits() as u64
                } else {
                    v.to_bits()
                };
                (v, bits)
            }
            b'U' => {
                let v: u64 = s.parse().ok()?;
                (v as f64, v)
            }
            _ => {
                let v: i64 = s.parse().ok()?;
                (v as f64, v as u64)
            }
        })
    }
}

/// LZF decompression (the `binary_compressed` body) into exactly `size` bytes.
fn lzf_decompress(input: &[u8], size: usize) -> Result<Vec<u8>, CollisionError> {
    // The longest back reference, three bytes, unpacks to 264.
    if size > input.len().saturating_mul(88) {
        return Err(err(format!(
            "{} compressed bytes cannot unpack to {size}",
            input.len()
        )));
    }
    let mut out: Vec<u8> = Vec::with_capacity(size);
    let mut i = 0;
    while i < input.len() {
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            // A literal run of ctrl + 1 bytes.
            let n = ctrl + 1;
            if i + n > input.len() || out.len() + n > size {
                return Err(err("compressed literal runs past the data"));
            }
            out.extend_from_slice(&input[i..i + n]);
            i += n;
        } else {
            // A back reference of (ctrl >> 5) + 2 bytes, longer when that is 7.
            let mut n = ctrl >> 5;
            if n == 7 {
                n += *input
                    .get(i)
                    .ok_or_else(|| err("compressed data ends early"))?
                    as usize;
                i += 1;
            }
            n += 2;
            let lo = *input
                .get(i)
                .ok_or_else(|| err("compressed data ends early"))? as usize;
            i += 1;
            let back = ((ctrl & 0x1f) << 8) + lo + 1;
            if back > out.len() || out.len() + n > size {
                return Err(err("compressed back reference out of range"));
            }
            let start = out.len() - back;
            for k in 0..n {
                out.push(out[start + k]);
            }
        }
    }
    if out.len() != size {
        return Err(err(format!(
            "compressed data gives {} bytes, the header says {size}",
            out.len()
        )));
    }
    Ok(out)
}

impl PointCloud {
    /// Reads a PCD file (v0.7 or older headers; `DATA ascii`, `binary` or
    /// `binary_compressed`). Needs `x y z`; reads normals, colour and labels when present.
    /// Points with a non-finite coordinate are left out.
    ///
    /// # Examples
    /// ```
    /// let pcd = b"VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n0 0 1 3\nnan nan nan 0\n1 0 1 2\n";
    /// let c = pickplace::collision::PointCloud::from_pcd(pcd).unwrap();
    /// assert_eq!(c.points.len(), 2);
    /// assert_eq!(c.labels.unwrap(), vec![3, 2]);
    /// assert!(pickplace::collision::PointCloud::from_pcd(b"FIELDS x y\nDATA ascii\n").is_err());
    /// ```
    pub fn from_pcd(bytes: &[u8]) -> Result<PointCloud, CollisionError> {
        // The header: text lines up to and including DATA.
        let mut pos = 0;
        let mut fields: Vec<String> = Vec::new();
        let (mut sizes, mut types, mut counts): (Vec<usize>, Vec<u8>, Vec<usize>) =
            (Vec::new(), Vec::new(), Vec::new());
        let (mut width, mut height, mut points): (Option<usize>, usize, Option<usize>) =
            (None, 1, None);
        let data = loop {
            if pos >= bytes.len() {
                return Err(err("no DATA line"));
            }
            let end = bytes[pos..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(bytes.len(), |k| pos + k);
            let line = std::str::from_utf8(&bytes[pos..end])
                .map_err(|_| err("header is not text"))?
                .trim();
            pos = (end + 1).min(bytes.len());
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut t = line.split_whitespace();
            let key = t.next().unwrap_or("").to_ascii_uppercase();
            let rest: Vec<&str> = t.collect();
            let num = |s: &str| {
                s.parse::<usize>()
                    .map_err(|_| err(format!("bad number `{s}` in {key}")))
            };
            match key.as_str() {
                "VERSION" | "VIEWPOINT" => {}
                "FIELDS" | "COLUMNS" => fields = rest.iter().map(|s| s.to_string()).collect(),
                "SIZE" => sizes = rest.iter().map(|s| num(s)).collect::<Result<_, _>>()?,
                "TYPE" => {
                    types = rest
                        .iter()
                        .map(|s| match *s {
                            "F" | "U" | "I" => Ok(s.as_bytes()[0]),
                            _ => Err(err(format!("unknown TYPE `{s}`"))),
                        })
                        .collect::<Result<_, _>>()?
                }
                "COUNT" => counts = rest.iter().map(|s| num(s)).collect::<Result<_, _>>()?,
                "WIDTH" => width = Some(num(rest.first().copied().unwrap_or(""))?),
                "HEIGHT" => height = num(rest.first().copied().unwrap_or(""))?,
                "POINTS" => points = Some(num(rest.first().copied().unwrap_or(""))?),
                "DATA" => break rest.first().copied().unwrap_or("").to_string(),
                _ => return Err(err(format!("unknown header line `{line}`"))),
            }
        };
        let nf = fields.len();
        if nf == 0 {
            return Err(err("no FIELDS"));
        }
        if sizes.is_empty() && types.is_empty() && data == "ascii" {
            // Old headers may leave sizes and types out of ascii files: floats.
            sizes = vec![4; nf];
            types = vec![b'F'; nf];
        }
        if counts.is_empty() {
            counts = vec![1; nf];
        }
        if sizes.len() != nf || types.len() != nf || counts.len() != nf {
            return Err(err(format!(
                "{nf} FIELDS but {} SIZE, {} TYPE and {} COUNT entries",
                sizes.len(),
                types.len(),
                counts.len()
            )));
        }
        let ftypes: Vec<FieldType> = (0..nf)
            .map(|k| {
                let ok = match types[k] {
                    b'F' => matches!(sizes[k], 4 | 8),
                    _ => matches!(sizes[k], 1 | 2 | 4 | 8),
                };
                ok.then_some(FieldType {
                    kind: types[k],
                    size: sizes[k],
                })
                .ok_or_else(|| {
                    err(format!(
                        "field `{}` has TYPE {} SIZE {}",
                        fields[k], types[k] as char, sizes[k]
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let n = match (points, width) {
            (Some(p), _) => p,
            (None, Some(w)) => w
                .checked_mul(height)
                .ok_or_else(|| err(format!("WIDTH {w} times HEIGHT {height} overflows")))?,
            (None, None) => return Err(err("neither POINTS nor WIDTH")),
        };
        if n > 100_000_000 {
            return Err(err(format!("{n} points is more than this reader takes")));
        }
        let find = |name: &str| fields.iter().position(|f| f == name);
        let [ix, iy, iz] =
            fields3(find, ["x", "y", "z"]).ok_or_else(|| err("no x, y and z fields"))?;
        let normal = fields3(find, ["normal_x", "normal_y", "normal_z"]);
        let color = find("rgb").or_else(|| find("rgba"));
        let label = find("label");
        // Each field's first value per point, as (value, bits).
        // (Each point takes a byte at least: a header's count alone allocates nothing.)
        let mut rows: Vec<Vec<(f64, u64)>> = Vec::with_capacity(n.min(bytes.len() - pos));
        if let Some(k) = counts.iter().position(|&c| c == 0) {
            return Err(err(format!("field `{}` has COUNT 0", fields[k])));
        }
        // Where each field's first element sits in a binary row, and the row's length.
        let mut offset = vec![0usize; nf];
        let mut stride = 0usize;
        for k in 0..nf {
            offset[k] = stride;
            stride = sizes[k]
                .checked_mul(counts[k])
                .and_then(|b| b.checked_add(stride))
                .ok_or_else(|| err(format!("field `{}`'s COUNT overflows a row", fields[k])))?;
        }
        let body = &bytes[pos..];
        match data.as_str() {
            "ascii" => {
                let text = std::str::from_utf8(body).map_err(|_| err("ascii data is not text"))?;
                let per_row: usize = counts.iter().sum();
                for (i, line) in text.lines().filter(|l| !l.trim().is_empty()).enumerate() {
                    if i >= n {
                        break;
                    }
                    let vals: Vec<&str> = line.split_whitespace().collect();
                    if vals.len() < per_row {
                        return Err(err(format!(
                            "point {i} has {} values, the fields need {per_row}",
                            vals.len()
                        )));
                    }
                    let mut row = Vec::with_capacity(nf);
                    let mut at = 0;
                    for k in 0..nf {
                        let v = vals[at];
                        row.push(ftypes[k].parse(v).ok_or_else(|| {
                            err(format!("point {i}: `{v}` is not a {} value", fields[k]))
                        })?);
                        at += counts[k];
                    }
                    rows.push(row);
                }
                if rows.len() != n {
                    return Err(err(format!("{} points of {n}", rows.len())));
                }
            }
            "binary" => {
                let need = n.checked_mul(stride).ok_or_else(|| err("size overflows"))?;
                if body.len() < need {
                    return Err(err(format!(
                        "binary data has {} bytes, {n} points need {need}",
                        body.len()
                    )));
                }
                for i in 0..n {
                    let r = &body[i * stride..];
                    rows.push((0..nf).map(|k| ftypes[k].read(&r[offset[k]..])).collect());
                }
            }
            "binary_compressed" => {
                if body.len() < 8 {
                    return Err(err("compressed data has no sizes"));
                }
                let word = |k: usize| {
                    u32::from_le_bytes(body[k..k + 4].try_into().expect("4 bytes")) as usize
                };
                let (packed, size) = (word(0), word(4));
                let need = n.checked_mul(stride).ok_or_else(|| err("size overflows"))?;
                if size != need {
                    return Err(err(format!(
                        "compressed data unpacks to {size} bytes, {n} points need {need}"
                    )));
                }
                if body.len() < 8 + packed {
                    return Err(err("compressed data is cut short"));
                }
                let raw = lzf_decompress(&body[8..8 + packed], size)?;
                // Field-major: every point's values of one field, then the next field's.
                let mut field_start = vec![0usize; nf];
                for k in 1..nf {
                    field_start[k] = field_start[k - 1] + n * sizes[k - 1] * counts[k - 1];
                }
                for i in 0..n {
                    rows.push(
                        (0..nf)
                            .map(|k| {
                                ftypes[k].read(&raw[field_start[k] + i * sizes[k] * counts[k]..])
                            })
                            .collect(),
                    );
                }
            }
            other => return Err(err(format!("unknown DATA `{other}`"))),
        }
        let mut cloud = PointCloud::default();
        let keep: Vec<&Vec<(f64, u64)>> = rows
            .iter()
            .filter(|r| [ix, iy, iz].iter().all(|&k| r[k].0.is_finite()))
            .collect();
        cloud.points = keep
            .iter()
            .map(|r| Point3::new(r[ix].0, r[iy].0, r[iz].0))
            .collect();
        if let Some([a, b, c]) = normal {
            cloud.normals = Some(
                keep.iter()
                    .map(|r| Vector3::new(r[a].0, r[b].0, r[c].0))
                    .collect(),
            );
        }
        if let Some(c) = color {
            cloud.colors = Some(
                keep.iter()
                    .map(|r| {
                        let v = r[c].1 as u32;
                        [(v >> 16) as u8, (v >> 8) as u8, v as u8]
                    })
                    .collect(),
            );
        }
        if let Some(l) = label {
            cloud.labels = Some(keep.iter().map(|r| r[l].0.max(0.0) as u32).collect());
        }
        Ok(cloud)
    }

    /// Writes PCD v0.7, `DATA ascii` or `binary`, with the fields present (`x y z
    /// [normal_x normal_y normal_z] [rgb] [label]`, single precision, `rgb` packed as PCL
    /// packs it).
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point3;
    /// use pickplace::collision::PointCloud;
    /// let cloud = PointCloud {
    ///     points: vec![Point3::new(0.5, -0.25, 0.75)],
    ///     normals: None,
    ///     colors: Some(vec![[200, 30, 30]]),
    ///     labels: Some(vec![2]),
    /// };
    /// let mut bytes = Vec::new();
    /// cloud.write_pcd(&mut bytes, true).unwrap();
    /// assert_eq!(PointCloud::from_pcd(&bytes).unwrap(), cloud);
    /// ```
    pub fn write_pcd<W: Write>(&self, mut w: W, binary: bool) -> std::io::Result<()> {
        let n = self.points.len();
        let mut fields = vec!["x", "y", "z"];
        let mut types = vec!["F", "F", "F"];
        if self.normals.is_some() {
            fields.extend(["normal_x", "normal_y", "normal_z"]);
            types.extend(["F", "F", "F"]);
        }
        if self.colors.is_some() {
            fields.push("rgb");
            types.push("F");
        }
        if self.labels.is_some() {
            fields.push("label");
            types.push("U");
        }
        let k = fields.len();
        writeln!(w, "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7")?;
        writeln!(w, "FIELDS {}", fields.join(" "))?;
        writeln!(w, "SIZE {}", vec!["4"; k].join(" "))?;
        writeln!(w, "TYPE {}", types.join(" "))?;
        writeln!(w, "COUNT {}", vec!["1"; k].join(" "))?;
        writeln!(
            w,
            "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}"
        )?;
        writeln!(w, "DATA {}", if binary { "binary" } else { "ascii" })?;
        let rgb = |i: usize| {
            self.colors.as_ref().map(|c| {
                let [r, g, b] = c[i];
                f32::from_bits(((r as u32) << 16) | ((g as u32) << 8) | b as u32)
            })
        };
        for i in 0..n {
            let p = self.points[i];
            let mut vals: Vec<f32> = vec![p.x as f32, p.y as f32, p.z as f32];
            if let Some(nr) = &self.normals {
                vals.extend([nr[i].x as f32, nr[i].y as f32, nr[i].z as f32]);
            }
            let c = rgb(i);
            let l = self.labels.as_ref().map(|l| l[i]);
            if binary {
                for v in &vals {
                    w.write_all(&v.to_le_bytes())?;
                }
                if let Some(c) = c {
                    w.write_all(&c.to_le_bytes())?;
                }
                if let Some(l) = l {
                    w.write_all(&l.to_le_bytes())?;
                }
            } else {
                let mut line: Vec<String> = vals.iter().map(|v| format!("{v}")).collect();
                if let Some(c) = c {
                    // PCL writes the packed float's value; its bits are what matters.
                    line.push(format!("{:e}", c));
                }
                if let Some(l) = l {
                    line.push(l.to_string());
                }
                writeln!(w, "{}", line.join(" "))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lzf_back_references_repeat_what_came_before() {
        // "abc" literally, then 6 bytes from 3 back (overlapping): "abcabcabc".
        let packed = [2u8, b'a', b'b', b'c', (4 << 5) as u8, 2];
        assert_eq!(lzf_decompress(&packed, 9).unwrap(), b"abcabcabc");
        assert!(lzf_decompress(&packed, 8).is_err());
        assert!(lzf_decompress(&[(4 << 5) as u8, 9], 6).is_err());
        assert!(lzf_decompress(&[5, b'a'], 6).is_err());
    }
}
