//! The calibration stage's frames: a whole stage headless (`MinimalPlugins`, frames as fast as they come) with
//! a realistic simulated player fed sample by sample (the CMU walk `02_01.bvh` cut into its loop, a 1 s
//! countdown, eight gait cycles of recording, the fit, then control). Criterion measures, per stage, the longest
//! frame after the first (the first builds the schedules) with the fit off the frame (the default) and within
//! it, and the fit's wall time off the frame. Goal: no frame over 20 ms.
//!
//! `cargo bench --workspace --bench stage` (with `--workspace`, so that the release build shares the games'
//! Bevy features). Figures are in docs/benchmarks.md.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use glove_input::{GloveInputPlugin, mock};
use puppetry::StageStep;
use puppetry::prelude::*;
use puppetry_core::tools::player::{PlayerSettings, play};
use std::sync::Arc;
use std::time::{Duration, Instant};

const DT: f64 = 1.0 / 60.0;

/// What one whole stage took.
struct Run {
    frames: usize,
    longest: Duration,
    longest_while_fitting: Duration,
    fit: Duration,
    median: Duration,
}

fn stage(
    clip: &Arc<puppetry_core::Clip>,
    samples: &[glove_device::GloveSample],
    off_frame: bool,
) -> Run {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        bevy::asset::AssetPlugin::default(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        DT,
    )))
    .add_plugins(GloveInputPlugin::empty())
    .add_plugins(PuppetryPlugin {
        settings: PuppetrySettings {
            countdown: 1.0,
            record_cycles: 8.0,
            auto_accept: true,
            fit_off_frame: off_frame,
            ..Default::default()
        },
    });
    app.finish();
    let puppet = {
        let world = app.world_mut();
        let root = puppetry::spawn_puppet(&mut world.commands(), clip.clone());
        world.flush();
        root
    };
    mock::connect(app.world_mut(), 0);
    let (mut times, mut fitting_times) = (Vec::new(), Vec::new());
    let (mut fit_start, mut fit) = (None, Duration::ZERO);
    for (i, s) in samples.iter().cycle().enumerate().take(samples.len() * 3) {
        let mut s = *s;
        s.time = i as f64 * DT;
        mock::push_sample(app.world_mut(), 0, s);
        let recording = matches!(
            app.world().get::<PuppetMode>(puppet),
            Some(PuppetMode::Calibrating(st)) if matches!(st.step, StageStep::Recording(_))
        );
        let t0 = Instant::now();
        app.update();
        let took = t0.elapsed();
        times.push(took);
        let mode = app.world().get::<PuppetMode>(puppet).unwrap();
        let fitting = matches!(mode, PuppetMode::Calibrating(st) if st.step == StageStep::Fitting);
        // The fit starts in the frame that ends the recording (and runs within it, when not off the frame).
        if recording
            && !matches!(mode, PuppetMode::Calibrating(st) if matches!(st.step, StageStep::Recording(_)))
        {
            fit_start = Some(t0);
        }
        if fitting {
            fitting_times.push(took);
        }
        if let (Some(start), PuppetMode::Controlling(_)) = (fit_start, mode) {
            fit = start.elapsed();
            break;
        }
    }
    assert!(
        matches!(
            app.world().get::<PuppetMode>(puppet),
            Some(PuppetMode::Controlling(_))
        ),
        "the stage did not end in control"
    );
    // The first frame builds the schedules and starts the plugins: it is the app's start, not the stage's.
    let mut sorted = times[1..].to_vec();
    sorted.sort();
    Run {
        frames: times.len(),
        longest: *sorted.last().unwrap(),
        longest_while_fitting: fitting_times.iter().copied().max().unwrap_or_default(),
        fit,
        median: sorted[sorted.len() / 2],
    }
}

fn stage_frames(c: &mut Criterion) {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let clip = puppetry_core::load_bvh(&path, Default::default()).expect("a BVH clip");
    let reference = puppetry_core::prepare_reference(clip, Default::default(), &Default::default())
        .expect("a clip that loops or can be cut into a loop");
    let take = play(
        &reference.clip,
        &reference.analysis,
        &PlayerSettings {
            seconds: 30.0,
            rate_hz: 60.0,
            ..Default::default()
        },
    )
    .expect("the realistic player plays the clip");
    let clip = Arc::new(reference.clip);
    let samples = take.recording.samples;
    let mut g = c.benchmark_group("calibration stage, 02_01, realistic player");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .measurement_time(Duration::from_millis(300));
    // Each iteration is a whole stage; what is reported for it is one figure of that stage.
    let per_stage = |off_frame: bool, figure: fn(&Run) -> Duration| {
        let clip = clip.clone();
        let samples = samples.clone();
        move |iters: u64| {
            (0..iters)
                .map(|_| {
                    let run = stage(&clip, &samples, off_frame);
                    assert!(run.frames > 500, "a whole stage");
                    figure(&run)
                })
                .sum::<Duration>()
        }
    };
    g.bench_function("longest frame, fit off the frame", |b| {
        b.iter_custom(per_stage(true, |r| r.longest))
    });
    g.bench_function("longest frame while fitting, fit off the frame", |b| {
        b.iter_custom(per_stage(true, |r| r.longest_while_fitting))
    });
    g.bench_function("median frame, fit off the frame", |b| {
        b.iter_custom(per_stage(true, |r| r.median))
    });
    g.bench_function("fit wall time, off the frame", |b| {
        b.iter_custom(per_stage(true, |r| r.fit))
    });
    g.bench_function("longest frame, fit within the frame", |b| {
        b.iter_custom(per_stage(false, |r| r.longest))
    });
    g.finish();
}

criterion_group!(benches, stage_frames);
criterion_main!(benches);
