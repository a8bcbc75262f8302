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

/// Rehearse an evaluation session with the bots (`input`: [`crate::choice::InputChoice::Bot`]) or simulated
/// participants ([`crate::choice::InputChoice::ParticipantBot`]), without a window, through the window's own flow
/// ([`headless_flow_app`]: the same state machine, trial order, practices, seeds and files): each participant
/// with trials left is started as the launcher's "Start session" starts one, and Enter is pressed on every
/// between-trials panel, as an evaluator would. `results` replaces the session's results file. `on_result`
/// gets each timed trial's result as it is saved. Returns the number of timed trials run.
///
/// # Errors
/// The session, its level or its results file cannot be read, or a trial cannot start.
pub fn rehearse_session(
    file: &std::path::Path,
    character: crate::character::CharacterKind,
    input: crate::choice::InputChoice,
    results: Option<std::path::PathBuf>,
    mut on_result: impl FnMut(&crate::game::TrialResult),
) -> Result<usize, String> {
    use crate::choice::LauncherRequest;
    use crate::evaluation::Session;
    use crate::session::{Screen, SessionRun};
    let session = Session::load(file).map_err(|e| e.to_string())?;
    let level = Level::load(session.level_path(file)).map_err(|e| e.to_string())?;
    let results_path = results
        .clone()
        .unwrap_or_else(|| Session::resolve(file, &session.results));
    // Enough frames for every trial at its time limit (a practice at its length), and a margin.
    let per_trial = f64::from(level.time_limit.max(session.practice_seconds)) + 30.0;
    let mut run = 0;
    for (index, participant) in session.participants.iter().enumerate() {
        let done = crate::evaluation::read_results_if_any(&results_path)
            .map_err(|e| e.to_string())?
            .rows;
        let pending = session.pending(&done);
        let left = pending
            .iter()
            .filter(|t| &t.participant == participant)
            .count();
        if left == 0 {
            continue;
        }
        let choice = LauncherChoice {
            session: file.display().to_string(),
            participant: index,
            input,
            character,
            session_results: results.clone(),
            skip_questionnaires: true,
            ..Default::default()
        };
        let mut app = headless_flow_app(choice)?;
        app.update();
        app.world_mut().insert_resource(LauncherRequest::Session);
        app.update();
        let mut seen = 0;
        let max_frames = (per_trial * (left as f64 + 1.0) * HEADLESS_HZ) as u64;
        for _ in 0..max_frames {
            if let Some(e) = app.world().resource::<LauncherChoice>().error.clone() {
                return Err(e);
            }
            if let Some(flow) = app.world().get_resource::<SessionRun>() {
                for r in &flow.results()[seen..] {
                    on_result(r);
                    run += 1;
                }
                seen = flow.results().len();
            }
            match app.world().resource::<State<Screen>>().get() {
                Screen::Between(_) => press_enter(&mut app),
                Screen::Launcher => break,
                Screen::Playing => app.update(),
                Screen::Questionnaire => {
                    return Err("a rehearsal does not answer questionnaires (this is a bug)".into());
                }
            }
        }
        if *app.world().resource::<State<Screen>>().get() != Screen::Launcher {
            return Err(format!(
                "the session for {participant} did not end within {max_frames} frames"
            ));
        }
    }
    Ok(run)
}

/// Press and release Enter over two frames, as a player does.
fn press_enter(app: &mut App) {
    use bevy::input::ButtonState;
    use bevy::input::keyboard::{Key, KeyboardInput};
    for state in [ButtonState::Pressed, ButtonState::Released] {
        app.world_mut().write_message(KeyboardInput {
            key_code: KeyCode::Enter,
            logical_key: Key::Enter,
            state,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        });
        app.update();
    }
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
    let collisions = std::mem::take(&mut world.resource_mut::<Trial>().collision_marks);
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
        collisions,
    })
}
