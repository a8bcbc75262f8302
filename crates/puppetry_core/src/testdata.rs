//! Locating the shared motion capture for tests: `../shared/data/mocap/` beside the repository.

use std::path::PathBuf;

/// The path of a shared mocap file, or `None` (with a printed reason) when it is missing outside CI.
///
/// # Panics
/// When `CI` is set and the file is missing: tests that need real data must fail, not skip, in CI.
pub fn mocap(name: &str) -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mocap");
    let path = root.join(name);
    if path.is_file() {
        return Some(path);
    }
    let msg = format!("shared mocap file {} is missing", path.display());
    assert!(
        std::env::var_os("CI").is_none(),
        "{msg} (CI is set, so this test fails rather than skips)"
    );
    eprintln!("skipping: {msg}");
    None
}
