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
/// convex pieces with `opts`. Errors name the link and the file.
pub fn load_robot(
    urdf: &str,
    srdf: &str,
    package_dirs: &[PathBuf],
    urdf_dir: &Path,
    opts: &DecomposeOptions,
) -> Result<Robot, KinematicsError> {
    Robot::from_urdf_srdf_with_meshes(urdf, srdf, &mut |file| {
        let path = resolve_mesh_path(file, package_dirs, urdf_dir)?;
        let mesh = TriMesh::from_file(&path).map_err(|e| e.to_string())?;
        let d = decompose(&mesh, opts).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(d.pieces)
    })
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
