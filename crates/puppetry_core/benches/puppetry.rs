//! Benchmarks: calibration time for a 20 s recording against the CMU walk, controller time per frame for the
//! 31-joint CMU skeleton (a walk, and a hop from the wrist with its turns carried or not), and the memory a
//! calibration takes. Needs `../shared/data/mocap/`.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use criterion::{Criterion, criterion_group, criterion_main};
use puppetry_core::analysis::analyse_clip;
use puppetry_core::looping::make_loop;
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{
    CalibrationOptions, Controller, PrepareOptions, calibrate, calibrate_reference, load_bvh,
    prepare_reference,
};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let raw = load_bvh(path, Default::default()).unwrap();
    let a = analyse_clip(&raw, &Default::default()).unwrap();
    let clip = make_loop(&raw, &a).unwrap().clip;
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    let rec = synthesize_mimic(&clip, &a, &MimicSettings::default()).unwrap();
    let options = CalibrationOptions::default();
    c.bench_function("calibrate 20 s recording vs 02_01 (31 joints)", |b| {
        b.iter(|| calibrate(black_box(&clip), black_box(&rec), &options).unwrap())
    });
    // Linear in the recording's length: 20 s and 10 minutes against the prepared reference (the take's loop
    // cut once, as the stage and the CLI do).
    let reference =
        prepare_reference(raw.clone(), PrepareOptions::default(), &Default::default()).unwrap();
    for seconds in [20.0, 600.0] {
        let rec = synthesize_mimic(
            &reference.clip,
            &reference.analysis,
            &MimicSettings {
                seconds,
                ..Default::default()
            },
        )
        .unwrap();
        let mut group = c.benchmark_group("calibrate_reference vs 02_01 take");
        group.sample_size(10);
        group.bench_function(format!("{seconds:.0} s recording"), |b| {
            b.iter(|| {
                calibrate_reference(black_box(&reference), black_box(&rec), &options).unwrap()
            })
        });
        group.finish();
    }
    // A take of many cycles: the loop's length is chosen by the self-check of each candidate (four mimicries
    // calibrated), once per clip at preparation.
    let long = puppetry_core::tools::author::walked_on(
        &reference.clip,
        reference.analysis.body.travel_joint,
        9,
    );
    let mut group = c.benchmark_group("prepare_reference");
    group.sample_size(10);
    group.bench_function(
        "a take of 9 cycles of the 02_01 loop (loop length chosen)",
        |b| {
            b.iter(|| {
                prepare_reference(
                    black_box(long.clone()),
                    PrepareOptions::default(),
                    &Default::default(),
                )
                .unwrap()
            })
        },
    );
    group.finish();
    let cal = calibrate(&clip, &rec, &options).unwrap();
    println!(
        "calibration memory: {} bytes on the heap, {} bytes as RON",
        cal.heap_bytes(),
        cal.to_ron().expect("RON").len()
    );
    let mut planted = Controller::new(cal.clone());
    planted.set_foot_planting(true);
    let mut ctl = Controller::new(cal);
    println!(
        "compiled mapping: {} bytes on the heap (shared by the controllers of one calibration)",
        ctl.compiled().heap_bytes()
    );
    let mut i = 0;
    c.bench_function("controller update, 31-joint CMU skeleton", |b| {
        b.iter(|| {
            let s = &rec.samples[i % rec.samples.len()];
            i += 1;
            black_box(ctl.update(black_box(s)).speed)
        })
    });
    let mut i = 0;
    c.bench_function(
        "controller update, feet planted, 31-joint CMU skeleton",
        |b| {
            b.iter(|| {
                let s = &rec.samples[i % rec.samples.len()];
                i += 1;
                black_box(planted.update(black_box(s)).speed)
            })
        },
    );
    hop_controllers(c);
}

/// The controller on a hop mimicked with the wrist (CMU 01_01's jumps, 31 joints, nearly every coordinate per
/// bend), with the turns carried and not: the carry's cost per frame.
fn hop_controllers(c: &mut Criterion) {
    let Some(path) = puppetry_testdata::mocap("01_01.bvh") else {
        return;
    };
    let raw = load_bvh(path, Default::default()).unwrap();
    let reference = prepare_reference(raw, PrepareOptions::default(), &Default::default()).unwrap();
    let settings = MimicSettings {
        wrist: true,
        ..Default::default()
    };
    let rec = synthesize_mimic(&reference.clip, &reference.analysis, &settings).unwrap();
    let cal = calibrate_reference(&reference, &rec, &CalibrationOptions::default()).unwrap();
    for carry in [false, true] {
        let mut cal = cal.clone();
        cal.settings.carry_turns = carry;
        let mut ctl = Controller::new(cal);
        let mut i = 0;
        let name = if carry {
            "turns carried"
        } else {
            "turns not carried"
        };
        c.bench_function(
            &format!("controller update, CMU 01_01 hop from the wrist, {name}"),
            |b| {
                b.iter(|| {
                    let s = &rec.samples[i % rec.samples.len()];
                    i += 1;
                    black_box(ctl.update(black_box(s)).speed)
                })
            },
        );
    }
}

criterion_group!(group, benches);
criterion_main!(group);
