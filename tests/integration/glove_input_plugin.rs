//! Headless tests of `GloveInputPlugin` with `MinimalPlugins` and manual time steps.

use bevy::input::keyboard::KeyCode;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use glove_device::p5::{LED_SLOTS, encode_input_report};
use glove_device::transport::scripted::{ScriptedHid, Step};
use glove_device::{P5Service, ServiceConfig, SyntheticSettings};
use glove_input::prelude::*;
use glove_input::{GloveRegistry, ReplayConfig, ThreadedSources, mock};
use std::time::{Duration, Instant};

fn app(plugin: GloveInputPlugin) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / 60.0,
        )))
        .add_plugins(plugin)
        .init_resource::<Seen<GloveConnectionEvent>>()
        .init_resource::<Seen<GloveSampleEvent>>()
        .init_resource::<Seen<GloveButtonEvent>>()
        .add_systems(
            Update,
            (
                collect::<GloveConnectionEvent>,
                collect::<GloveSampleEvent>,
                collect::<GloveButtonEvent>,
            ),
        );
    crate::deny_ambiguities(&mut app);
    app.finish();
    app
}

/// Messages of one type read in the last update (a reader system, so each is seen exactly once).
#[derive(Resource)]
struct Seen<M: Message>(Vec<M>);

impl<M: Message> Default for Seen<M> {
    fn default() -> Self {
        Seen(Vec::new())
    }
}

fn collect<M: Message + Clone>(mut reader: MessageReader<M>, mut seen: ResMut<Seen<M>>) {
    seen.0.clear();
    seen.0.extend(reader.read().cloned());
}

fn report(index: u8, buttons: u8) -> Step {
    Step::Report(encode_input_report([0, index, 0, 0, 0], buttons, &[None; LED_SLOTS]).to_vec())
}

