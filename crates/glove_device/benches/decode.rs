//! P5 report decoding rate: decode alone, and decode plus the wrist tracker (four LEDs, pose estimation); and
//! an OpenGloves (LucidGloves) line assembled and decoded.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use glove_device::opengloves::{AnalogRange, Assembled, Decoder, LineAssembler};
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

    // A LucidGloves line as the firmware sends it (alpha encoding, AVR range, two flags), assembled from the
    // bytes a port hands out and decoded into a sample.
    let mut g = c.benchmark_group("opengloves");
    let line = b"A102B811C233D921E920F700G512P0HJ\n";
    g.throughput(Throughput::Bytes(line.len() as u64));
    let mut decoder = Decoder::new(AnalogRange::Detect);
    let mut assembler = LineAssembler::new();
    g.bench_function("assemble + decode alpha line", |b| {
        b.iter(|| {
            let mut out = None;
            assembler.push(black_box(line), |piece| {
                if let Assembled::Line(l) = piece {
                    out = decoder.decode(l, 1.0).ok();
                }
            });
            black_box(out)
        })
    });
    let legacy = b"102&811&233&921&920&700&512&1&0&1&0&0&0";
    g.bench_function("decode legacy line", |b| {
        b.iter(|| black_box(decoder.decode(black_box(legacy), 1.0).ok()))
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
