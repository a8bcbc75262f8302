//! The games' own files, corrupted: levels, evaluation sessions, results tables, saved paths and collisions,
//! questionnaire answers. None may panic; every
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
    tried += corrupt_trial_files(&dir);
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("{tried} corrupt game files, none panicked");
}

/// A saved trial's path and collisions, and a questionnaire's answers, corrupted: each is read back as what
/// was saved or refused with its file named, never a panic, never a number that is not finite, never an
/// answer off its scale.
fn corrupt_trial_files(dir: &Path) -> usize {
    use glove_games::questionnaire::Answers;
    use glove_games::trial_files::{read_collisions, read_path};
    let mut tried = 0;
    let path_text = "time_s,x,lift,z,heading_deg,speed\n0.0167,-6.2500,0.0000,-6.2300,0.000,0.0200\n\
                     0.0333,-6.2500,0.0100,-6.2000,1.500,0.0400\n";
    let marks_text = "time_s,x,z,obstacle\n2.5000,-6.1000,4.0000,wall\n7.2500,1.2000,-0.5000,box\n";
    let mut answers = Answers::new("P01", "glove");
    for (i, v) in [4, 2, 5, 1, 3, 3, 4, 2, 5, 1, 20, 35, 50, 10, 40, 15]
        .into_iter()
        .enumerate()
    {
        answers.set(i, v);
    }
    answers.complete = true;
    let answers_text = serde_json::to_string_pretty(&answers).unwrap();
    let (p, m, a) = (
        dir.join("t.path.csv"),
        dir.join("t.collisions.csv"),
        dir.join("t.questionnaire.json"),
    );
    for (file, text) in [
        (&p, path_text),
        (&m, marks_text),
        (&a, answers_text.as_str()),
    ] {
        for t in corruptions(text, 600, 6) {
            std::fs::write(file, &t).unwrap();
            let name = file.file_name().unwrap().to_string_lossy().to_string();
            let outcome = std::panic::catch_unwind(|| {
                if file == &p {
                    read_path(file).map(|points| {
                        assert!(points.iter().all(|q| {
                            [q.time, q.x, q.lift, q.z, q.heading, q.speed]
                                .iter()
                                .all(|v| v.is_finite())
                        }));
                    })
                } else if file == &m {
                    read_collisions(file).map(|marks| {
                        assert!(marks.iter().all(|c| c.x.is_finite() && c.z.is_finite()));
                    })
                } else {
                    Answers::load(file, "P01", "glove").map(|loaded| {
                        if let Some(l) = loaded {
                            assert!(l.sus.iter().flatten().all(|v| (1..=5).contains(v)));
                            assert!(l.tlx.iter().flatten().all(|v| *v <= 100 && v % 5 == 0));
                            assert!(l.sus_score().is_none_or(f64::is_finite));
                        }
                    })
                }
            });
            match outcome {
                Ok(Ok(())) => {}
                Ok(Err(e)) => assert!(e.contains(&name), "{e}"),
                Err(_) => panic!("a corrupt {name} panicked:\n{t}"),
            }
            tried += 1;
        }
    }
    tried
}
