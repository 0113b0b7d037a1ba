//! Shared test helpers.
#![allow(dead_code)]

use std::path::PathBuf;

/// The reference data (`PICKPLACE_REFERENCE`, else `../shared/reference`). Tests that compare
/// against it fail, never skip, when it is missing: `.ci/run` provides it.
pub fn reference_dir() -> PathBuf {
    let dir = std::env::var_os("PICKPLACE_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference"));
    assert!(
        dir.join("pr2_description/urdf/pr2.urdf").exists(),
        "reference PR2 description not found at {} (set PICKPLACE_REFERENCE)",
        dir.display()
    );
    dir
}

pub fn reference_urdf_path() -> PathBuf {
    reference_dir().join("pr2_description/urdf/pr2.urdf")
}

pub fn reference_urdf() -> String {
    std::fs::read_to_string(reference_urdf_path()).expect("reference URDF readable")
}
