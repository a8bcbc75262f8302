//! Says, where a person sees it, when the shared motion capture the tests use is missing: those tests then
//! skip (and fail when `CI` is set). Silent for a user of the published crate (no repository around it).

use std::path::Path;

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let manifest = Path::new(&manifest);
    let in_repository = manifest
        .join("../../crates/puppetry_testdata/src/lib.rs")
        .is_file();
    let mocap = manifest.join("../../../shared/data/mocap");
    println!("cargo:rerun-if-changed={}", mocap.display());
    println!("cargo:rerun-if-changed=build.rs");
    if in_repository && !mocap.join("02_01.bvh").is_file() {
        println!(
            "cargo:warning=the shared motion capture is missing ({} has no 02_01.bvh): the tests that need \
             real mocap will skip, and fail where CI is set; put the project's shared/ folder beside the \
             repository",
            mocap.display()
        );
    }
}
