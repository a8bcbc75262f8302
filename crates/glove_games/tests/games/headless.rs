//! Headless trials of the bundled levels with the bots.

use bevy::math::Vec3;
use glove_games::character::CharacterKind;
use glove_games::game::{TrialInfo, TrialResult};
use glove_games::headless::{HeadlessRun, run_headless};
use glove_games::level::{GameKind, Level};
use glove_games::setup::GloveBotSettings;
use glove_games::setup::{ControlMode, PlayerSetup};
use glove_games::trial_files::save_trial;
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

/// The games' default character, RobotExpressive, which these tests test: `None` (the test skips, and says so)
/// when the shared motion capture is missing outside CI; under CI its absence fails the test. A test never
/// swaps in another character.
pub(crate) fn character() -> Option<CharacterKind> {
    puppetry_testdata::mocap("RobotExpressive.glb").map(|_| CharacterKind::Expressive)
}

fn run_as(character: CharacterKind, game: GameKind, mode: ControlMode) -> HeadlessRun {
    let setup = PlayerSetup::prepared(mode, character).unwrap();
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
    let Some(character) = character() else { return };
    let a = run_as(character, GameKind::Maze, glove_bot(1));
    assert!(a.result.reached_goal, "{:?}", a.result);
    assert!(!a.result.timed_out);
    // The maze is about 75 m of corridor; the bot walks at about 1.2 m/s.
    assert!((30.0..150.0).contains(&a.result.time_s), "{:?}", a.result);
    assert!(!a.glove.is_empty() && !a.path.is_empty());
    let b = run_as(character, GameKind::Maze, glove_bot(1));
    same_outcome(&a.result, &b.result);
    assert_eq!(a.path, b.path, "the same seed gives the same path");
}

#[test]
fn the_keyboard_bot_runs_the_maze() {
    let Some(character) = character() else { return };
    let r = run_as(character, GameKind::Maze, ControlMode::KeyboardBot).result;
    assert!(r.reached_goal, "{r:?}");
    assert_eq!(r.input, "keyboard-bot");
}

