//! Calibrate the CMU take's loop against a mimic recording of N seconds (default 600), and print the time per
//! calibration: for profiling (`perf record`) beside the criterion benchmark.
#![allow(missing_docs)]
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{PrepareOptions, calibrate_reference, load_bvh, prepare_reference};

fn main() {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let raw = load_bvh(path, Default::default()).unwrap();
    let r = prepare_reference(raw, PrepareOptions::default(), &Default::default()).unwrap();
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(600.0);
    let rec = synthesize_mimic(
        &r.clip,
        &r.analysis,
        &MimicSettings {
            seconds,
            ..Default::default()
        },
    )
    .unwrap();
    let t = std::time::Instant::now();
    let n = if seconds < 60.0 { 50 } else { 3 };
    for _ in 0..n {
        std::hint::black_box(calibrate_reference(&r, &rec, &Default::default()).unwrap());
    }
    println!(
        "{:.1} ms per calibration of a {seconds} s recording",
        t.elapsed().as_secs_f64() * 1000.0 / n as f64
    );
}
