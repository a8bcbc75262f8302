//! A serial glove through the plugin, against the LucidGloves firmware emulator on a pseudo-terminal: the
//! glove entity with its joystick, force feedback out to the glove, and an unplug and replug that keep the
//! entity.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use glove_device::GloveSourceSpec;
use glove_device::serial::emulator::{EmulatorConfig, FirmwareEmulator};
use glove_input::prelude::*;
use glove_input::{ForceFeedbackSinks, GloveRegistry, start_glove_source};
use std::time::{Duration, Instant};

const SERIAL_0: GloveId = GloveId {
    source: GloveSource::Serial,
    slot: 0,
};

fn app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / 60.0,
        )))
        .add_plugins(GloveInputPlugin::empty());
    crate::deny_ambiguities(&mut app);
    app.finish();
    app
}

/// Run frames (at most 5 s of wall time) until `done`.
fn frames_until(app: &mut App, mut done: impl FnMut(&mut App) -> bool) -> bool {
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        app.update();
        if done(app) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn state(app: &App) -> Option<(Entity, GloveState, bool)> {
    let e = app.world().resource::<GloveRegistry>().entity(SERIAL_0)?;
    let state = app.world().get::<GloveState>(e)?.clone();
    let connected = app.world().get::<GloveConnected>(e).is_some();
    Some((e, state, connected))
}

#[test]
fn a_serial_glove_is_an_entity_with_its_joystick_and_takes_force_feedback() {
    let dir = tempfile::tempdir().unwrap();
    let glove = FirmwareEmulator::spawn(
        dir.path().join("ttyACM0"),
        EmulatorConfig::default(),
        Box::new(|t| {
            let mut s = GloveSample::from_bends(t, [0.2, 0.7, 0.3, 0.9, 0.9]);
            s.joystick = Some([-0.5, 0.25]);
            s
        }),
    )
    .unwrap();
    let mut app = app();
    let spec = GloveSourceSpec::parse(&format!("serial:{}", glove.link().display())).unwrap();
    start_glove_source(app.world_mut(), &spec).unwrap();
    start_glove_source(app.world_mut(), &spec).unwrap();
    assert!(app.world().resource::<ForceFeedbackSinks>().takes(SERIAL_0));
    assert!(
        frames_until(&mut app, |app| state(app)
            .is_some_and(|(_, s, c)| c && s.samples > 10)),
        "the serial glove never streamed"
    );
    let (entity, s, _) = state(&app).unwrap();
    assert!(s.sample.wrist.is_none());
    let [x, y] = s.sample.joystick.unwrap();
    assert!((x + 0.5).abs() < 0.01 && (y - 0.25).abs() < 0.01, "{x} {y}");
    assert!(
        (s.sample.bends[1] - 0.7).abs() < 0.02,
        "{:?}",
        s.sample.bends
    );
    assert!(!GloveSource::Serial.may_track_wrist() && GloveSource::Serial.has_force_feedback());
    // Started twice, read once: a second reader would steal half the lines from the first.
    let second = app.world().resource::<GloveRegistry>().entity(GloveId {
        source: GloveSource::Serial,
        slot: 1,
    });
    assert!(second.is_none());

    app.world_mut().write_message(GloveForceFeedback {
        entity,
        forces: [1.0, 0.25, 0.0, 0.0, 0.5],
    });
    assert!(
        frames_until(&mut app, |_| !glove.force_feedback().is_empty()),
        "no force feedback reached the glove"
    );
    assert_eq!(glove.force_feedback()[0], [1000, 250, 0, 0, 500]);

    glove.unplug();
    assert!(
        frames_until(&mut app, |app| state(app).is_some_and(|(_, _, c)| !c)),
        "the unplug was not seen"
    );
    glove.replug();
    assert!(
        frames_until(&mut app, |app| state(app)
            .is_some_and(|(_, s, c)| c && s.connections == 2)),
        "the glove did not come back"
    );
    assert_eq!(state(&app).unwrap().0, entity, "the same entity");
}
