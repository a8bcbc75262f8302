//! The `glove-games` command line: headless runs, sessions (killed mid-run and resumed), reports, levels.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glove-games"))
}

/// The output of a command that must succeed (its stderr shown when it does not).
fn succeeded(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn temp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The complete data rows of a results file (after its format line and header).
fn rows(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    complete
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_headless_run_prints_one_json_line_and_appends_to_the_results() {
    let dir = temp("run");
    let results = dir.join("r.csv");
    for _ in 0..2 {
        let out = succeeded(
            exe()
                .args([
                    "run",
                    "--headless",
                    "--game",
                    "maze",
                    "--input",
                    "glove-bot",
                ])
                .args(["--seed", "1", "--results"])
                .arg(&results)
                .output()
                .unwrap(),
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        assert_eq!(stdout.lines().count(), 1, "{stdout}");
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        assert_eq!(v["reached_goal"], true);
        assert_eq!(v["game"], "maze");
        assert!(v["time_s"].as_f64().unwrap() > 10.0);
    }
    let r = rows(&results);
    assert_eq!(r.len(), 2);
    assert_eq!(r[0], r[1], "same seed, same row");
}

#[test]
fn bad_command_lines_say_what_is_wrong() {
    let cases: [(&[&str], &str); 8] = [
        (
            &["run", "--headless", "--game", "chess"],
            "the games are hop, zigzag and maze",
        ),
        (
            &["run", "--headless", "--game", "maze", "--input", "keyboard"],
            "a person plays",
        ),
        (
            &[
                "run",
                "--headless",
                "--game",
                "maze",
                "--replay",
                "/nonexistent.csv",
            ],
            "nonexistent.csv",
        ),
        (&["report", "/nonexistent.csv"], "nonexistent.csv"),
        (
            &["run", "--headless", "--game", "maze", "--seed", "x"],
            "invalid value 'x' for '--seed <SEED>'",
        ),
        // One vocabulary for glove sources: a wrong one lists them all.
        (
            &["play", "--input", "wiimote"],
            "use keyboard, keyboard-bot, participant-bot, participant-keyboard-bot or a glove: p5, serial:PATH[:BAUD[:MAX]], virtual, synth[:HZ], udp[:PORT], replay:FILE.csv or bot",
        ),
        (
            &["monitor", "--source", "synth:-3"],
            "the cadence is a number of Hz above 0",
        ),
        (&["monitor", "--source", "bot"], "--input bot"),
    ];
    for (args, want) in cases {
        let out = exe().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// Subcommands with their own help; the command lines of earlier releases still reach the same commands.
#[test]
fn subcommands_have_help_and_old_command_lines_still_work() {
    let out = succeeded(exe().arg("--help").output().unwrap());
    let help = String::from_utf8_lossy(&out.stdout);
    for command in [
        "launcher", "play", "run", "session", "report", "levels", "monitor", "demo",
    ] {
        assert!(help.contains(command), "{help}");
    }
    let out = succeeded(exe().args(["demo", "--help"]).output().unwrap());
    let demo = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        demo.contains("expressive") && demo.contains("--source"),
        "{demo}"
    );
    // `--demo fox ...` is `demo fox ...`, and `--source ...` alone is the monitor.
    let out = succeeded(
        exe()
            .args(["--demo", "robot", "--source", "bot", "--help"])
            .output()
            .unwrap(),
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout), demo);
    let out = succeeded(
        exe()
            .args(["--source", "synth:1.5", "--help"])
            .output()
            .unwrap(),
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("glove monitor"));
}

#[test]
fn the_bundled_levels_check_out() {
    let out = succeeded(exe().arg("levels").output().unwrap());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in ["hop.ron", "maze.ron", "zigzag.ron"] {
        assert!(text.contains(name), "{text}");
    }
    let dir = temp("levels");
    std::fs::write(
        dir.join("broken.ron"),
        "(version: 1, name: \"b\", game: Maze,",
    )
    .unwrap();
    let out = exe().arg("levels").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stdout).contains("broken.ron:"));
}

/// A session of two participants (`P01`, `P02`), glove and keyboard, `trials` timed trials each with
/// `practice` seconds of practice, results in `results.csv` beside it.
pub(crate) fn write_session(dir: &Path, trials: u32, practice: f32) -> PathBuf {
    let file = dir.join("session.ron");
    std::fs::write(
        &file,
        format!(
            r#"(
    version: 1,
    name: "test session",
    level: "maze.ron",
    participants: ["P01", "P02"],
    conditions: [Glove, Keyboard],
    trials: {trials},
    practice_seconds: {practice:?},
    results: "results.csv",
    save_trials: true,
)"#
        ),
    )
    .unwrap();
    file
}

/// Kill a headless session after its second finished trial: every finished trial is in the file, complete;
/// running the session again finishes the rest without repeating any.
#[test]
fn a_killed_session_loses_at_most_the_unfinished_trial_and_resumes() {
    let dir = temp("session");
    let file = write_session(&dir, 2, 30.0);
    let results = dir.join("results.csv");
    let mut child = exe()
        .arg("session")
        .arg(&file)
        .arg("--headless")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while rows(&results).len() < 2 {
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "no trials finished"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the session ended before the kill"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = glove_games::evaluation::read_results(&results).unwrap();
    assert!(before.incomplete.is_none(), "a row was torn");
    let n = before.rows.len();
    assert!((2..8).contains(&n), "{n} rows");
    // The counterbalanced order: P01 glove first.
    assert_eq!(before.rows[0].participant, "P01");
    assert_eq!(before.rows[0].condition, "glove");
    // Each finished glove trial's recording was saved for replay.
    assert!(dir.join("results.trials/P01_glove_1.glove.csv").is_file());
    succeeded(
        exe()
            .arg("session")
            .arg(&file)
            .arg("--headless")
            .output()
            .unwrap(),
    );
    let after = glove_games::evaluation::read_results(&results).unwrap();
    assert_eq!(
        after.rows.len(),
        8,
        "2 participants x 2 conditions x 2 trials"
    );
    assert_eq!(
        &after.rows[..n],
        &before.rows[..],
        "finished trials are kept, not re-run"
    );
    let mut keys: Vec<_> = after
        .rows
        .iter()
        .map(|r| (r.participant.clone(), r.condition.clone(), r.trial))
        .collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 8, "no trial twice");
    // P02 starts with the keyboard.
    let p2: Vec<_> = after
        .rows
        .iter()
        .filter(|r| r.participant == "P02")
        .collect();
    assert_eq!(p2[0].condition, "keyboard");

    // The report prints both tables and writes the chart.
    let chart = dir.join("chart.svg");
    let out = succeeded(
        exe()
            .arg("report")
            .arg(&results)
            .arg("--chart")
            .arg(&chart)
            .output()
            .unwrap(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Table 1") && text.contains("Table 2"),
        "{text}"
    );
    assert!(text.contains("P01") && text.contains("P02") && text.contains("std. dev."));
    assert!(std::fs::read_to_string(&chart).unwrap().starts_with("<svg"));
    // Kept for docs/evaluation.md.
    let _ = std::fs::copy(
        &chart,
        Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_chart.svg"),
    );
    let _ = std::fs::write(
        Path::new(env!("CARGO_TARGET_TMPDIR")).join("report.txt"),
        text.as_bytes(),
    );
}
