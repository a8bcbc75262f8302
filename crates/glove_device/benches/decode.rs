//! P5 report decoding rate: decode alone, and decode plus the wrist tracker (four LEDs, pose estimation).
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use glove_device::p5::{P5Tracker, decode_input_report, encode_input_report, parse_hex};
use glove_device::rigid::from_yaw_pitch_roll;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let vector =
        parse_hex("01 29 47 A8 C8 53 FF F1 93 9C 7F C0 00 00 00 00 00 00 00 00 00 00 00 00")
            .unwrap();
    let mut g = c.benchmark_group("p5");
    g.throughput(Throughput::Elements(1));
    g.bench_function("decode input report", |b| {
        b.iter(|| decode_input_report(black_box(&vector)).unwrap())
    });

    // A report with four tracked LEDs, so the tracker triangulates and estimates orientation.
    let mut tracker = P5Tracker::default();
    let rot = from_yaw_pitch_roll(0.3, -0.1, 0.05);
    let slots = tracker.led_slots_for_pose(&rot, DVec3::new(0.02, 0.01, 0.35), &[3, 4, 5, 0]);
    let tracked = encode_input_report([10, 20, 30, 40, 50], 0, &slots);
    let mut t = 0.0;
    g.bench_function("decode + track 4 LEDs", |b| {
        b.iter(|| {
            t += 1.0 / 60.0;
            let r = decode_input_report(black_box(&tracked)).unwrap();
            black_box(tracker.process(&r, t))
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
