//! The games' own files, corrupted: levels, evaluation sessions and results tables. None may panic; every
//! refusal names the file.

use glove_device::random::SplitMix64;
use glove_games::evaluation::{Session, parse_results};
use glove_games::level::Level;
use std::path::Path;

const HOSTILE: [&str; 12] = [
    "NaN", "inf", "-inf", "1e30", "-1", "0", "999999", "1e-30", "\"\"", "[]", "()", "-0",
];

/// `cases` corruptions of `text`: hostile numbers, or a cut anywhere.
fn corruptions(text: &str, cases: usize, seed: u64) -> Vec<String> {
    let nums = puppetry_testdata::number_spans(text);
    let mut rng = SplitMix64::new(seed);
    (0..cases)
        .map(|case| {
            let mut t = text.to_owned();
            if case % 3 == 2 || nums.is_empty() {
                let mut at = (rng.next_u64() % t.len().max(1) as u64) as usize;
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                t.truncate(at);
            } else {
                for _ in 0..1 + rng.next_u64() % 3 {
                    let (s, l) = nums[(rng.next_u64() % nums.len() as u64) as usize];
                    if s + l <= t.len() && t.is_char_boundary(s) && t.is_char_boundary(s + l) {
                        t.replace_range(s..s + l, HOSTILE[(rng.next_u64() % 12) as usize]);
                    }
                }
            }
            t
        })
        .collect()
}

#[test]
fn corrupt_levels_sessions_and_results_never_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut tried = 0;
    for level in ["hop", "zigzag", "maze"] {
        let path = root.join(format!("levels/{level}.ron"));
        let text = std::fs::read_to_string(&path).unwrap();
        for t in corruptions(&text, 1000, 3) {
            let r = std::panic::catch_unwind(|| Level::parse(&t, "bad.ron"));
            match r {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => assert!(e.to_string().contains("bad.ron"), "{e}"),
                Err(_) => panic!("a corrupt level panicked:\n{t}"),
            }
            tried += 1;
        }
    }
    let dir = std::env::temp_dir().join(format!("gp-files-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let session = std::fs::read_to_string(root.join("sessions/pilot.ron")).unwrap();
    let file = dir.join("session.ron");
    for t in corruptions(&session, 1000, 4) {
        std::fs::write(&file, &t).unwrap();
        match std::panic::catch_unwind(|| Session::load(&file)) {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => assert!(e.to_string().contains("session.ron"), "{e}"),
            Err(_) => panic!("a corrupt session panicked:\n{t}"),
        }
        tried += 1;
    }
    let results = format!(
        "{}\np1,glove,1,glove-bot,maze,maze.ron,1,61.5,3,true,0,0,false,false,3690\n\
         p1,keyboard,2,keyboard-bot,maze,maze.ron,2,48.25,1,true,0,0,false,false,2895\n",
        glove_games::evaluation::RESULTS_HEADER
    );
    assert!(
        parse_results(&results, Path::new("results.csv")).is_ok(),
        "the uncorrupted table must parse"
    );
    for t in corruptions(&results, 1000, 5) {
        match std::panic::catch_unwind(|| parse_results(&t, Path::new("results.csv"))) {
            Ok(Ok(_)) | Ok(Err(_)) => {}
            Err(_) => panic!("a corrupt results table panicked:\n{t}"),
        }
        tried += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("{tried} corrupt game files, none panicked");
}
