//! Headless trials of the bundled levels with the bots.

use glove_games::controls::{CharacterKind, ControlMode, GloveBotSettings, PlayerSetup};
use glove_games::game::{TrialInfo, TrialResult};
use glove_games::headless::{HeadlessRun, run_headless, save_trial};
use glove_games::level::{GameKind, Level};
use std::sync::Arc;

fn level(game: GameKind) -> Level {
    Level::load(game.default_level()).unwrap()
}

fn glove_bot(seed: u64) -> ControlMode {
    ControlMode::GloveBot(GloveBotSettings {
        seed,
        ..Default::default()
    })
}

fn run(game: GameKind, mode: ControlMode) -> HeadlessRun {
    let setup = PlayerSetup::prepared(mode, CharacterKind::Robot).unwrap();
    let info = TrialInfo {
        input: setup.mode.name().into(),
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let run = run_headless(level(game), setup, info).unwrap();
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} {}: {:?} ({:.1} s simulated in {wall:.1} s, {:.0}x real time)",
        game.name(),
        run.result.input,
        run.result,
        run.result.time_s,
        run.result.time_s / wall
    );
    run
}

fn same_outcome(a: &TrialResult, b: &TrialResult) {
    assert_eq!(
        (a.time_s, a.collisions, a.frames, a.reached_goal),
        (b.time_s, b.collisions, b.frames, b.reached_goal)
    );
}

#[test]
fn the_glove_bot_runs_the_maze_deterministically() {
    let a = run(GameKind::Maze, glove_bot(1));
    assert!(a.result.reached_goal, "{:?}", a.result);
    assert!(!a.result.timed_out);
    // The maze is about 75 m of corridor; the bot walks at about 1.2 m/s.
    assert!((30.0..150.0).contains(&a.result.time_s), "{:?}", a.result);
    assert!(!a.glove.is_empty() && !a.path.is_empty());
    let b = run(GameKind::Maze, glove_bot(1));
    same_outcome(&a.result, &b.result);
    assert_eq!(a.path, b.path, "the same seed gives the same path");
}

#[test]
fn the_keyboard_bot_runs_the_maze() {
    let r = run(GameKind::Maze, ControlMode::KeyboardBot).result;
    assert!(r.reached_goal, "{r:?}");
    assert_eq!(r.input, "keyboard-bot");
}

#[test]
fn a_saved_glove_trial_replays_to_the_same_result() {
    let first = run(GameKind::Maze, glove_bot(3));
    let dir = std::env::temp_dir().join(format!("gp-replay-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let setup = PlayerSetup::prepared(glove_bot(3), CharacterKind::Robot).unwrap();
    let files = save_trial(&dir, "t", &first, setup.calibration.as_deref()).unwrap();
    let rec = glove_device::Recording::load(files.glove.as_ref().unwrap()).unwrap();
    let cal = puppetry_core::Calibration::load(files.calibration.as_ref().unwrap()).unwrap();
    let mut replay =
        PlayerSetup::prepared(ControlMode::Replay(Arc::new(rec)), CharacterKind::Robot).unwrap();
    replay.calibration = Some(Arc::new(cal));
    let again = run_headless(level(GameKind::Maze), replay, TrialInfo::default()).unwrap();
    same_outcome(&first.result, &again.result);
    let path = std::fs::read_to_string(&files.path).unwrap();
    assert!(path.starts_with("time_s,x,lift,z"));
    assert_eq!(path.lines().count(), first.path.len() + 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_hop_bot_clears_the_obstacles_when_it_hops_on_time() {
    let on_time = run(GameKind::Hop, glove_bot(1)).result;
    assert!(on_time.reached_goal, "{on_time:?}");
    assert_eq!(on_time.obstacles_total, 6);
    assert_eq!(on_time.obstacles_cleared, 6, "{on_time:?}");
    let late = run(
        GameKind::Hop,
        ControlMode::GloveBot(GloveBotSettings {
            hop_lead: 0.42,
            ..Default::default()
        }),
    )
    .result;
    assert!(
        late.obstacles_cleared < late.obstacles_total,
        "hopping too late should touch obstacles: {late:?}"
    );
    assert!(late.collisions > 0);
    assert!(late.reached_goal, "it gets over on a second try: {late:?}");
    let keys = run(GameKind::Hop, ControlMode::KeyboardBot).result;
    assert_eq!(keys.obstacles_cleared, keys.obstacles_total, "{keys:?}");
}

#[test]
fn both_bots_zigzag_and_hit_the_target() {
    for mode in [glove_bot(1), ControlMode::KeyboardBot] {
        let r = run(GameKind::Zigzag, mode).result;
        assert_eq!(r.hit, Some(true), "{r:?}");
        assert!(r.reached_goal);
    }
}

#[test]
fn a_glove_mode_without_a_calibration_or_glove_never_starts_and_says_so() {
    let setup = PlayerSetup::new(ControlMode::Glove, CharacterKind::Robot);
    let e = run_headless(level(GameKind::Maze), setup, TrialInfo::default()).unwrap_err();
    assert!(e.contains("never became ready"), "{e}");
}

/// The glove is unplugged mid-trial: the character stops, the clock waits, and both go on when it is back.
#[test]
fn a_glove_lost_mid_trial_pauses_the_clock_until_it_returns() {
    use glove_games::controls::{BOT_GLOVE, BotGlove};
    use glove_games::game::{LOST_MESSAGE, Trial, TrialPhase};
    use glove_input::RawGloveEvent;
    let setup = PlayerSetup::prepared(glove_bot(1), CharacterKind::Robot).unwrap();
    let (rec, period) = (
        setup.mimicry.clone().unwrap(),
        setup.calibration.as_ref().unwrap().clip_period,
    );
    let mut app =
        glove_games::headless::headless_app(level(GameKind::Maze), setup, TrialInfo::default());
    for _ in 0..300 {
        app.update();
    }
    let trial = app.world().resource::<Trial>();
    assert_eq!(trial.phase, TrialPhase::Running);
    let t0 = trial.time;
    // Unplug: the bot stops sending and the glove disconnects.
    app.world_mut().remove_resource::<BotGlove>();
    app.world_mut()
        .resource_mut::<bevy::ecs::message::Messages<RawGloveEvent>>()
        .write(RawGloveEvent::Disconnected {
            id: BOT_GLOVE,
            reason: "unplugged".into(),
        });
    for _ in 0..60 {
        app.update();
    }
    let paused_at = app.world().resource::<Trial>().time;
    let position = app
        .world()
        .resource::<Trial>()
        .path
        .last()
        .copied()
        .unwrap();
    for _ in 0..180 {
        app.update();
    }
    let trial = app.world().resource::<Trial>();
    assert!(trial.input_lost);
    assert_eq!(trial.message.as_deref(), Some(LOST_MESSAGE));
    assert!(
        paused_at - t0 < 0.5,
        "the clock stopped within the glove timeout"
    );
    assert_eq!(trial.time, paused_at, "the clock waits for the glove");
    assert_eq!(
        trial.path.last().copied().unwrap(),
        position,
        "the character waits too"
    );
    // Plugged back in: it goes on and finishes.
    app.world_mut()
        .insert_resource(BotGlove::mimic(rec.clone(), period));
    for _ in 0..(200 * 60) {
        app.update();
        if app.world().resource::<Trial>().phase == TrialPhase::Finished {
            break;
        }
    }
    let trial = app.world().resource::<Trial>();
    assert!(!trial.input_lost && trial.message.is_none());
    let result = trial.result.clone().unwrap();
    assert!(result.reached_goal, "{result:?}");
}
