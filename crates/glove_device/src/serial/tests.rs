//! The serial source against the firmware emulator on a pseudo-terminal: no hardware.

use super::emulator::{EmulatorConfig, Fault, FirmwareEmulator, SampleSource};
use super::*;
use crate::opengloves::{Encoding, buttons};
use crate::sample::{Buttons, GloveSample};

/// A finger walk at 2 Hz with the joystick pushed right and the joystick click held in the second half of
/// each second.
fn walking() -> SampleSource {
    Box::new(|t: f64| {
        let phase = (t * 2.0 * std::f64::consts::TAU).sin();
        let mut s = GloveSample::from_bends(
            t,
            [
                0.1,
                (0.5 + 0.4 * phase) as f32,
                (0.5 - 0.4 * phase) as f32,
                0.9,
                0.9,
            ],
        );
        s.joystick = Some([0.5, 0.0]);
        if t.fract() > 0.5 {
            s.buttons = Buttons(buttons::JOYSTICK_CLICK);
        }
        s
    })
}

fn emulator(dir: &tempfile::TempDir, config: EmulatorConfig) -> FirmwareEmulator {
    FirmwareEmulator::spawn(dir.path().join("ttyGLOVE"), config, walking()).unwrap()
}

fn until(service: &SerialService, done: impl FnMut(&[DeviceEvent]) -> bool) -> Vec<DeviceEvent> {
    crate::transport::events_until(service.events(), done)
}

fn samples(events: &[DeviceEvent]) -> Vec<GloveSample> {
    events
        .iter()
        .filter_map(|e| match e {
            DeviceEvent::Sample { sample, .. } => Some(*sample),
            _ => None,
        })
        .collect()
}

fn count(events: &[DeviceEvent], f: impl Fn(&DeviceEvent) -> bool) -> usize {
    events.iter().filter(|e| f(e)).count()
}

#[test]
fn a_glove_streams_at_the_links_pace_with_its_joystick_and_buttons() {
    let dir = tempfile::tempdir().unwrap();
    let glove = emulator(&dir, EmulatorConfig::default());
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    let started = Instant::now();
    let events = until(&service, |e| samples(e).len() >= 300);
    let seconds = started.elapsed().as_secs_f64();
    let DeviceEvent::Connected { slot: 0, info } = &events[0] else {
        panic!("{:?}", &events[..3.min(events.len())]);
    };
    assert!(
        info.path.contains("Alpha") && info.path.contains("full scale 1023"),
        "{}",
        info.path
    );
    let got = samples(&events);
    assert!(got.len() >= 300, "{} samples in {seconds:.2} s", got.len());
    // About 31 bytes a line at 115200 baud (11 520 bytes a second): under 400 lines a second, never faster
    // than the link.
    let rate = got.len() as f64 / (got.last().unwrap().time - got[0].time);
    assert!(rate < 420.0 && rate > 50.0, "{rate:.0} lines/s");
    assert!(
        got.windows(2).all(|w| w[1].time > w[0].time),
        "times increase"
    );
    for s in &got {
        s.check().unwrap();
        assert!(s.wrist.is_none());
        let [x, y] = s.joystick.unwrap();
        assert!((x - 0.5).abs() < 0.01 && y.abs() < 0.01, "{x} {y}");
    }
    let (lo, hi) = got.iter().fold((1.0f32, 0.0f32), |(lo, hi), s| {
        (lo.min(s.bends[1]), hi.max(s.bends[1]))
    });
    assert!(lo < 0.2 && hi > 0.8, "the index swings: {lo}..{hi}");
    assert!(
        got.iter()
            .any(|s| s.buttons.pressed(buttons::JOYSTICK_CLICK))
    );
    assert!(got.iter().any(|s| s.buttons.0 == 0));
    assert_eq!(service.dropped(), 0);
}

#[test]
fn an_esp32_glove_in_the_legacy_encoding_is_recognised() {
    let dir = tempfile::tempdir().unwrap();
    let glove = emulator(
        &dir,
        EmulatorConfig {
            full_scale: 4095,
            encoding: Encoding::Legacy,
            ..Default::default()
        },
    );
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    let events = until(&service, |e| samples(e).len() >= 20);
    let DeviceEvent::Connected { info, .. } = &events[0] else {
        panic!("{events:?}")
    };
    assert!(
        info.path.contains("Legacy") && info.path.contains("4095"),
        "{}",
        info.path
    );
    for s in samples(&events) {
        assert!((s.bends[0] - 0.1).abs() < 0.01, "thumb {}", s.bends[0]);
        assert!((s.bends[4] - 0.9).abs() < 0.01, "pinky {}", s.bends[4]);
    }
}

