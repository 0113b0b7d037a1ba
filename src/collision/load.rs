//! Robots from files: URDF + SRDF + package directories, collision meshes read (STL, OBJ,
//! COLLADA) and split into convex pieces ([`decompose`](super::decompose)).

use std::path::{Path, PathBuf};

use super::decompose::{DecomposeOptions, decompose};
use super::stl::TriMesh;
use crate::kinematics::{KinematicsError, Robot};

/// Where a URDF's mesh file name points: `package://NAME/REST` is `D/NAME/REST` or `D/REST`
/// for the first `D` of `package_dirs` (then the URDF's own folder) where that file exists;
/// `file://PATH` and plain paths are taken as they are, relative ones from the URDF's folder.
///
/// # Examples
/// ```
/// use std::path::Path;
/// let dir = std::env::temp_dir().join("pickplace_resolve_doc/pkg/meshes");
/// std::fs::create_dir_all(&dir).unwrap();
/// std::fs::write(dir.join("a.stl"), b"solid").unwrap();
/// let root = std::env::temp_dir().join("pickplace_resolve_doc");
/// let found = pickplace::collision::resolve_mesh_path("package://pkg/meshes/a.stl", &[root], Path::new("."));
/// assert!(found.unwrap().ends_with("pkg/meshes/a.stl"));
/// assert!(pickplace::collision::resolve_mesh_path("package://none/x.stl", &[], Path::new(".")).is_err());
/// ```
pub fn resolve_mesh_path(
    filename: &str,
    package_dirs: &[PathBuf],
    urdf_dir: &Path,
) -> Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (name, tail) = rest.split_once('/').unwrap_or((rest, ""));
        let mut tried = Vec::new();
        for d in package_dirs.iter().map(PathBuf::as_path).chain([urdf_dir]) {
            for cand in [d.join(name).join(tail), d.join(tail)] {
                if cand.is_file() {
                    return Ok(cand);
                }
                tried.push(cand.display().to_string());
            }
        }
        return Err(format!("resolves to no file (tried {})", tried.join(", ")));
    }
    let path = filename.strip_prefix("file://").unwrap_or(filename);
    let p = Path::new(path);
    let p = if p.is_relative() {
        urdf_dir.join(p)
    } else {
        p.to_path_buf()
    };
    if p.is_file() {
        Ok(p)
    } else {
        Err(format!("{} does not exist", p.display()))
    }
}

/// Loads a robot from URDF and SRDF text (the SRDF may be empty) whose collision meshes are
/// found through `package_dirs` and `urdf_dir` ([`resolve_mesh_path`]) and split into
/// convex pieces with `opts`, kept in [`cache_dir`] for the next load. Errors name the
/// link and the file.
pub fn load_robot(
    urdf: &str,
    srdf: &str,
    package_dirs: &[PathBuf],
    urdf_dir: &Path,
    opts: &DecomposeOptions,
) -> Result<Robot, KinematicsError> {
    let cache = cache_dir();
    Robot::from_urdf_srdf_with_meshes(urdf, srdf, &mut |file| {
        let path = resolve_mesh_path(file, package_dirs, urdf_dir)?;
        let key = std::fs::read(&path)
            .ok()
            .map(|bytes| cache_key(&bytes, opts));
        let cached = cache
            .as_ref()
            .zip(key)
            .map(|(d, k)| d.join(format!("{k:016x}.pieces")));
        if let Some(pieces) = cached.as_ref().and_then(|f| read_cached(f)) {
            return Ok(pieces);
        }
        let mesh = TriMesh::from_file(&path).map_err(|e| e.to_string())?;
        let d = decompose(&mesh, opts).map_err(|e| format!("{}: {e}", path.display()))?;
        if let Some(f) = &cached {
            write_cached(f, &d.pieces);
        }
        Ok(d.pieces)
    })
}

/// Where decompositions are kept between runs: `PICKPLACE_CACHE` (`off` or empty for
/// none), else `$XDG_CACHE_HOME/pickplace`, else `$HOME/.cache/pickplace`. A mesh's
/// pieces are found there by a hash of its bytes and the options, so an edited mesh or
/// other options decompose afresh.
///
/// # Examples
/// ```standalone_crate
/// // (Its own process: the variable reaches no other example.)
/// unsafe { std::env::set_var("PICKPLACE_CACHE", "off") };
/// assert_eq!(pickplace::collision::cache_dir(), None);
/// unsafe { std::env::set_var("PICKPLACE_CACHE", "/tmp/pieces") };
/// assert_eq!(pickplace::collision::cache_dir(), Some("/tmp/pieces".into()));
/// ```
pub fn cache_dir() -> Option<PathBuf> {
    match std::env::var_os("PICKPLACE_CACHE") {
        Some(v) if v.is_empty() || v == "off" => None,
        Some(v) => Some(PathBuf::from(v)),
        None => std::env::var_os("XDG_CACHE_HOME")
            .filter(|v| !v.is_empty())
            .map(|v| PathBuf::from(v).join("pickplace"))
            .or_else(|| {
                std::env::var_os("HOME")
                    .filter(|v| !v.is_empty())
                    .map(|h| PathBuf::from(h).join(".cache").join("pickplace"))
            }),
    }
}

