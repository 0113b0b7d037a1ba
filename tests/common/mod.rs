//! Shared test helpers.
#![allow(dead_code)]

use std::path::PathBuf;

/// The reference PR2 description's folder (`PICKPLACE_REFERENCE`, else
/// `../shared/reference`), holding `pr2_description/urdf/pr2.urdf`.
///
/// A fresh clone has no reference: then this prints one line to stderr and returns `None`,
/// and the calling test returns early, so that `cargo test` needs nothing outside the
/// repository. With `PICKPLACE_REQUIRE_REFERENCE=1` (as `.ci/run` sets it) a missing
/// reference fails the test instead.
pub fn reference_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("PICKPLACE_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference"));
    if dir.join("pr2_description/urdf/pr2.urdf").exists() {
        return Some(dir);
    }
    let required = std::env::var("PICKPLACE_REQUIRE_REFERENCE").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "PICKPLACE_REQUIRE_REFERENCE=1 but the reference PR2 description is not at {} \
         (set PICKPLACE_REFERENCE to the folder holding pr2_description/)",
        dir.display()
    );
    static NOTE: std::sync::Once = std::sync::Once::new();
    NOTE.call_once(|| {
        eprintln!(
            "note: reference PR2 description not found at {} (set PICKPLACE_REFERENCE): \
             skipping the checks against it",
            dir.display()
        )
    });
    None
}

/// The reference URDF's path, or `None` (after a note) when the reference is absent.
pub fn reference_urdf_path() -> Option<PathBuf> {
    reference_dir().map(|d| d.join("pr2_description/urdf/pr2.urdf"))
}

/// The reference URDF's text, or `None` (after a note) when the reference is absent.
pub fn reference_urdf() -> Option<String> {
    reference_urdf_path().map(|p| std::fs::read_to_string(p).expect("reference URDF readable"))
}
