//! Any bytes as a BVH file: an error or a clip whose every value is finite and which writes back and reads again.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(clip) = puppetry_core::parse_bvh(&text, "fuzz.bvh", Default::default()) {
        for f in &clip.frames {
            for (t, r) in f.translations.iter().zip(&f.rotations) {
                assert!(t.iter().all(|v| v.is_finite()));
                assert!([r.w, r.x, r.y, r.z].iter().all(|v| v.is_finite()));
            }
        }
        let back = puppetry_core::write_bvh(&clip);
        puppetry_core::parse_bvh(&back, "back.bvh", Default::default()).expect("what was written reads back");
    }
});