#[test]
fn a_saved_glove_trial_replays_to_the_same_result() {
    let Some(character) = character() else { return };
    let first = run_as(character, GameKind::Maze, glove_bot(3));
    let dir = std::env::temp_dir().join(format!("gp-replay-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let setup = PlayerSetup::prepared(glove_bot(3), character).unwrap();
    let files = save_trial(&dir, "t", &first, setup.calibration.as_deref()).unwrap();
    let rec = glove_device::Recording::load(files.glove.as_ref().unwrap()).unwrap();
    let cal = puppetry_core::Profile::load(files.calibration.as_ref().unwrap()).unwrap();
    assert_eq!(
        cal.calibrations.len(),
        setup.clips.all().len(),
        "every clip's calibration is saved with the trial"
    );
    let mut replay = PlayerSetup::prepared(ControlMode::Replay(Arc::new(rec)), character).unwrap();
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
    let Some(character) = character() else { return };
    let on_time = run_as(character, GameKind::Hop, glove_bot(1)).result;
    assert!(on_time.reached_goal, "{on_time:?}");
    assert_eq!(on_time.obstacles_total, 6);
    assert_eq!(on_time.obstacles_cleared, 6, "{on_time:?}");
    let late = run_as(
        character,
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
    let keys = run_as(character, GameKind::Hop, ControlMode::KeyboardBot).result;
    assert_eq!(keys.obstacles_cleared, keys.obstacles_total, "{keys:?}");
}

#[test]
fn both_bots_zigzag_and_hit_the_target() {
    let Some(character) = character() else { return };
    for mode in [glove_bot(1), ControlMode::KeyboardBot] {
        let r = run_as(character, GameKind::Zigzag, mode).result;
        assert_eq!(r.hit, Some(true), "{r:?}");
        assert!(r.reached_goal);
    }
}

#[test]
fn a_glove_mode_without_a_calibration_or_glove_never_starts_and_says_so() {
    let setup = PlayerSetup::new(ControlMode::Glove, CharacterKind::Robot).unwrap();
    let e = run_headless(level(GameKind::Maze), setup, TrialInfo::default()).unwrap_err();
    assert!(e.contains("never became ready"), "{e}");
}

/// The glove is unplugged mid-trial: the character stops, the clock waits, and both go on when it is back.
#[test]
fn a_glove_lost_mid_trial_pauses_the_clock_until_it_returns() {
    use glove_games::game::{LOST_MESSAGE, Trial, TrialPhase};
    use glove_input::BotGloveSource;
    use glove_input::RawGloveEvent;
    let Some(character) = character() else { return };
    let setup = PlayerSetup::prepared(glove_bot(1), character).unwrap();
    let (rec, period) = (
        setup.mimicry.clone().unwrap(),
        setup.walk_calibration().unwrap().clip_period,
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
    app.world_mut().remove_resource::<BotGloveSource>();
    app.world_mut()
        .resource_mut::<bevy::ecs::message::Messages<RawGloveEvent>>()
        .write(RawGloveEvent::Disconnected {
            id: BotGloveSource::ID,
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
        .insert_resource(BotGloveSource::new((*rec).clone(), period));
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

/// Where a character's feet are in the world each frame of a headless glove-bot trial (`frames` frames of
/// running), by joint name, with the character's speed.
fn feet_in_the_world(
    character: CharacterKind,
    feet: [&str; 2],
    frames: usize,
) -> (Vec<[Vec3; 2]>, Vec<f32>, Vec<Vec3>) {
    use bevy::prelude::*;
    use glove_games::game::{CharacterMotion, PlayerCharacter, Trial, TrialPhase};
    let setup = PlayerSetup::prepared(glove_bot(1), character).unwrap();
    let mut app =
        glove_games::headless::headless_app(level(GameKind::Maze), setup, TrialInfo::default());
    let (mut positions, mut speeds, mut centres) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..(frames + 600) {
        app.update();
        let world = app.world_mut();
        if world.resource::<Trial>().phase != TrialPhase::Running {
            continue;
        }
        let (speed, centre) = world
            .query_filtered::<(&CharacterMotion, &GlobalTransform), With<PlayerCharacter>>()
            .single(world)
            .map(|(m, tf)| (m.speed, tf.translation()))
            .unwrap();
        centres.push(centre);
        let mut found = [None; 2];
        for (name, tf) in world.query::<(&Name, &GlobalTransform)>().iter(world) {
            if let Some(k) = feet.iter().position(|f| *f == name.as_str()) {
                found[k] = Some(tf.translation());
            }
        }
        positions.push(found.map(|f| f.expect("both feet are in the character's skeleton")));
        speeds.push(speed);
        if positions.len() == frames {
            break;
        }
    }
    (positions, speeds, centres)
}

/// How fast a foot slides while it is down, as a share of the character's speed. The feet's positions are
/// first smoothed over 5 frames (83 ms), so that the frame-to-frame jitter of a noisy 6-bit glove is not
/// counted as sliding. A walk always has a foot on the ground, so each frame the slower of the two feet is the
/// standing one (whichever joint is lower: an ankle rises as the heel lifts); its mean horizontal speed in the
/// world is compared with the character's mean speed. A planted foot gives 0, feet carried along with the
/// body 1.
fn slide_ratio(positions: &[[Vec3; 2]], speeds: &[f32], dt: f32) -> f32 {
    let smooth: Vec<[Vec3; 2]> = positions
        .windows(5)
        .map(|w| std::array::from_fn(|k| w.iter().map(|p| p[k]).sum::<Vec3>() / w.len() as f32))
        .collect();
    let slide: Vec<f32> = smooth
        .windows(2)
        .map(|w| {
            let v = |k: usize| (w[1][k] - w[0][k]).with_y(0.0).length() / dt;
            v(0).min(v(1))
        })
        .collect();
    let foot = slide.iter().sum::<f32>() / slide.len().max(1) as f32;
    let body = speeds.iter().sum::<f32>() / speeds.len().max(1) as f32;
    assert!(body > 0.3, "the character walked ({body} m/s)");
    foot / body
}

/// [`slide_ratio`] and [`jitter`] of the clip itself, played with its own root motion (or, walking in place,
/// on a treadmill at the speed the puppet's calibration gives it): what a perfect puppet would score.
fn clip_feet(clip: &puppetry_core::Clip, feet: [&str; 2], speed: f64) -> (f32, f32) {
    let idx = feet.map(|f| clip.skeleton.find(f).unwrap());
    let travels = glove_games::character::clip_speed(clip) != 1.0;
    let mut pose = clip.frames[0].clone();
    let dt = 1.0 / 60.0;
    let mut positions = Vec::new();
    for f in 0..240 {
        let t = f as f64 * dt;
        clip.sample(t, true, &mut pose);
        let (pos, _) = puppetry_core::skeleton::forward_kinematics(&clip.skeleton, &pose);
        // Unwrap the loop's root travel; a clip in place moves on a treadmill.
        let cycles = (t / clip.duration()).floor();
        let shift = if travels {
            let first = clip.frames[0].translations[0];
            let last = clip.frames.last().unwrap().translations[0];
            let per_loop =
                (last[2] - first[2]) * clip.frames.len() as f64 / (clip.frames.len() - 1) as f64;
            cycles * per_loop
        } else {
            speed * t
        };
        positions.push(
            idx.map(|j| Vec3::new(pos[j].x as f32, pos[j].y as f32, (pos[j].z + shift) as f32)),
        );
    }
    let body = if travels {
        glove_games::character::clip_speed(clip)
    } else {
        speed
    };
    (
        slide_ratio(&positions, &vec![body as f32; positions.len()], dt as f32),
        jitter(&positions),
    )
}

/// The feet's frame-to-frame jitter, metres: the RMS distance of each foot from the mean of it and its two
/// neighbouring frames.
fn jitter(positions: &[[Vec3; 2]]) -> f32 {
    let d: Vec<f32> = positions
        .windows(3)
        .flat_map(|w| (0..2).map(move |k| (w[1][k] - (w[0][k] + w[1][k] + w[2][k]) / 3.0).length()))
        .collect();
    (d.iter().map(|x| x * x).sum::<f32>() / d.len().max(1) as f32).sqrt()
}

/// How far the character's model is from its capsule, metres: the mean horizontal distance from the capsule's
/// centre to the midpoint of the feet (0 when the character walks where it collides).
fn model_offset(positions: &[[Vec3; 2]], centres: &[Vec3]) -> f32 {
    let d: f32 = positions
        .iter()
        .zip(centres)
        .map(|(p, c)| ((p[0] + p[1]) * 0.5 - *c).with_y(0.0).length())
        .sum();
    d / positions.len().max(1) as f32
}

/// RobotExpressive, driven by the glove bot through its walk/run/jump blend, keeps its feet on the floor while
/// it walks the maze: the standing foot moves at a small share of the body's speed (it would move at the
/// body's speed if the stride did not match the speed), the lowest foot stays at floor height, and the model
/// walks where its capsule collides. The box robot is held to the same.
#[test]
fn the_characters_feet_stay_planted_while_it_walks() {
    let dt = (1.0 / glove_games::headless::HEADLESS_HZ) as f32;
    let mut cases = vec![(CharacterKind::Robot, ["LeftFoot", "RightFoot"])];
    match character() {
        Some(c) => cases.push((c, ["FootL", "FootR"])),
        None => return,
    }
    for (who, feet) in cases {
        let (positions, speeds, centres) = feet_in_the_world(who, feet, 600);
        let ratio = slide_ratio(&positions, &speeds, dt);
        let offset = model_offset(&positions, &centres);
        let shake = jitter(&positions);
        // Of which the body (the capsule) carries little: the tremble is in the legs.
        let body_shake = jitter(&centres.iter().map(|c| [*c, *c]).collect::<Vec<_>>());
        let setup = PlayerSetup::prepared(glove_bot(1), who).unwrap();
        let cal = setup.walk_calibration().unwrap();
        let treadmill = cal.stride_length / cal.clip_period;
        let (ideal, clip_shake) = clip_feet(&setup.clip, feet, treadmill);
        let clip_shake = clip_shake * who.scale();
        let floor = positions
            .iter()
            .map(|p| p[0].y.min(p[1].y))
            .fold(f32::MAX, f32::min);
        eprintln!(
            "{who:?}: the standing foot slides at {ratio:.2} of the body's speed (the clip itself {ideal:.2}); lowest foot joint {floor:.3} m; \
             model {offset:.3} m from the capsule; feet jitter {:.1} mm RMS frame to frame (the clip itself {:.1} mm, \
             the body {:.1} mm)",
            shake * 1000.0,
            clip_shake * 1000.0,
            body_shake * 1000.0
        );
        // The 6-bit fingers' quantization steps pass the 1€ filter while a finger moves (its beta keeps the lag
        // under a sample): about a centimetre of tremble on top of the clip's own, not more.
        assert!(
            shake < clip_shake + 0.012,
            "{who:?}: the feet tremble {:.1} mm RMS frame to frame (the clip {:.1} mm)",
            shake * 1000.0,
            clip_shake * 1000.0
        );
        assert!(
            offset < 0.15,
            "{who:?}: the model walks {offset:.2} m away from its capsule"
        );
        // The ankle joint of a foot that rolls from heel to toe moves a little even in the clip: the puppet
        // must keep within 0.2 of what the clip itself does.
        assert!(
            ratio < ideal + 0.2,
            "{who:?}: the standing foot slides at {ratio:.2} of the body's speed (the clip {ideal:.2})"
        );
        assert!(
            (-0.05..0.2).contains(&floor),
            "{who:?}: the feet are on the floor (lowest foot joint at {floor:.3} m)"
        );
    }
}

/// The sounds' cues in a hop trial of the glove bot: footsteps at the cadence of the walk (two a gait cycle),
/// a bump for each counted collision, a chime at the finish.
#[test]
fn a_trial_cues_footsteps_bumps_and_a_chime() {
    use bevy::prelude::*;
    use glove_games::game::{Trial, TrialPhase};
    use glove_games::sound::SoundCue;
    #[derive(Resource, Default)]
    struct Heard(Vec<SoundCue>);
    fn listen(mut cues: MessageReader<SoundCue>, mut heard: ResMut<Heard>) {
        heard.0.extend(cues.read().copied());
    }
    let Some(character) = character() else { return };
    let setup = PlayerSetup::prepared(
        ControlMode::GloveBot(GloveBotSettings {
            // Late hops: it touches obstacles, so there are bumps to hear.
            hop_lead: 0.42,
            ..Default::default()
        }),
        character,
    )
    .unwrap();
    let period = setup.walk_calibration().unwrap().clip_period;
    let mut app =
        glove_games::headless::headless_app(level(GameKind::Hop), setup, TrialInfo::default());
    app.init_resource::<Heard>().add_systems(PostUpdate, listen);
    glove_games::headless::single_threaded(&mut app);
    for _ in 0..(120 * 60) {
        app.update();
        if app.world().resource::<Trial>().phase == TrialPhase::Finished {
            break;
        }
    }
    // One more frame hears what the last one said.
    app.update();
    let trial = app.world().resource::<Trial>();
    let result = trial.result.clone().expect("the trial ended");
    let heard = &app.world().resource::<Heard>().0;
    let steps = heard
        .iter()
        .filter(|c| matches!(c, SoundCue::Footstep { .. }))
        .count();
    let bumps = heard.iter().filter(|c| **c == SoundCue::Bump).count();
    let chimes = heard.iter().filter(|c| **c == SoundCue::Chime).count();
    let expected = 2.0 * result.time_s / period;
    eprintln!(
        "{steps} footsteps in {:.1} s (two a {period:.2} s cycle would be {expected:.0}), {bumps} bumps for {} collisions, {chimes} chimes",
        result.time_s, result.collisions
    );
    assert!(
        (steps as f64) > 0.6 * expected && (steps as f64) < 1.4 * expected,
        "{steps} footsteps, about {expected:.0} expected"
    );
    assert!(result.collisions > 0, "{result:?}");
    assert!(
        bumps >= 1 && bumps as u32 <= result.collisions,
        "{bumps} bumps"
    );
    assert_eq!(chimes, usize::from(result.reached_goal));
}

/// RobotExpressive hops over the hop track's bars with its `Jump` clip: while the glove bot's hand is up, the
/// puppet's blend gives the jump nearly all the weight, and back on the ground the walk and run have it again.
#[test]
fn robot_expressive_jumps_with_its_jump_clip_when_the_hand_is_up() {
    use glove_games::game::{Trial, TrialPhase};
    use puppetry::prelude::*;
    let Some(character) = character() else { return };
    let setup = PlayerSetup::prepared(glove_bot(1), character).unwrap();
    let mut app =
        glove_games::headless::headless_app(level(GameKind::Hop), setup, TrialInfo::default());
    let (mut hopping, mut walking) = (Vec::new(), Vec::new());
    for _ in 0..(120 * 60) {
        app.update();
        let world = app.world_mut();
        if world.resource::<Trial>().phase == TrialPhase::Finished {
            break;
        }
        let mut q = world.query::<(&PuppetMode, &LocomotionIntent)>();
        for (mode, intent) in q.iter(world) {
            if let PuppetMode::Controlling(c) = mode {
                let w = c.controller.weights();
                assert_eq!(w.len(), 3, "walk, run and jump");
                let jump = w[2];
                if intent.hop > 0.0 {
                    hopping.push(jump);
                } else if intent.moving {
                    walking.push(jump);
                }
            }
        }
    }
    let most = hopping.iter().cloned().fold(0.0, f64::max);
    walking.sort_by(f64::total_cmp);
    let median_walk = walking[walking.len() / 2];
    eprintln!(
        "jump weight: up to {most:.2} over {} hopping frames; median {median_walk:.3} over {} walking frames",
        hopping.len(),
        walking.len()
    );
    assert!(!hopping.is_empty(), "the bot hopped");
    assert!(
        most > 0.9,
        "the jump shows while the hand is up ({most:.2})"
    );
    assert!(
        median_walk < 0.05,
        "walking is not jumping ({median_walk:.3})"
    );
}
