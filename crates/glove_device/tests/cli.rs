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
        ("wiimote", "p5, virtual, synth[:HZ]"),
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
