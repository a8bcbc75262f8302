//! Read a BVH file and print its size and frames: for measuring the reader's memory (`/usr/bin/time -v`).
#![allow(missing_docs)]

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: load_bvh FILE.bvh");
        std::process::exit(2);
    };
    match puppetry_core::load_bvh(&path, Default::default()) {
        Ok(clip) => println!(
            "{path}: {} joints, {} frames",
            clip.skeleton.len(),
            clip.frames.len()
        ),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
