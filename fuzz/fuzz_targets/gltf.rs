//! Any bytes as a .glb character: an error or a clip of finite values, never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("glove-puppetry-fuzz-{}.glb", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let selector = puppetry_core::ClipSelector::parse("0");
    if let Ok(clip) = puppetry_core::load_gltf_clip(&path, &selector, 30.0) {
        for f in &clip.frames {
            assert!(f.translations.iter().flatten().all(|v| v.is_finite()));
        }
    }
});
