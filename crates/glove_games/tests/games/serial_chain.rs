//! The whole chain of a serial glove, without the hardware: the glove bot's fingers (and its steering, as a
//! wristless glove gives it: the joystick's x, the click to hop) go out as LucidGloves lines through the
//! firmware emulator on a pseudo-terminal at 115200 baud, come back through the serial source and glove_input,
//! drive the puppet, and the character runs the maze. In real time: the glove's clock is the wall clock.

use bevy::prelude::*;
use glove_device::opengloves::buttons;
use glove_device::serial::emulator::{EmulatorConfig, FirmwareEmulator};
use glove_device::{GloveSample, GloveSourceSpec};
use glove_games::character::CharacterKind;
use glove_games::game::{Trial, TrialInfo, TrialPhase};
use glove_games::headless::{HEADLESS_HZ, headless_app};
use glove_games::level::{GameKind, Level};
use glove_games::setup::{ControlMode, GloveBotSettings, PlayerSetup};
use glove_input::{
    BotGloveSource, GloveId, GloveInputSystems, GloveRegistry, GloveSource, GloveState,
    RawGloveEvent, start_glove_source,
};
use puppetry::{Puppet, PuppetGlove};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const SERIAL_0: GloveId = GloveId {
    source: GloveSource::Serial,
    slot: 0,
};

/// The newest line the player's hand would send.
#[derive(Resource, Clone)]
struct Wire(Arc<Mutex<GloveSample>>);

/// The bot's sample as a LucidGloves glove would give it: no wrist; the wrist's turn as the joystick's x, its
/// rise as the joystick's click.
fn send_the_bot_down_the_wire(
    mut raw: MessageReader<RawGloveEvent>,
    wire: Res<Wire>,
    setup: Res<PlayerSetup>,
) {
    let Some(cal) = setup.walk_calibration() else {
        return;
    };
    for e in raw.read() {
        if let RawGloveEvent::Sample { id, sample } = e
            && *id == BotGloveSource::ID
        {
            let mut s = *sample;
            let yaw = s
                .wrist
                .and_then(|w| w.orientation)
                .map_or(cal.wrist_yaw, |o| f64::from(o.yaw));
            let x = (-(yaw - cal.wrist_yaw) / cal.settings.joystick_yaw).clamp(-1.0, 1.0);
            let rise = s
                .wrist
                .map_or(0.0, |w| f64::from(w.position[1]) - cal.wrist_height);
            if rise > cal.settings.hop_threshold {
                s.buttons.0 |= buttons::JOYSTICK_CLICK;
            }
            s.wrist = None;
            s.joystick = Some([x as f32, 0.0]);
            *wire.0.lock().unwrap() = s;
        }
    }
}

/// The puppet follows the serial glove, not the bot's own.
fn follow_the_serial_glove(mut puppets: Query<&mut Puppet, Added<Puppet>>) {
    for mut puppet in &mut puppets {
        puppet.glove = PuppetGlove::Id(SERIAL_0);
    }
}

#[test]
fn the_glove_bot_runs_the_maze_through_a_serial_glove_on_a_pseudo_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let mut rest = GloveSample::from_bends(0.0, [0.5; 5]);
    rest.joystick = Some([0.0, 0.0]);
    let wire = Wire(Arc::new(Mutex::new(rest)));
    let line = wire.0.clone();
    let glove = FirmwareEmulator::spawn(
        dir.path().join("ttyUSB0"),
        EmulatorConfig::default(),
        Box::new(move |_| *line.lock().unwrap()),
    )
    .unwrap();

    // The box robot: no shared data needed.
    let mut setup = PlayerSetup::prepared(
        ControlMode::GloveBot(GloveBotSettings::default()),
        CharacterKind::Robot,
    )
    .unwrap();
    setup.without_wrist();
    let level = Level::load(GameKind::Maze.default_level()).unwrap();
    let limit = level.time_limit;
    let mut app = headless_app(level, setup, TrialInfo::default());
    app.insert_resource(wire)
        .add_systems(
            PreUpdate,
            send_the_bot_down_the_wire
                .after(GloveInputSystems::Backend)
                .before(GloveInputSystems::Process),
        )
        .add_systems(PostUpdate, follow_the_serial_glove);
    let spec = GloveSourceSpec::parse(&format!("serial:{}", glove.link().display())).unwrap();
    start_glove_source(app.world_mut(), &spec).unwrap();

    // Frames at the wall clock's pace: the glove's samples are stamped on it.
    let started = Instant::now();
    let max_frames = ((f64::from(limit) + 10.0) * HEADLESS_HZ) as u32;
    for frame in 1..=max_frames {
        app.update();
        if app.world().resource::<Trial>().phase == TrialPhase::Finished {
            break;
        }
        let due = started + Duration::from_secs_f64(f64::from(frame) / HEADLESS_HZ);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let result = app
        .world()
        .resource::<Trial>()
        .result
        .clone()
        .expect("the trial ended");
    let entity = app
        .world()
        .resource::<GloveRegistry>()
        .entity(SERIAL_0)
        .expect("the serial glove connected");
    let state = app.world().get::<GloveState>(entity).unwrap();
    eprintln!(
        "maze through a serial glove: {:.2} s, {} collisions, {} glove lines sent, {} samples read, {} bad, \
         {:.1} s of wall time",
        result.time_s,
        result.collisions,
        glove.lines_sent(),
        state.samples,
        state.bad_reports,
        started.elapsed().as_secs_f64()
    );
    assert!(result.reached_goal && !result.timed_out, "{result:?}");
    // The glove bot's own run of the maze with this robot takes about 60 s (docs/games.md).
    assert!((30.0..120.0).contains(&result.time_s), "{result:?}");
    assert!(
        state.samples as f64 > 100.0 * result.time_s,
        "{}",
        state.samples
    );
    assert_eq!(state.bad_reports, 0);
    assert_eq!(state.connections, 1, "never lost");
}
