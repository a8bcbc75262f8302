//! How long the frames of a whole calibration stage take, with the fit off the frame (the default) and within
//! it: a headless app (`MinimalPlugins`), a realistic simulated player fed sample by sample, the countdown,
//! eight gait cycles of recording, the fit, and control. Prints the fit's wall time and the longest frame.
//!
//! ```sh
//! cargo run --release --example stage_frame_times -- [CLIP.bvh]   # default ../shared/data/mocap/02_01.bvh
//! ```

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use glove_input::{GloveInputPlugin, mock};
use puppetry::StageStep;
use puppetry::prelude::*;
use puppetry_core::player::{PlayerSettings, play};
use std::sync::Arc;
use std::time::{Duration, Instant};

const DT: f64 = 1.0 / 60.0;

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
    let mut last_step = String::new();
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
        let step = match mode {
            PuppetMode::Starting => "starting".to_owned(),
            PuppetMode::Calibrating(st) => format!("{:?}", st.step).chars().take(12).collect(),
            PuppetMode::Controlling(_) => "controlling".to_owned(),
        };
        let kind: String = step.chars().take_while(|c| c.is_alphabetic()).collect();
        if kind != last_step {
            println!("  frame {i}: {step}");
            last_step = kind;
        }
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

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/data/mocap/02_01.bvh".into());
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
    println!("{path}: stage of 1 s countdown + 8 gait cycles, realistic player at 60 Hz");
    println!(
        "| fit | frames | median frame | longest frame | longest frame while fitting | fit, wall |"
    );
    println!("|---|---|---|---|---|---|");
    let runs: Vec<(bool, Run)> = [true, false]
        .into_iter()
        .map(|off| (off, stage(&clip, &take.recording.samples, off)))
        .collect();
    for (off_frame, r) in runs {
        println!(
            "| {} | {} | {:.2} ms | {:.1} ms | {:.1} ms | {:.0} ms |",
            if off_frame {
                "off the frame (AsyncComputeTaskPool)"
            } else {
                "within the frame"
            },
            r.frames,
            r.median.as_secs_f64() * 1e3,
            r.longest.as_secs_f64() * 1e3,
            r.longest_while_fitting.as_secs_f64() * 1e3,
            r.fit.as_secs_f64() * 1e3
        );
    }
}