/// Wait until the service's channel holds `n` events (so they cross the thread before the frame).
fn wait_for_events(app: &App, n: usize) {
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        let pending = app.world().resource::<PendingProbe>().0.len();
        if pending >= n {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("the transport did not deliver {n} events in time");
}

/// A clone of the service's receiver, to see how many events are waiting without taking them.
#[derive(Resource)]
struct PendingProbe(crossbeam_channel::Receiver<glove_device::DeviceEvent>);

fn scripted_app(bus: &ScriptedHid) -> App {
    let mut app = app(
        GloveInputPlugin::empty().with_filter(glove_device::FilterSettings {
            enabled: false,
            ..Default::default()
        }),
    );
    let b = bus.clone();
    let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
    app.insert_resource(PendingProbe(service.events().clone()));
    app.world_mut()
        .resource_mut::<ThreadedSources>()
        .add(GloveSource::P5, service);
    app
}

fn p5_entity(app: &App) -> Option<Entity> {
    app.world().resource::<GloveRegistry>().entity(GloveId {
        source: GloveSource::P5,
        slot: 0,
    })
}

fn messages<M: Message + Clone>(app: &App) -> Vec<M> {
    app.world().resource::<Seen<M>>().0.clone()
}

#[test]
fn a_transported_sample_is_in_the_state_in_the_same_frame() {
    let bus = ScriptedHid::new();
    bus.plug("glove");
    let mut app = scripted_app(&bus);
    wait_for_events(&app, 1); // Connected
    app.update();
    let e = p5_entity(&app).expect("glove entity spawned on connection");
    assert!(app.world().get::<GloveConnected>(e).is_some());

    for bend in [12u8, 40, 63] {
        bus.push("glove", [report(bend, 0)]);
        wait_for_events(&app, 1);
        app.update();
        let state = app.world().get::<GloveState>(e).unwrap();
        assert_eq!(
            state.sample.raw_bends[Finger::Index.index()],
            bend,
            "sample not visible in this frame"
        );
        assert_eq!(messages::<GloveSampleEvent>(&app).len(), 1);
    }
}

#[test]
fn disconnect_and_reconnect_keep_the_entity_and_announce_it() {
    let bus = ScriptedHid::new();
    bus.plug("glove");
    let mut app = scripted_app(&bus);
    wait_for_events(&app, 1);
    app.update();
    let e = p5_entity(&app).unwrap();
    app.world_mut()
        .entity_mut(e)
        .insert(Name::new("player one's glove"));

    bus.unplug("glove");
    wait_for_events(&app, 1);
    app.update();
    let conn = messages::<GloveConnectionEvent>(&app);
    assert_eq!(conn.len(), 1);
    assert!(!conn[0].connected && conn[0].entity == e, "{conn:?}");
    app.update();
    assert!(app.world().get::<GloveConnected>(e).is_none());
    assert!(!app.world().get::<GloveState>(e).unwrap().connected);

    bus.plug("glove");
    bus.push("glove", [report(30, 0)]);
    wait_for_events(&app, 2);
    app.update();
    let conn = messages::<GloveConnectionEvent>(&app);
    assert!(
        conn.iter().any(|c| c.connected && c.entity == e),
        "{conn:?}"
    );
    assert_eq!(p5_entity(&app), Some(e));
    let state = app.world().get::<GloveState>(e).unwrap();
    assert_eq!(state.connections, 2);
    assert_eq!(state.sample.raw_bends[Finger::Index.index()], 30);
    assert_eq!(
        app.world().get::<Name>(e).unwrap().as_str(),
        "player one's glove"
    );
}

#[test]
fn bad_reports_are_counted_and_skipped() {
    let bus = ScriptedHid::new();
    bus.plug("glove");
    let mut app = scripted_app(&bus);
    bus.push(
        "glove",
        [
            report(5, 0),
            Step::Report(vec![1, 2, 3]),
            Step::Report(vec![7; 24]),
            report(9, 0),
        ],
    );
    wait_for_events(&app, 5);
    app.update();
    let e = p5_entity(&app).unwrap();
    let state = app.world().get::<GloveState>(e).unwrap();
    assert_eq!(state.bad_reports, 2);
    assert_eq!(state.samples, 2);
    assert_eq!(state.sample.raw_bends[Finger::Index.index()], 9);
}

#[test]
fn buttons_produce_press_and_release_messages() {
    let mut app = app(GloveInputPlugin::empty());
    mock::connect(app.world_mut(), 0);
    app.update();
    mock::press_buttons(app.world_mut(), 0, [0.0; 5], Buttons::A | Buttons::C);
    app.update();
    let pressed = messages::<GloveButtonEvent>(&app);
    assert_eq!(pressed.len(), 2);
    assert!(pressed.iter().all(|b| b.pressed));
    mock::press_buttons(app.world_mut(), 0, [0.0; 5], Buttons::C);
    app.update();
    let released = messages::<GloveButtonEvent>(&app);
    assert_eq!(released.len(), 1);
    assert_eq!(
        (released[0].button, released[0].pressed),
        (Buttons::A, false)
    );
}

#[test]
fn bend_calibration_and_filter_apply_per_glove() {
    let mut app = app(GloveInputPlugin::empty());
    mock::connect(app.world_mut(), 0);
    app.update();
    let e = mock::entity(app.world(), 0).unwrap();
    app.world_mut()
        .get_mut::<GloveSettings>(e)
        .unwrap()
        .bend_range = Some(glove_device::BendRange {
        version: 1,
        min: [0, 10, 0, 0, 0],
        max: [63, 40, 63, 63, 63],
    });
    let mut s = GloveSample::from_raw_bends(0.0, [0, 25, 0, 0, 0]);
    s.time = 0.0;
    mock::push_sample(app.world_mut(), 0, s);
    app.update();
    let state = app.world().get::<GloveState>(e).unwrap();
    assert!((state.sample.bend(Finger::Index) - 0.5).abs() < 1e-6);
    assert_eq!(state.raw.raw_bends[1], 25);
}

#[test]
fn synthetic_gloves_stream_at_their_rate() {
    let mut app = app(GloveInputPlugin::empty().with_synthetic(SyntheticSettings::default()));
    for _ in 0..121 {
        app.update();
    }
    let e = app
        .world()
        .resource::<GloveRegistry>()
        .entity(GloveId {
            source: GloveSource::Synth,
            slot: 0,
        })
        .unwrap();
    let state = app.world().get::<GloveState>(e).unwrap();
    // 120 frames of 1/60 s (the first update has no delta) at 60 Hz.
    assert!((119..=121).contains(&state.samples), "{}", state.samples);
}

#[test]
fn the_virtual_glove_follows_the_keys() {
    let mut app = app(GloveInputPlugin::empty().with_virtual_glove(VirtualGloveConfig::default()));
    app.init_resource::<ButtonInput<KeyCode>>();
    app.update();
    app.world_mut()
        .resource_mut::<ButtonInput<KeyCode>>()
        .press(KeyCode::KeyJ);
    for _ in 0..30 {
        app.update();
    }
    let e = app
        .world()
        .resource::<GloveRegistry>()
        .entity(GloveId {
            source: GloveSource::Virtual,
            slot: 0,
        })
        .unwrap();
    let s = app.world().get::<GloveState>(e).unwrap().sample;
    assert!(s.bend(Finger::Index) > 0.7, "{s:?}");
    assert!(s.bend(Finger::Middle) < 0.3, "{s:?}");
}

#[test]
fn replay_files_drive_a_glove_and_end_with_a_disconnect() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let mut g = glove_device::SyntheticGlove::new(SyntheticSettings::default());
    glove_device::Recording {
        samples: g.take_seconds(0.5),
    }
    .save(&path)
    .unwrap();
    let mut app = app(GloveInputPlugin::empty().with_replay(ReplayConfig::new(&path)));
    let mut disconnected = false;
    for _ in 0..60 {
        app.update();
        disconnected |= messages::<GloveConnectionEvent>(&app)
            .iter()
            .any(|c| !c.connected);
    }
    assert!(disconnected);
    let e = app
        .world()
        .resource::<GloveRegistry>()
        .entity(GloveId {
            source: GloveSource::Replay,
            slot: 0,
        })
        .unwrap();
    assert_eq!(app.world().get::<GloveState>(e).unwrap().samples, 30);
}