/// FNV-1a over the mesh's bytes, the options and the format (a file of the wrong format is
/// never read as this one).
fn cache_key(bytes: &[u8], opts: &DecomposeOptions) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: &[u8]| {
        for &x in b {
            h ^= x as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(b"pickplace-pieces-1");
    eat(bytes);
    for v in [opts.tolerance, opts.spacing, opts.thickness] {
        eat(&v.to_bits().to_le_bytes());
    }
    eat(&(opts.max_triangles as u64).to_le_bytes());
    h
}

/// Pieces from a cache file (`None` when absent, unreadable or malformed: decomposed
/// again).
fn read_cached(file: &Path) -> Option<Vec<Vec<nalgebra::Point3<f64>>>> {
    let text = std::fs::read_to_string(file).ok()?;
    let mut all = crate::robots::parse_convex(&text).ok()?;
    let pieces = all.remove("cached")?;
    let sound = |p: &Vec<nalgebra::Point3<f64>>| {
        p.len() >= 4 && p.iter().all(|q| q.coords.iter().all(|v| v.is_finite()))
    };
    (!pieces.is_empty() && pieces.iter().all(sound)).then_some(pieces)
}

/// Writes pieces for [`read_cached`] (best effort: a cache that cannot be written is
/// skipped). Written to a temporary name and renamed, so a reader never sees half a file.
fn write_cached(file: &Path, pieces: &[Vec<nalgebra::Point3<f64>>]) {
    use std::fmt::Write;
    let mut text = String::from("mesh cached\n");
    for p in pieces {
        let _ = writeln!(text, "piece {}", p.len());
        for q in p {
            // Rust's shortest round-trip form: read back bit for bit.
            let _ = writeln!(text, "{} {} {}", q.x, q.y, q.z);
        }
    }
    let Some(dir) = file.parent() else { return };
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    let tmp = file.with_extension(format!("tmp{}", std::process::id()));
    if std::fs::write(&tmp, text).is_ok() && std::fs::rename(&tmp, file).is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
}

/// [`load_robot`] from files: the URDF's folder resolves relative mesh paths.
///
/// # Examples
/// ```
/// use pickplace::collision::{decompose::DecomposeOptions, load_robot_files};
/// let dir = std::env::temp_dir().join("pickplace_load_doc");
/// std::fs::create_dir_all(&dir).unwrap();
/// std::fs::write(dir.join("t.obj"), "v 0 0 0\nv .1 0 0\nv 0 .1 0\nv 0 0 .1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n").unwrap();
/// let urdf = r#"<robot name="r"><link name="a"><collision><geometry>
///   <mesh filename="t.obj"/></geometry></collision></link></robot>"#;
/// std::fs::write(dir.join("r.urdf"), urdf).unwrap();
/// let opts = DecomposeOptions::default();
/// let robot = load_robot_files(&dir.join("r.urdf"), None, &[], &opts).unwrap();
/// assert_eq!(robot.links()[0].collisions.len(), 1);
/// // A mesh that resolves nowhere names the link and the file.
/// std::fs::write(dir.join("bad.urdf"), urdf.replace("t.obj", "missing.stl")).unwrap();
/// let e = load_robot_files(&dir.join("bad.urdf"), None, &[], &opts).unwrap_err().to_string();
/// assert!(e.contains("missing.stl") && e.contains("`a`"));
/// ```
pub fn load_robot_files(
    urdf_path: &Path,
    srdf_path: Option<&Path>,
    package_dirs: &[PathBuf],
    opts: &DecomposeOptions,
) -> Result<Robot, KinematicsError> {
    let read = |p: &Path, what: &str| -> Result<String, KinematicsError> {
        let text = std::fs::read_to_string(p).map_err(|e| {
            KinematicsError::MalformedUrdf(format!("cannot read {what} {}: {e}", p.display()))
        })?;
        if text.trim().is_empty() {
            return Err(KinematicsError::MalformedUrdf(format!(
                "{what} {} is empty",
                p.display()
            )));
        }
        Ok(text)
    };
    let urdf = read(urdf_path, "URDF")?;
    let srdf = match srdf_path {
        Some(p) => read(p, "SRDF")?,
        None => String::new(),
    };
    let dir = urdf_path.parent().unwrap_or(Path::new("."));
    load_robot(&urdf, &srdf, package_dirs, dir, opts)
}
