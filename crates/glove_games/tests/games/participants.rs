//! Simulated participants (`--input participant-bot`): a session of four reproduces the paper's direction on
//! the bundled maze (the keyboard faster, fewer collisions with the glove), the report draws every saved
//! trial with its collisions marked, and `glove-games power` is deterministic for a seed.

use glove_games::character::CharacterKind;
use glove_games::choice::InputChoice;
use glove_games::evaluation::read_results;
use std::path::{Path, PathBuf};
use std::process::Command;

fn session_file(dir: &Path, participants: usize, trials: u32) -> PathBuf {
    let names: Vec<String> = (1..=participants).map(|i| format!("\"P{i:02}\"")).collect();
    let text = format!(
        "(version: 1, name: \"simulated\", level: \"maze.ron\", participants: [{}], \
         conditions: [Glove, Keyboard], trials: {trials}, practice_seconds: 30.0, results: \"out/r.csv\", \
         save_trials: true)",
        names.join(", ")
    );
    let file = dir.join("s.ron");
    std::fs::write(&file, text).unwrap();
    file
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn four_simulated_participants_show_the_papers_direction_and_every_trial_is_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let file = session_file(dir.path(), 4, 2);
    let mut seen = 0;
    let n = glove_games::headless::rehearse_session(
        &file,
        CharacterKind::Robot,
        InputChoice::ParticipantBot,
        None,
        |_| seen += 1,
    )
    .unwrap();
    assert_eq!((n, seen), (16, 16));
    let results = dir.path().join("out/r.csv");
    let rows = read_results(&results).unwrap().rows;
    assert_eq!(rows.len(), 16);
    let of = |c: &'static str| rows.iter().filter(move |r| r.condition == c);
    assert!(of("glove").all(|r| r.input == "participant-bot"));
    assert!(of("keyboard").all(|r| r.input == "participant-keyboard-bot"));
    let (glove_time, keyboard_time) = (
        mean(of("glove").map(|r| r.time_s)),
        mean(of("keyboard").map(|r| r.time_s)),
    );
    let (glove_coll, keyboard_coll) = (
        mean(of("glove").map(|r| f64::from(r.collisions))),
        mean(of("keyboard").map(|r| f64::from(r.collisions))),
    );
    eprintln!(
        "glove {glove_time:.2} s, {glove_coll:.2} collisions; keyboard {keyboard_time:.2} s, {keyboard_coll:.2}"
    );
    // The paper's Tables 1 and 2: the keyboard faster, the glove with fewer collisions.
    assert!(keyboard_time < glove_time);
    assert!(glove_coll < keyboard_coll);
    // People, not bots: the participants differ, and a participant's trials differ.
    let times: std::collections::HashSet<u64> = rows.iter().map(|r| r.time_s.to_bits()).collect();
    assert!(times.len() > 12, "{} distinct times of 16", times.len());
    // Every trial's picture, with as many collisions marked as were counted.
    let (pictures, notes) = glove_games::report_page::trial_pictures(&results, &rows, None);
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(pictures.len(), 16);
    for (p, r) in pictures.iter().zip(rows.iter().filter(|r| r.trial > 0)) {
        assert_eq!(
            p.svg.matches(r##"fill="#cc2222""##).count(),
            r.collisions as usize,
            "{}",
            p.stem
        );
    }
}

#[test]
fn the_power_of_a_session_is_the_same_for_the_same_seed() {
    let dir = tempfile::tempdir().unwrap();
    let file = session_file(dir.path(), 1, 1);
    let run = |seed: &str, keep: &Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_glove-games"))
            .arg("power")
            .arg(&file)
            .args(["--pool", "3", "--samples", "200", "--participants", "2..4"])
            .args(["--character", "robot", "--seed", seed, "--pool-results"])
            .arg(keep)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let pool = dir.path().join("pool.csv");
    let first = run("5", &pool);
    assert!(
        first.contains("pool of 3") && first.contains("time to goal (s): t-test"),
        "{first}"
    );
    assert_eq!(first.lines().count(), 2 + 3, "{first}");
    assert!(!first.contains("NaN"));
    // The pool is kept and resumed, not simulated again; the draws follow the seed.
    let before = std::fs::read(&pool).unwrap();
    assert_eq!(run("5", &pool), first);
    assert_eq!(std::fs::read(&pool).unwrap(), before);
    assert_eq!(read_results(&pool).unwrap().rows.len(), 3 * 2);
    // Bad options are refused before anything runs.
    let out = Command::new(env!("CARGO_BIN_EXE_glove-games"))
        .arg("power")
        .arg(&file)
        .args(["--participants", "1..5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("from 2 to 200"));
}
