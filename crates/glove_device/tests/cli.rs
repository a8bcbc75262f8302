//! The `glove` command line: a take is never lost.

use std::process::Command;

fn glove(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glove"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn record_never_empties_an_existing_take() {
    let dir = std::env::temp_dir().join(format!("gp-glove-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("take.csv");
    let old = "time_s,thumb,index,middle,ring,pinky\n0,1,2,3,4,5\n";
    std::fs::write(&take, old).unwrap();
    let t = take.display().to_string();
    // Without --force an existing take is refused.
    let (code, err) = glove(&[
        "record",
        "--out",
        &t,
        "--seconds",
        "0.3",
        "--source",
        "synth",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&take).unwrap(), old);
    // With --force and no glove (a UDP port nobody sends to), nothing arrives: the old take stays.
    let (code, err) = glove(&[
        "record",
        "--out",
        &t,
        "--seconds",
        "0.3",
        "--source",
        "udp",
        "--port",
        "0",
        "--force",
    ]);
    assert_ne!(code, 0, "{err}");
    assert!(
        err.contains("no samples") && err.contains("unchanged"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&take).unwrap(), old);
    // With samples, --force replaces it, and nothing is left beside it.
    let (code, err) = glove(&[
        "record",
        "--out",
        &t,
        "--seconds",
        "0.3",
        "--source",
        "synth",
        "--force",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&take).unwrap().lines().count() > 2);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).ok();
}

/// `--source` takes the games' vocabulary: a synthetic glove at a cadence, a recording replayed into a new take;
/// the window-only sources are refused with the command that serves them.
#[test]
fn sources_share_the_games_vocabulary() {
    let dir = std::env::temp_dir().join(format!("gp-glove-src-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let first = dir.join("first.csv").display().to_string();
    let (code, err) = glove(&[
        "record",
        "--out",
        &first,
        "--seconds",
        "0.5",
        "--source",
        "synth:3",
    ]);
    assert_eq!(code, 0, "{err}");
    let rows = std::fs::read_to_string(&first).unwrap().lines().count();
    assert!(rows > 10, "{rows} rows");
    // A recording replayed is recorded again, sample for sample (it ends before the time is up).
    let second = dir.join("second.csv").display().to_string();
    let (code, err) = glove(&[
        "record",
        "--out",
        &second,
        "--seconds",
        "1.5",
        "--source",
        &format!("replay:{first}"),
    ]);
    assert_eq!(code, 0, "{err}");
    let again = std::fs::read_to_string(&second).unwrap().lines().count();
    assert_eq!(again, rows);
    for (source, want) in [
        ("virtual", "glove-games monitor --source virtual"),
        ("bot", "glove-games monitor --source bot"),
        (
            "wiimote",
            "p5, serial:PATH[:BAUD[:MAX]], virtual, synth[:HZ]",
        ),
    ] {
        let (code, err) = glove(&["monitor", "--source", source, "--seconds", "0.1"]);
        assert_ne!(code, 0);
        assert!(err.contains(want), "{source}: {err}");
    }
    let (code, err) = glove(&["monitor", "--source", "synth", "--port", "9000"]);
    assert_ne!(code, 0);
    assert!(err.contains("--port is for --source udp"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `glove` with `args`, killed after `limit_s` (a hang fails the test rather than the run).
fn glove_within(args: &[&str], limit_s: f64) -> (i32, String) {
    puppetry_testdata::run_within(env!("CARGO_BIN_EXE_glove"), args, limit_s)
}

/// Values that must never reach a loop, a file or an allocation.
const HOSTILE: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e39",
    "-1",
    "0",
    "1e-9",
    "",
    "x",
    "18446744073709551616",
];

/// Every numeric option is checked where it is parsed: refused at once with its range, nothing written.
#[test]
fn every_numeric_option_refuses_hostile_values_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let take = dir.path().join("take.csv");
    let t = take.display().to_string();
    let (code, err) = glove(&["synth", "--seconds", "2", "--out", &t]);
    assert_eq!(code, 0, "{err}");
    let out = dir.path().join("out.csv").display().to_string();
    let cases: Vec<Vec<&str>> = vec![
        vec!["monitor", "--source", "synth", "--seconds"],
        vec!["record", "--source", "synth", "--out", &out, "--seconds"],
        vec!["replay", &t, "--fast", "--loop", "--seconds"],
        vec!["replay", &t, "--seconds"],
        vec!["synth", "--out", &out, "--cadence"],
        vec!["synth", "--out", &out, "--seconds"],
        vec!["synth", "--out", &out, "--amplitude"],
        vec!["synth", "--out", &out, "--noise"],
        vec!["synth", "--out", &out, "--rate"],
        vec!["synth", "--out", &out, "--yaw"],
        vec!["synth", "--out", &out, "--tempo-ramp"],
    ];
    let mut refused = 0;
    for case in &cases {
        for value in HOSTILE {
            // Values in range for one option (0 for --amplitude, 0 for --cadence) are fine there: the test is
            // that nothing hangs, nothing non-finite is written, and a refusal says why.
            let as_script = if case
                .last()
                .is_some_and(|o| *o == "--yaw" || *o == "--tempo-ramp")
            {
                format!("0:{value}")
            } else {
                (*value).to_owned()
            };
            let mut args = case.clone();
            args.push(&as_script);
            let (code, err) = glove_within(&args, 10.0);
            if code == 0 {
                if let Ok(text) = std::fs::read_to_string(&out) {
                    let low = text.to_ascii_lowercase();
                    assert!(
                        !low.contains("nan") && !low.contains("inf"),
                        "{args:?} wrote {text:.200}"
                    );
                }
            } else {
                refused += 1;
                assert!(!err.trim().is_empty(), "{args:?} failed without a word");
                assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
            }
            let _ = std::fs::remove_file(&out);
        }
    }
    // Most of them are refused (a few, such as `0` for --noise, are values in range).
    assert!(
        refused >= cases.len() * (HOSTILE.len() - 3),
        "{refused} refused"
    );
    let missing = dir.path().join("missing.csv").display().to_string();
    let (code, err) = glove_within(&["replay", &missing], 10.0);
    assert_ne!(code, 0);
    assert_eq!(err.matches("missing.csv").count(), 1, "{err}");
    let (code, err) = glove_within(&["replay", &t, "--fast", "--loop"], 10.0);
    assert_ne!(code, 0);
    assert!(err.contains("without end"), "{err}");
}

#[test]
fn record_refuses_its_own_input_and_a_replaced_take_keeps_its_mode() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("sub")).unwrap();
    let take = dir.path().join("take.csv");
    let t = take.display().to_string();
    assert_eq!(glove(&["synth", "--seconds", "1", "--out", &t]).0, 0);
    let before = std::fs::read(&take).unwrap();
    let same = dir.path().join("sub").join("..").join("take.csv");
    for out in [t.clone(), same.display().to_string()] {
        let (code, err) = glove_within(
            &[
                "record",
                "--source",
                &format!("replay:{t}"),
                "--out",
                &out,
                "--force",
                "--seconds",
                "1",
            ],
            10.0,
        );
        assert_ne!(code, 0);
        assert!(err.contains("destroy the input"), "{err}");
        assert_eq!(std::fs::read(&take).unwrap(), before);
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&take, std::fs::Permissions::from_mode(0o600)).unwrap();
        let (code, err) = glove_within(
            &[
                "record",
                "--source",
                "synth",
                "--out",
                &t,
                "--force",
                "--seconds",
                "0.5",
            ],
            10.0,
        );
        assert_eq!(code, 0, "{err}");
        let mode = std::fs::metadata(&take).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        assert_ne!(std::fs::read(&take).unwrap(), before);
    }
    // Nothing beside it: no temporary file left.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
}

/// A hostile UDP sender (times from -1e308 to 1e308, going back, far positions, a second glove): the take
/// `glove record` makes still reads back, with finite times.
#[test]
fn a_hostile_udp_sender_still_gives_a_take_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("udp.csv");
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let o = out.display().to_string();
    let p = port.to_string();
    let child = std::thread::spawn(move || {
        let args = [
            "record",
            "--source",
            "udp",
            "--port",
            &p,
            "--out",
            &o,
            "--seconds",
            "2",
        ];
        glove_within(&args, 20.0)
    });
    let sender = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    // A glove at 100 Hz whose clock now and then jumps to a hostile value, among datagrams of a second glove
    // and of a wrist 101 m away.
    let hostile = [-1e308, 1e308, -1.0, 1e9, f64::MIN_POSITIVE];
    for k in 0..200 {
        let t = if k % 7 == 3 {
            hostile[(k / 7) % hostile.len()]
        } else {
            0.01 * k as f64
        };
        let msg = match k % 5 {
            0 => format!(r#"{{"time":{t:e},"bends":[0.1,0.5,0.5,0.2,0.2],"position":[0,101,0]}}"#),
            4 if k >= 10 => format!(r#"{{"glove":1,"time":{t:e},"bends":[0.1,0.5,0.5,0.2,0.2]}}"#),
            _ => format!(
                r#"{{"time":{t:e},"bends":[0.1,0.5,0.5,0.2,0.2],"position":[0,0.3,0],"orientation":[10,0,0]}}"#
            ),
        };
        sender.send_to(msg.as_bytes(), ("127.0.0.1", port)).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let (code, err) = child.join().unwrap();
    assert_eq!(code, 0, "{err}");
    let rec = glove_device::recording::Recording::load(&out)
        .unwrap_or_else(|e| panic!("the take does not read back: {e}\n{err}"));
    assert!(
        rec.samples.len() > 50,
        "{} samples; {err}",
        rec.samples.len()
    );
    assert!(
        rec.samples
            .iter()
            .all(|s| s.time.is_finite() && s.check().is_ok())
    );
    assert!(err.contains("other gloves left out"), "{err}");
}

/// Network samples, fuzzed in process: 10 000 datagrams of hostile numbers and shapes; whatever the receiver
/// accepts passes the one sample validation and is written and read back by the recording format.
#[test]
fn fuzzed_network_samples_are_refused_or_recordable() {
    use glove_device::network::parse_datagram;
    let numbers = [
        "0", "1", "0.5", "-1", "2", "63", "1e308", "-1e308", "1e39", "1e400", "1e-400", "3600",
        "3601", "100", "100.5", "-0", "NaN", "\"x\"", "null", "[]", "1e6",
    ];
    let mut rng = glove_device::random::SplitMix64::new(7);
    let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
    let (mut accepted, mut writer) = (
        0,
        glove_device::recording::RecordingWriter::new(Vec::new()).unwrap(),
    );
    for _ in 0..10_000 {
        // Bends mostly in range, so that many datagrams pass and their other fields are what is tried.
        let mut b = || {
            if pick(8) == 0 {
                numbers[pick(numbers.len())]
            } else {
                ["0", "0.25", "1", "0.5"][pick(4)]
            }
        };
        let bends = format!("[{},{},{},{},{}]", b(), b(), b(), b(), b());
        let mut fields = vec![format!(r#""bends":{bends}"#)];
        let mut n = || numbers[pick(numbers.len())];
        fields.push(format!(r#""time":{}"#, n()));
        fields.push(format!(r#""position":[{},{},{}]"#, n(), n(), n()));
        fields.push(format!(r#""orientation":[{},{},{}]"#, n(), n(), n()));
        fields.push(format!(r#""glove":{}"#, n()));
        fields.push(format!(r#""buttons":{}"#, n()));
        let keep: Vec<String> = fields.into_iter().filter(|_| pick(4) != 0).collect();
        let msg = format!("{{{}}}", keep.join(","));
        if let Ok((_, sample)) = parse_datagram(msg.as_bytes(), 1.0) {
            accepted += 1;
            sample
                .check()
                .unwrap_or_else(|e| panic!("{msg}: accepted but {e}"));
            let mut s = sample;
            s.time = 0.0;
            writer
                .write(&s)
                .unwrap_or_else(|e| panic!("{msg}: not writable: {e}"));
        }
    }
    let bytes = writer.into_inner();
    let back = glove_device::recording::Recording::read(
        std::io::Cursor::new(bytes),
        std::path::Path::new("fuzz.csv"),
    )
    .unwrap();
    assert_eq!(back.samples.len(), accepted);
    // 76 of 10 000 pass with this seed (docs/reliability.md); each one checked and read back above.
    assert!(accepted > 50, "{accepted} accepted");
}

/// A serial source named badly, or on a file that is not a serial port, is refused or reported and never hangs;
/// a file named as the port is never written; `glove emulate` and `glove record --source serial:` make a take
/// with the joystick that reads back.
#[cfg(unix)]
#[test]
fn serial_sources_refuse_special_files_and_record_an_emulated_glove() {
    let dir = tempfile::tempdir().unwrap();
    for (spec, want) in [
        ("serial:", "which port"),
        ("serial:/dev/ttyUSB0:0", "baud rate"),
        ("serial:/dev/ttyUSB0:18446744073709551616", "baud rate"),
        ("serial:/dev/ttyUSB0:115200:1", "full scale"),
    ] {
        let (code, err) = glove_within(&["monitor", "--source", spec, "--seconds", "0.5"], 10.0);
        assert_ne!(code, 0, "{spec}");
        assert!(err.contains(want), "{spec}: {err}");
    }
    let fifo = dir.path().join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let file = dir.path().join("take-as-port.csv");
    std::fs::write(&file, "A1B2C3D4E5\n").unwrap();
    let fifo = fifo.display().to_string();
    let file_name = file.display().to_string();
    let missing = dir.path().join("missing").display().to_string();
    let folder = dir.path().display().to_string();
    for (path, want) in [
        ("/dev/zero", "Not a typewriter"),
        ("/dev/null", "Not a typewriter"),
        (fifo.as_str(), "Not a typewriter"),
        (file_name.as_str(), "Not a typewriter"),
        (folder.as_str(), "directory"),
        (missing.as_str(), "No such file"),
        // Not a number, so part of the path (a path may hold colons): the port is not there, and says so.
        ("/dev/no-such-port:NaN", "No such file"),
    ] {
        let out = dir.path().join("never.csv");
        let (code, err) = glove_within(
            &[
                "record",
                "--source",
                &format!("serial:{path}"),
                "--seconds",
                "1",
                "--out",
                &out.display().to_string(),
            ],
            10.0,
        );
        assert_ne!(code, 0, "{path}: no samples, no take");
        assert!(
            err.contains(want) && err.contains("cannot open"),
            "{path}: {err}"
        );
        assert!(!out.exists(), "{path}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "A1B2C3D4E5\n");
    // The port is an input: recording over it is refused.
    let (code, err) = glove_within(
        &[
            "record",
            "--source",
            &format!("serial:{file_name}"),
            "--out",
            &file_name,
            "--force",
            "--seconds",
            "0.5",
        ],
        10.0,
    );
    assert_ne!(code, 0);
    assert!(err.contains("input"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "A1B2C3D4E5\n");

    // An emulated glove, recorded.
    let link = dir.path().join("ttyGLOVE");
    let link_name = link.display().to_string();
    let mut emulator = std::process::Command::new(env!("CARGO_BIN_EXE_glove"))
        .args(["emulate", "--link", &link_name, "--seconds", "4", "--esp32"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let end = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while std::fs::symlink_metadata(&link).is_err() && std::time::Instant::now() < end {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let take = dir.path().join("serial.csv");
    let (code, err) = glove_within(
        &[
            "record",
            "--source",
            &format!("serial:{link_name}"),
            "--out",
            &take.display().to_string(),
            "--seconds",
            "1.5",
        ],
        10.0,
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("ESP32") || err.contains("4095"), "{err}");
    let rec = glove_data::Recording::load(&take).unwrap();
    assert!(rec.samples.len() > 100, "{} samples", rec.samples.len());
    assert!(
        rec.samples
            .iter()
            .all(|s| s.joystick.is_some() && s.wrist.is_none())
    );
    let _ = emulator.wait();
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the emulator removes its link when it ends"
    );
}