#[test]
fn an_unplugged_glove_comes_back_on_its_slot_and_a_missing_port_is_reported_once() {
    let dir = tempfile::tempdir().unwrap();
    let glove = emulator(&dir, EmulatorConfig::default());
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    until(&service, |e| !samples(e).is_empty());
    glove.unplug();
    let events = until(&service, |e| {
        count(e, |e| matches!(e, DeviceEvent::OpenFailed { .. })) > 0
    });
    assert_eq!(
        count(&events, |e| matches!(
            e,
            DeviceEvent::Disconnected { slot: 0, .. }
        )),
        1,
        "{events:?}"
    );
    // While it is away the thread keeps trying: each failure is the same, reported once.
    let opens = service.opens();
    std::thread::sleep(Duration::from_millis(300));
    let away: Vec<DeviceEvent> = service.events().try_iter().collect();
    assert_eq!(
        count(&away, |e| matches!(e, DeviceEvent::OpenFailed { .. })),
        0,
        "{away:?}"
    );
    glove.replug();
    let events = until(&service, |e| !samples(e).is_empty());
    assert!(
        events
            .iter()
            .any(|e| matches!(e, DeviceEvent::Connected { slot: 0, .. })),
        "{events:?}"
    );
    assert_eq!(service.opens(), opens + 1);
    assert_eq!(glove.ports_opened(), 2);
}

#[test]
fn garbage_half_lines_and_floods_are_dropped_and_counted_never_stalling() {
    let dir = tempfile::tempdir().unwrap();
    // A link far faster than a real one, so that a megabyte takes a moment (at 115200 baud it is 91 s).
    let glove = emulator(
        &dir,
        EmulatorConfig {
            baud: 200_000_000,
            ..Default::default()
        },
    );
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    until(&service, |e| !samples(e).is_empty());
    glove.inject(Fault::HalfLine);
    glove.inject(Fault::Raw(b"\xff\xfe garbage \x00\n".to_vec()));
    glove.inject(Fault::Raw(b"A1B2A3\nZ&&&\nA99999999999999\n".to_vec()));
    glove.inject(Fault::Raw(vec![b'7'; 1 << 20]));
    glove.inject(Fault::Raw(b"\n".to_vec()));
    glove.inject(Fault::Raw(b"Q1R2\n".repeat(10_000)));
    let events = until(&service, |e| {
        count(e, |e| matches!(e, DeviceEvent::BadReport { .. })) >= 5 && samples(e).len() > 200
    });
    let bad: Vec<&String> = events
        .iter()
        .filter_map(|e| match e {
            DeviceEvent::BadReport { error, .. } => Some(error),
            _ => None,
        })
        .collect();
    for want in [
        "appears twice",
        "over 512 bytes",
        "not part of",
        "no finger curls",
    ] {
        assert!(bad.iter().any(|e| e.contains(want)), "{want}: {bad:?}");
    }
    assert!(service.dropped() >= 5);
    assert!(
        !events
            .iter()
            .any(|e| matches!(e, DeviceEvent::Disconnected { .. })),
        "a noisy line is not a lost glove"
    );
    for s in samples(&events) {
        s.check().unwrap();
    }
}

#[test]
fn a_silent_glove_is_reported_away_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let glove = emulator(&dir, EmulatorConfig::default());
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    until(&service, |e| !samples(e).is_empty());
    glove.inject(Fault::Silence(Duration::from_millis(900)));
    let events = until(&service, |e| {
        count(e, |e| matches!(e, DeviceEvent::Connected { .. })) > 0
    });
    assert!(
        events.iter().any(
            |e| matches!(e, DeviceEvent::Disconnected { reason, .. } if reason.contains("no data"))
        ),
        "{events:?}"
    );
    assert_eq!(service.opens(), 1, "the port stayed open");
}

#[test]
fn force_feedback_reaches_the_glove() {
    let dir = tempfile::tempdir().unwrap();
    let glove = emulator(&dir, EmulatorConfig::default());
    let service = SerialService::spawn(SerialConfig::new(glove.link()).responsive());
    until(&service, |e| !samples(e).is_empty());
    service.force_feedback([0.0, 0.5, 1.0, f32::NAN, 7.0]);
    let end = Instant::now() + Duration::from_secs(5);
    while glove.force_feedback().is_empty() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(glove.force_feedback(), [[0, 500, 1000, 0, 1000]]);
}

#[test]
fn a_port_that_does_not_exist_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let service = SerialService::spawn(SerialConfig::new(dir.path().join("nothing")).responsive());
    let events = until(&service, |e| !e.is_empty());
    let DeviceEvent::OpenFailed { path, error } = &events[0] else {
        panic!("{events:?}")
    };
    assert!(path.ends_with("nothing"));
    assert!(error.to_string().contains("nothing"), "{error}");
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(service.events().try_iter().count(), 0);
    // A regular file is not a serial port: refused, the file untouched.
    let file = dir.path().join("not-a-port");
    std::fs::write(&file, b"A1B2C3D4E5\n").unwrap();
    let service = SerialService::spawn(SerialConfig::new(&file).responsive());
    let events = until(&service, |e| !e.is_empty());
    assert!(
        matches!(&events[0], DeviceEvent::OpenFailed { .. }),
        "{events:?}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"A1B2C3D4E5\n");
}
