//! Any bytes as a glove recording: an error, or samples that calibrate (or fail to) without a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn walk() -> &'static puppetry_core::Clip {
    static WALK: OnceLock<puppetry_core::Clip> = OnceLock::new();
    WALK.get_or_init(|| puppetry_core::tools::author::biped_walk(30.0))
}

fuzz_target!(|data: &[u8]| {
    let Ok(rec) = glove_device::Recording::read(data, std::path::Path::new("fuzz.csv")) else {
        return;
    };
    if let Ok(cal) = puppetry_core::calibrate(walk(), &rec, &Default::default()) {
        cal.validate().expect("a fitted calibration is valid");
    }
});
