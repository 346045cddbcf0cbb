//! Scratch directories for unit tests, removed when their guard drops (named after the
//! test, so one left open by a hung test is easy to find).

use std::path::PathBuf;

/// A fresh, empty directory `wheelwear-{name}-…` in the system's temporary directory,
/// with its path; it is removed when the guard drops.
pub(crate) fn scratch_dir(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::Builder::new()
        .prefix(&format!("wheelwear-{name}-"))
        .tempdir()
        .expect("create scratch dir");
    let path = dir.path().to_path_buf();
    (dir, path)
}
