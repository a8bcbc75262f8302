//! Run the controller of the CMU walk's calibration (31 joints) over a 20 s mimic recording, N updates in all
//! (default 200 000), and print the time per update: for profiling (`valgrind --tool=callgrind`, `perf record`)
//! beside the criterion benchmark. `--plant` turns the feet's planting on.
#![allow(missing_docs)]
use puppetry_core::analysis::analyse_clip;
use puppetry_core::looping::make_loop;
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{Controller, calibrate, load_bvh};

fn main() {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let plant = args.iter().any(|a| a == "--plant");
    let n: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(200_000);
    let raw = load_bvh(path, Default::default()).unwrap();
    let a = analyse_clip(&raw, &Default::default()).unwrap();
    let clip = make_loop(&raw, &a).unwrap().clip;
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    let rec = synthesize_mimic(&clip, &a, &MimicSettings::default()).unwrap();
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let mut ctl = Controller::new(cal);
    ctl.set_foot_planting(plant);
    let t = std::time::Instant::now();
    let mut sum = 0.0;
    for i in 0..n {
        sum += ctl.update(&rec.samples[i % rec.samples.len()]).speed;
    }
    std::hint::black_box(sum);
    println!(
        "{:.0} ns per update ({n} updates, feet planted: {plant})",
        t.elapsed().as_secs_f64() * 1e9 / n as f64
    );
}