/// A saved trial's replay: each sample arrives in the frame whose clock reaches its stamp, keeps its stamp, and
/// the glove stays connected after the last one.
#[test]
fn a_replay_on_the_recorded_clock_keeps_its_stamps_and_stays_connected() {
    use glove_input::ReplaySource;
    let samples: Vec<GloveSample> = (0..10)
        .map(|i| GloveSample::from_bends(0.05 + f64::from(i) * 0.1, [0.5; 5]))
        .collect();
    let mut app = app(GloveInputPlugin::empty());
    app.update(); // Time's first update has no delta.
    app.world_mut().insert_resource(
        ReplaySource::from_recording(glove_device::Recording { samples }, false, true)
            .on_recorded_clock()
            .staying_connected(),
    );
    let mut arrived = Vec::new();
    for frame in 1..=120 {
        app.update();
        for s in messages::<GloveSampleEvent>(&app) {
            arrived.push((frame, s.sample.time));
        }
        app.world_mut()
            .resource_mut::<Seen<GloveSampleEvent>>()
            .0
            .clear();
    }
    assert_eq!(arrived.len(), 10);
    // Stamped 0.05 s: due in frame 3 (0.05 s at 60 Hz is three frames), not before.
    assert_eq!(arrived[0], (3, 0.05));
    assert!(arrived.iter().all(
        |(frame, t)| f64::from(*frame) / 60.0 + 1e-9 >= *t && f64::from(*frame - 1) / 60.0 < *t
    ));
    assert!(
        messages::<GloveConnectionEvent>(&app)
            .iter()
            .all(|c| c.connected),
        "no disconnect at the end"
    );
}

/// The bot source loops whole cycles of its mimicry, at the tempo the game asks, with the game's wrist.
#[test]
fn the_bot_source_loops_its_cycle_at_the_asked_tempo_with_the_games_wrist() {
    use glove_input::{BotGloveSource, BotSteer};
    // A 1 s cycle: index bend rises through the cycle.
    let samples: Vec<GloveSample> = (0..=600)
        .map(|i| {
            let t = f64::from(i) / 60.0;
            let mut b = [0.0; 5];
            b[1] = (t.rem_euclid(1.0) * 0.9) as f32;
            GloveSample::from_bends(t, b)
        })
        .collect();
    let mut app = app(GloveInputPlugin::empty());
    app.update();
    let mut bot = BotGloveSource::new(glove_device::Recording { samples }, 1.0);
    let wrist = glove_device::WristPose {
        position: [0.0, 0.1, 0.3],
        orientation: None,
    };
    bot.steer = BotSteer {
        tempo: 0.0,
        wrist: Some(wrist),
        buttons: glove_device::Buttons(glove_device::Buttons::A),
    };
    app.world_mut().insert_resource(bot);
    let mut seen = Vec::new();
    for frame in 0..120 {
        if frame == 60 {
            app.world_mut().resource_mut::<BotGloveSource>().steer.tempo = 2.0;
        }
        app.update();
        let s = messages::<GloveSampleEvent>(&app);
        assert_eq!(s.len(), 1, "one sample a frame");
        seen.push(s[0].sample);
        app.world_mut()
            .resource_mut::<Seen<GloveSampleEvent>>()
            .0
            .clear();
    }
    let raw = |i: usize| seen[i].raw_bends[Finger::Index as usize];
    // Tempo 0: the fingers hold still; the wrist and the button are the game's.
    assert!((0..60).all(|i| raw(i) == raw(0)));
    assert_eq!(seen[10].wrist, Some(wrist));
    assert!(seen[10].buttons.pressed(glove_device::Buttons::A));
    // Tempo 2: a cycle every half second (30 frames), the same bends a cycle apart.
    assert_ne!(raw(70), raw(60));
    assert_eq!(raw(70), raw(100));
    // Stamped mid-frame on the bot's clock.
    assert!((seen[119].time - (120.0 - 0.5) / 60.0).abs() < 1e-5);
}

