//! Headless trials: the same simulation as the windowed games (rapier, the glove pipeline, the puppetry
//! controller), with no window, stepped at a fixed 60 Hz as fast as the machine allows. For tests, benchmarks,
//! evaluation sessions run by bots, and re-running a recorded trial.

use crate::choice::LauncherChoice;
use crate::controls::GloveLog;
use crate::game::{Trial, TrialInfo, TrialPhase};
use crate::level::Level;
use crate::setup::PlayerSetup;
pub use crate::trial_files::HeadlessRun;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use puppetry::PuppetrySettings;
use std::time::Duration;

/// The simulation rate of headless runs.
pub const HEADLESS_HZ: f64 = 60.0;

/// How a headless app runs its systems.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HeadlessExecutor {
    /// Every schedule on the calling thread, one system after another, with one task-pool thread (the
    /// default: a headless frame is a fraction of a millisecond, and waking and parking threads every frame
    /// cost more than running systems side by side saved; docs/benchmarks.md).
    #[default]
    SingleThreaded,
    /// Bevy's multi-threaded executor and task pools sized by the machine (for comparison).
    MultiThreaded,
}

/// A headless app for one trial of `level` with `setup`.
pub fn headless_app(level: Level, setup: PlayerSetup, info: TrialInfo) -> App {
    headless_app_on(level, setup, info, HeadlessExecutor::default())
}

/// [`headless_app`] on the given executor.
pub fn headless_app_on(
    level: Level,
    setup: PlayerSetup,
    info: TrialInfo,
    executor: HeadlessExecutor,
) -> App {
    let mut app = headless_base(level, executor);
    app.insert_resource(setup).insert_resource(info);
    app.finish();
    app.cleanup();
    if executor == HeadlessExecutor::SingleThreaded {
        single_threaded(&mut app);
    }
    app
}

/// The windowed games' flow without a window ([`crate::session::SessionFlowPlugin`]): the launcher's
/// `choice`, started with [`crate::choice::LauncherRequest`]s, sessions run trial after trial, and the keys
/// (Enter, Escape) as Bevy's input reads them from keyboard messages. For tests of the flow and for rehearsing
/// a session with the bots; stepped at 60 Hz like the other headless runs, calibrations accepted as they end.
///
/// # Errors
/// When the choice's level cannot be read.
pub fn headless_flow_app(choice: LauncherChoice) -> Result<App, String> {
    let level = Level::load(&choice.level).map_err(|e| e.to_string())?;
    let mut app = headless_base(level, HeadlessExecutor::SingleThreaded);
    app.add_plugins(bevy::input::InputPlugin)
        .insert_resource(PlayerSetup::new(
            crate::setup::ControlMode::Keyboard,
            crate::character::CharacterKind::Robot,
        )?)
        .insert_resource(choice)
        .add_plugins(crate::session::SessionFlowPlugin);
    app.finish();
    app.cleanup();
    single_threaded(&mut app);
    Ok(app)
}

fn headless_base(level: Level, executor: HeadlessExecutor) -> App {
    let task_pool_options = match executor {
        HeadlessExecutor::SingleThreaded => bevy::app::TaskPoolOptions::with_num_threads(1),
        HeadlessExecutor::MultiThreaded => bevy::app::TaskPoolOptions::default(),
    };
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins.set(bevy::app::TaskPoolPlugin { task_pool_options }),
        bevy::transform::TransformPlugin,
        AssetPlugin::default(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / HEADLESS_HZ,
    )))
    .add_plugins(crate::GamesPlugins {
        level,
        puppetry: PuppetrySettings {
            auto_accept: true,
            // A trial re-run must give the same result: fit within the frame, not beside it.
            fit_off_frame: false,
            ..Default::default()
        },
    });
    app
}

/// Run every schedule of `app` on the calling thread, one system after another.
pub fn single_threaded(app: &mut App) {
    let mut schedules = app.world_mut().resource_mut::<Schedules>();
    for (_, schedule) in schedules.iter_mut() {
        schedule.set_executor(bevy::ecs::schedule::SingleThreadedExecutor::new());
    }
}

/// Run one trial to its end (goal, shot or time limit).
///
/// # Errors
/// When the trial never starts (a glove mode without a usable calibration) or does not end.
pub fn run_headless(
    level: Level,
    setup: PlayerSetup,
    info: TrialInfo,
) -> Result<HeadlessRun, String> {
    let limit = level.time_limit;
    let mut app = headless_app(level, setup, info);
    let max_frames = ((f64::from(limit) + 10.0) * HEADLESS_HZ) as u64;
    for frame in 0..max_frames {
        app.update();
        let trial = app.world().resource::<Trial>();
        if trial.phase == TrialPhase::Finished {
            break;
        }
        if frame == 10 * HEADLESS_HZ as u64 && trial.phase != TrialPhase::Running {
            return Err(
                "the trial did not start within 10 s: the glove input never became ready (no calibration?)"
                    .into(),
            );
        }
    }
    let world = app.world_mut();
    let path = std::mem::take(&mut world.resource_mut::<Trial>().path);
    let result = world
        .resource::<Trial>()
        .result
        .clone()
        .ok_or("the trial did not end (this is a bug: the time limit should end it)")?;
    let glove = std::mem::take(&mut world.resource_mut::<GloveLog>().0);
    Ok(HeadlessRun {
        result,
        glove,
        path,
    })
}
