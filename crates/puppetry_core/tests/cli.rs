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

#[test]
fn loop_synth_calibrate_apply_inspect() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("gp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    let dir = std::env::temp_dir().join(format!("gp-cli-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    let dir = std::env::temp_dir().join(format!("gp-cli-raw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    // docs/fidelity.md measures 9.66 degrees (realistic player, deterministic): a change that makes it worse by
    // more than 0.2 degrees must say so there and here.
    assert!(rms.is_finite() && rms <= 9.66 + 0.2, "{out}");
}

#[test]
fn outputs_never_overwrite_inputs() {
    let Some(walk) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("gp-cli-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
