//! The `puppetry` command line, end to end: exit codes and messages fit for scripts.

use std::process::Command;

fn puppetry(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh folder of this test process's own under the system's temporary folder, for one test's files
/// (`gp-cli-TAG-PID`; `gp-cli-PID` for an empty tag).
fn scratch(tag: &str) -> std::path::PathBuf {
    let name = if tag.is_empty() {
        format!("gp-cli-{}", std::process::id())
    } else {
        format!("gp-cli-{tag}-{}", std::process::id())
    };
    let dir = std::env::temp_dir().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn loop_synth_calibrate_apply_inspect() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let dir = scratch("");
    let p = |n: &str| dir.join(n).display().to_string();
    let (code, _, err) = puppetry(&[
        "loop",
        "--clip",
        &walk.display().to_string(),
        "--out",
        &p("loop.bvh"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("loop of 2 cycles"), "{err}");
    let (code, _, err) = puppetry(&[
        "synth",
        "--clip",
        &p("loop.bvh"),
        "--seconds",
        "12",
        "--out",
        &p("mimic.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = puppetry(&[
        "calibrate",
        "--clip",
        &p("loop.bvh"),
        "--glove",
        &p("mimic.csv"),
        "--out",
        &p("cal.ron"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("LeftToeBase        <- index finger"), "{out}");
    assert!(
        out.contains("Quality on the calibration recording"),
        "{out}"
    );
    // And on cycles it never fitted: 12 s halve into two takes of 6 s.
    let check = out.lines().find(|l| l.starts_with("self-check: ")).unwrap();
    let held_out: f64 = check["self-check: ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(held_out.is_finite() && held_out < 8.0, "{check}");
    let (code, _, err) = puppetry(&[
        "synth",
        "--clip",
        &p("loop.bvh"),
        "--tempo",
        "1.5",
        "--seconds",
        "6",
        "--out",
        &p("fast.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = puppetry(&[
        "apply",
        "--calibration",
        &p("cal.ron"),
        "--glove",
        &p("fast.csv"),
        "--out",
        &p("run.bvh"),
        "--fps",
        "30",
    ]);
    assert_eq!(code, 0, "{err}");
    let run = puppetry_core::load_bvh(p("run.bvh"), Default::default()).unwrap();
    assert!(
        (180..=181).contains(&run.frames.len()),
        "{}",
        run.frames.len()
    );
    // Root motion: it moved forward (+Z in the CMU clip).
    let z0 = run.frames[0].translations[0][2];
    let z1 = run.frames[run.frames.len() - 1].translations[0][2];
    assert!(z1 - z0 > 50.0, "root moved {}", z1 - z0);
    let (code, out, err) = puppetry(&["inspect", &p("cal.ron"), "--plot", &p("plots")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("driver index finger"));
    assert!(
        std::fs::read_to_string(dir.join("plots/LeftLeg.rx.svg"))
            .unwrap()
            .contains("<polyline")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_go_to_stderr_with_a_nonzero_exit() {
    let dir = scratch("err");
    let bad = dir.join("bad.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT A\n{\nOFFSET 0 0\n").unwrap();
    let (code, out, err) = puppetry(&[
        "loop",
        "--clip",
        &bad.display().to_string(),
        "--out",
        "/dev/null",
    ]);
    assert_ne!(code, 0);
    assert!(out.is_empty());
    assert!(
        err.starts_with("puppetry: ") && err.contains("bad.bvh:"),
        "{err}"
    );
    let (code, _, err) = puppetry(&["inspect", "/nonexistent.ron"]);
    assert_ne!(code, 0);
    assert!(err.contains("/nonexistent.ron"), "{err}");
    let (code, _, err) = puppetry(&["synth", "--clip", "x.fbx", "--out", "/dev/null"]);
    assert_ne!(code, 0);
    assert!(err.contains("unknown clip format"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn raw_takes_work_everywhere_and_eval_measures_another_take() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let walk = walk.display().to_string();
    let dir = scratch("raw");
    let p = |n: &str| dir.join(n).display().to_string();
    // synth and calibrate straight on the raw take: both use its loop, and the report says which part.
    let (code, _, err) = puppetry(&[
        "synth",
        "--clip",
        &walk,
        "--player",
        "realistic",
        "--seconds",
        "16",
        "--out",
        &p("take.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = puppetry(&["calibrate", "--clip", &walk, "--glove", &p("take.csv")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("2 cycles, 0.") && out.contains("s of the take"),
        "{out}"
    );
    // A loop passes through `loop` unchanged.
    let (code, _, err) = puppetry(&["loop", "--clip", &walk, "--out", &p("loop.bvh")]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = puppetry(&["loop", "--clip", &p("loop.bvh"), "--out", &p("again.bvh")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("already loops") && err.contains("unchanged"),
        "{err}"
    );
    // eval: figures on another take, and a plot.
    let (code, out, err) = puppetry(&["eval", "--clip", &walk, "--verbose", "--plot", &p("plots")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("leg RMS") && out.contains("period ratio") && out.contains("LeftUpLeg"),
        "{out}"
    );
    let svg = std::fs::read_to_string(dir.join("plots/eval_hip_knee.svg")).unwrap();
    assert!(svg.contains("<polyline") && !svg.contains("NaN"), "{svg}");
    let (code, _, err) = puppetry(&["eval", "--clip", &walk, "--player", "nobody"]);
    assert_ne!(code, 0);
    assert!(err.contains("realistic"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A hop whose feet do not swing together (RobotExpressive's `Jump`, an IK rig) is mimicked with the fingers
/// unless `eval --hop` says it is a hop; then the hand's bounce drives it and it is measured.
#[test]
fn eval_hop_measures_a_jump_whose_feet_do_not_swing_together() {
    let Some(file) = puppetry_testdata::mocap("RobotExpressive.glb") else {
        return;
    };
    let jump = format!("{}#Jump", file.display());
    let (code, _, err) = puppetry(&["eval", "--clip", &jump]);
    assert_ne!(code, 0, "with the fingers the jump cannot be calibrated");
    assert!(
        err.contains("calibration on the player's first take failed"),
        "{err}"
    );
    let (code, out, err) = puppetry(&["eval", "--clip", &jump, "--hop"]);
    assert_eq!(code, 0, "{err}");
    let rms: f64 = out
        .split("leg RMS ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    // docs/fidelity.md measures 9.87 degrees (realistic player, deterministic; 9.63 before the warp kept the
    // player's pace, a trade said there): a change that makes it worse by more than 0.2 degrees must say so
    // there and here.
    assert!(rms.is_finite() && rms <= 9.87 + 0.2, "{out}");
}

#[test]
fn outputs_never_overwrite_inputs() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let dir = scratch("inputs");
    let p = |n: &str| dir.join(n).display().to_string();
    std::fs::copy(&walk, dir.join("walk.bvh")).unwrap();
    let before = std::fs::read(dir.join("walk.bvh")).unwrap();
    let refused = |args: &[&str]| {
        let (code, _, err) = puppetry(args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains("destroy the input"), "{args:?}: {err}");
    };
    let (walk, rec, ron) = (p("walk.bvh"), p("r.csv"), p("c.ron"));
    refused(&["loop", "--clip", &walk, "--out", &walk]);
    refused(&["synth", "--clip", &walk, "--out", &walk]);
    assert_eq!(std::fs::read(dir.join("walk.bvh")).unwrap(), before);
    let (code, _, err) = puppetry(&["mimic", "--clip", &walk, "--seconds", "8", "--out", &rec]);
    assert_eq!(code, 0, "{err}");
    let recorded = std::fs::read(dir.join("r.csv")).unwrap();
    refused(&["calibrate", "--clip", &walk, "--glove", &rec, "--out", &rec]);
    refused(&[
        "calibrate",
        "--clip",
        &walk,
        "--glove",
        &rec,
        "--out",
        &walk,
    ]);
    let (code, _, err) = puppetry(&["calibrate", "--clip", &walk, "--glove", &rec, "--out", &ron]);
    assert_eq!(code, 0, "{err}");
    refused(&[
        "apply",
        "--calibration",
        &ron,
        "--glove",
        &rec,
        "--out",
        &rec,
    ]);
    refused(&[
        "apply",
        "--calibration",
        &ron,
        "--glove",
        &rec,
        "--out",
        &ron,
    ]);
    assert_eq!(std::fs::read(dir.join("r.csv")).unwrap(), recorded);
    // A folder is not a file to write.
    let (code, _, err) = puppetry(&[
        "loop",
        "--clip",
        &p("walk.bvh"),
        "--out",
        &dir.display().to_string(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("not a regular file"), "{err}");
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `puppetry` with `args`, killed after `limit_s` (a hang fails the test rather than the run).
fn puppetry_within(args: &[&str], limit_s: f64) -> (i32, String) {
    puppetry_testdata::run_within(env!("CARGO_BIN_EXE_puppetry"), args, limit_s)
}

/// The project's own robot walk (no shared data needed), its mimicry and its calibration, in `dir`.
fn authored_walk(dir: &std::path::Path) -> (String, String, String) {
    let p = |n: &str| dir.join(n).display().to_string();
    let (code, _, err) = puppetry(&["author", "--out-dir", &p("clips")]);
    assert_eq!(code, 0, "{err}");
    let walk = p("clips/robot_walk.bvh");
    let (code, _, err) = puppetry(&[
        "mimic",
        "--clip",
        &walk,
        "--seconds",
        "10",
        "--out",
        &p("m.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = puppetry(&[
        "calibrate",
        "--clip",
        &walk,
        "--glove",
        &p("m.csv"),
        "--out",
        &p("walk.calibration.ron"),
    ]);
    assert_eq!(code, 0, "{err}");
    (walk, p("m.csv"), p("walk.calibration.ron"))
}

/// Every numeric option refuses what would hang, allocate without bound or write `inf`, at once and with its
/// range; special files are refused before they are opened; nothing is written.
#[test]
fn hostile_options_and_special_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let (walk, rec, cal) = authored_walk(dir.path());
    let out = dir.path().join("out.any").display().to_string();
    let hostile = [
        "NaN", "inf", "-inf", "1e308", "-1", "1e-9", "", "x", "0:1e39",
    ];
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "apply",
            "--calibration",
            &cal,
            "--glove",
            &rec,
            "--out",
            &out,
            "--fps",
        ],
        vec!["eval", "--clip", &walk, "--hysteresis"],
        vec!["eval", "--clip", &walk, "--loop-cycles"],
        vec!["mimic", "--clip", &walk, "--out", &out, "--seconds"],
        vec!["mimic", "--clip", &walk, "--out", &out, "--tempo"],
        vec!["author", "--out-dir", &out, "--fps"],
    ];
    for case in &cases {
        for value in hostile {
            if case[..3] == ["eval", "--clip", &walk]
                && case[3] == "--hysteresis"
                && value == "1e-9"
            {
                continue; // a hysteresis of 1e-9 is in its range
            }
            let mut args = case.clone();
            args.push(value);
            let (code, err) = puppetry_within(&args, 20.0);
            assert_ne!(code, 0, "{args:?} was accepted");
            assert!(
                err.contains("number")
                    || err.contains("outside")
                    || err.contains("script")
                    || err.contains("unexpected argument"),
                "{args:?}: {err}"
            );
            assert!(!std::path::Path::new(&out).exists(), "{args:?} wrote {out}");
        }
    }
    // A switch takes `on` or `off` and nothing else.
    for value in hostile.iter().chain(&["yes", "1", "true"]) {
        let args = ["eval", "--clip", &walk, "--carry-turns", value];
        let (code, err) = puppetry_within(&args, 20.0);
        assert_ne!(code, 0, "{args:?} was accepted");
        assert!(
            err.contains("give `on` or `off`") || err.contains("unexpected argument"),
            "{args:?}: {err}"
        );
    }
    #[cfg(unix)]
    {
        // FIFOs would block a reader until a writer came; devices never end. Each is refused before opening.
        let fifo = |name: &str| {
            let path = dir.path().join(name);
            let made = Command::new("mkfifo").arg(&path).status();
            made.is_ok_and(|s| s.success())
                .then(|| path.display().to_string())
        };
        if let (Some(bvh), Some(csv), Some(ron)) = (
            fifo("fifo.bvh"),
            fifo("fifo.csv"),
            fifo("fifo.calibration.ron"),
        ) {
            for args in [
                vec!["loop", "--clip", &bvh, "--out", &out],
                vec![
                    "apply",
                    "--calibration",
                    &cal,
                    "--glove",
                    &csv,
                    "--out",
                    &out,
                ],
                vec![
                    "apply",
                    "--calibration",
                    &cal,
                    "--glove",
                    "/dev/zero",
                    "--out",
                    &out,
                ],
                vec![
                    "apply",
                    "--calibration",
                    &ron,
                    "--glove",
                    &rec,
                    "--out",
                    &out,
                ],
                vec![
                    "apply",
                    "--calibration",
                    "/dev/zero",
                    "--glove",
                    &rec,
                    "--out",
                    &out,
                ],
                vec!["inspect", &ron],
                vec!["eval", "--clip", &walk, "--calibration", "/dev/zero"],
            ] {
                let (code, err) = puppetry_within(&args, 20.0);
                assert_ne!(code, 0, "{args:?}");
                assert!(err.contains("not a regular file"), "{args:?}: {err}");
            }
        }
    }
    // A file that is not there is named once, with the system's reason.
    let missing = dir.path().join("missing.bvh").display().to_string();
    let (code, err) = puppetry_within(&["loop", "--clip", &missing, "--out", &out], 20.0);
    assert_ne!(code, 0);
    assert_eq!(err.matches("missing.bvh").count(), 1, "{err}");
    assert!(err.contains("No such file"), "{err}");
    // A .gltf's buffer is read only from beside it: `..`, absolute paths and devices are refused, named.
    for uri in [
        "../outside.bin",
        "/dev/zero",
        "/etc/hostname",
        "sub/../../x.bin",
    ] {
        let gltf = dir.path().join("evil.gltf");
        std::fs::write(
            &gltf,
            format!(
                r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":4}}]}}"#
            ),
        )
        .unwrap();
        let g = gltf.display().to_string();
        let (code, err) =
            puppetry_within(&["loop", "--clip", &format!("{g}#0"), "--out", &out], 20.0);
        assert_ne!(code, 0, "{uri}");
        assert!(
            err.contains("evil.gltf") && err.contains("beside"),
            "{uri}: {err}"
        );
    }
}

/// A clip's external buffer is an input too: no command writes over it, through `..` or a link either.
#[test]
fn a_gltf_clips_external_buffer_is_never_an_output() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("sub")).unwrap();
    let bin = dir.path().join("walk.bin");
    std::fs::write(&bin, [0u8; 4]).unwrap();
    let gltf = dir.path().join("walk.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"walk.bin","byteLength":4}]}"#,
    )
    .unwrap();
    let g = gltf.display().to_string();
    let (b, via) = (
        bin.display().to_string(),
        dir.path().join("sub/../walk.bin").display().to_string(),
    );
    for out in [&b, &via] {
        for cmd in ["mimic", "loop"] {
            let (code, err) =
                puppetry_within(&[cmd, "--clip", &format!("{g}#0"), "--out", out], 20.0);
            assert_ne!(code, 0);
            assert!(err.contains("destroy the input"), "{cmd} {out}: {err}");
        }
    }
    assert_eq!(std::fs::read(&bin).unwrap(), [0u8; 4]);
}

/// Profiles are first-class: apply, inspect and eval read a `.profile.ron`; a blend given on the command line
/// follows a profile's rules and names its files; plots never follow a planted link.
#[test]
fn profiles_on_the_command_line_and_plots_that_follow_no_link() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (walk, rec, cal) = authored_walk(dir.path());
    let one = puppetry_core::Calibration::load(&cal).unwrap();
    let range = glove_data::BendRange {
        version: 1,
        min: [0; 5],
        max: [63; 5],
    };
    puppetry_core::Profile::new(Some(range), vec![one])
        .save(p("me.profile.ron"))
        .unwrap();
    let (code, out, err) = puppetry(&["inspect", &p("me.profile.ron")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("bend range") && out.contains("driver"),
        "{out}"
    );
    let (code, _, err) = puppetry(&[
        "apply",
        "--calibration",
        &p("me.profile.ron"),
        "--glove",
        &rec,
        "--out",
        &p("a.bvh"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = puppetry(&[
        "eval",
        "--clip",
        &walk,
        "--calibration",
        &p("me.profile.ron"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("leg RMS"), "{out}");
    // The same clip twice is no blend; the message names the files.
    let (code, _, err) = puppetry(&[
        "apply",
        "--calibration",
        &cal,
        "--calibration",
        &p("me.profile.ron"),
        "--glove",
        &rec,
        "--out",
        &p("b.bvh"),
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("same clip") && err.contains("me.profile.ron"),
        "{err}"
    );
    assert!(!dir.path().join("b.bvh").exists());
    // Plots: a name planted as a link is refused, and what it points at is untouched.
    let (code, _, err) = puppetry(&["inspect", &cal, "--plot", &p("plots")]);
    assert_eq!(code, 0, "{err}");
    #[cfg(unix)]
    {
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        std::fs::create_dir_all(dir.path().join("trap")).unwrap();
        for e in std::fs::read_dir(dir.path().join("plots")).unwrap() {
            let name = e.unwrap().file_name();
            std::os::unix::fs::symlink(&victim, dir.path().join("trap").join(name)).unwrap();
        }
        let (code, _, err) = puppetry(&["inspect", &cal, "--plot", &p("trap")]);
        assert_ne!(code, 0);
        assert!(err.contains("symbolic link"), "{err}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    }
}

/// A reader that goes away (`puppetry calibrate ... | head -1`) is no reason to panic nor to lose the work: the
/// calibration is still saved, whole, and the command exits as it would have.
#[test]
fn a_closed_standard_output_loses_nothing() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let walk = walk.display().to_string();
    let dir = scratch("pipe");
    let p = |n: &str| dir.join(n).display().to_string();
    let (code, _, err) = puppetry(&[
        "mimic",
        "--clip",
        &walk,
        "--seconds",
        "12",
        "--out",
        &p("mimic.csv"),
    ]);
    assert_eq!(code, 0, "{err}");
    for args in [
        vec![
            "calibrate",
            "--clip",
            &walk,
            "--glove",
            &p("mimic.csv"),
            "--out",
            &p("cal.ron"),
        ],
        vec!["eval", "--clip", &walk, "--verbose"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_puppetry"))
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes before the command has printed anything.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let (code, out, err) = puppetry(&["inspect", &p("cal.ron")]);
    assert_eq!(code, 0, "the calibration was saved whole: {err}");
    assert!(out.contains("LeftToeBase"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}
