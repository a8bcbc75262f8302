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