#[test]
fn a_missing_replay_file_is_logged_not_fatal() {
    let mut app =
        app(GloveInputPlugin::empty().with_replay(ReplayConfig::new("/nonexistent/rec.csv")));
    app.update();
    assert!(
        app.world()
            .resource::<GloveRegistry>()
            .iter()
            .next()
            .is_none()
    );
}

/// The documented Python sender, end to end over loopback UDP into the plugin.
#[test]
fn the_python_udp_sender_drives_a_network_glove() {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    if std::process::Command::new(&python)
        .arg("--version")
        .output()
        .is_err()
    {
        puppetry_testdata::skip(&format!(
            "the Python UDP sender needs {python}, which is not installed"
        ));
        return;
    }
    let config = glove_device::NetworkConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        ..Default::default()
    };
    let source = glove_device::NetworkSource::bind(config).unwrap();
    let port = source.local_addr().port();
    let mut app = app(GloveInputPlugin::empty());
    app.world_mut()
        .resource_mut::<ThreadedSources>()
        .add(GloveSource::Udp, source);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/udp_glove_sender.py");
    let status = std::process::Command::new(&python)
        .args([
            script,
            "--port",
            &port.to_string(),
            "--seconds",
            "0.5",
            "--rate",
            "60",
            "--garbage",
            "3",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    // The sender has finished: every datagram is in the socket. Frames go on until the receiver has handed
    // them over (no fixed sleep: a loaded machine only takes more frames).
    let id = GloveId {
        source: GloveSource::Udp,
        slot: 0,
    };
    let deadline = Instant::now() + Duration::from_secs(10);
    let state = loop {
        app.update();
        let state = app
            .world()
            .resource::<GloveRegistry>()
            .entity(id)
            .and_then(|e| app.world().get::<GloveState>(e))
            .cloned();
        match state {
            Some(s) if s.samples >= 28 => break s,
            _ if Instant::now() > deadline => panic!("the network glove got {state:?} in 10 s"),
            _ => std::thread::yield_now(),
        }
    };
    assert!(
        (28..=31).contains(&state.samples),
        "{} samples",
        state.samples
    );
    assert!(state.sample.wrist.is_some());
}

/// A source started twice, by the plugin's configuration and again by its spec at run time, runs once: the
/// second start binds no second socket (which would fail: the port is taken) and adds no channel.
#[test]
fn a_source_started_again_by_its_spec_runs_once() {
    use glove_device::GloveSourceSpec;
    use glove_input::start_glove_source;
    // A free loopback port, released before the plugin binds it.
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut app =
        app(GloveInputPlugin::empty().with_network(glove_device::NetworkConfig::loopback(port)));
    assert_eq!(app.world().resource::<ThreadedSources>().len(), 1);
    start_glove_source(app.world_mut(), &GloveSourceSpec::Udp(port)).unwrap();
    start_glove_source(app.world_mut(), &GloveSourceSpec::Udp(port)).unwrap();
    assert_eq!(app.world().resource::<ThreadedSources>().len(), 1);
    // Synthetic gloves: the first start adds one, the second nothing.
    start_glove_source(app.world_mut(), &GloveSourceSpec::Synth(1.5)).unwrap();
    start_glove_source(app.world_mut(), &GloveSourceSpec::Synth(1.5)).unwrap();
    app.update();
    app.update();
    let synthetic = app.world().resource::<GloveRegistry>().entity(GloveId {
        source: GloveSource::Synth,
        slot: 1,
    });
    assert!(synthetic.is_none(), "a second synthetic glove was started");
}
