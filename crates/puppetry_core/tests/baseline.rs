//! Never worse without knowing: `puppetry eval` on every shared clip, as a user runs it (both simulated
//! players, the 1€ filter on), against the committed baseline
//! `tests/data/fidelity_baseline.tsv`. A figure worse than its baseline by more than 0.2 degrees of leg RMS,
//! 0.5 percentage points of tempo or speed error, 0.05 of the body's speed of foot slide or 0.1% of the body's
//! height of foot tremble fails the test: a change that trades one clip for another
//! updates the baseline in the same commit and says so (`GLOVE_PUPPETRY_UPDATE_BASELINE=1 cargo test -p
//! puppetry_core --test baseline` rewrites it with what was measured). No shared take holds more than four
//! cycles (the longest loop cut from one is two), so the loop-length choice (`puppetry_core::prepare_reference`
//! between four cycles and the longest loop; `puppetry eval --loop-cycles N` fixes it) makes none and has no
//! second row here yet: a longer take added to the shared data gets one row per choice.

use std::path::{Path, PathBuf};
use std::process::Command;

const BASELINE: &str = "tests/data/fidelity_baseline.tsv";
const HEADER: &str = "clip\toptions\tplayer\tleg_rms_deg\ttempo_ratio_at_1.5\tspeed_error_percent\tfeet_slide\tfeet_tremble_percent\theld_out_deg";

/// One evaluation: what was run, and its figures.
#[derive(Clone, Debug, PartialEq)]
struct Figures {
    clip: String,
    options: String,
    player: String,
    leg_rms: f64,
    /// `None`: no period at 1.5x.
    tempo: Option<f64>,
    speed_percent: f64,
    /// The feet's slide during contacts (share of the body's speed) and tremble (% of the body's height).
    feet: Option<(f64, f64)>,
    /// The calibration's self-check on cycles it never fitted, degrees.
    held_out: Option<f64>,
}

impl Figures {
    fn line(&self) -> String {
        let (slide, tremble) = self.feet.map_or(("-".into(), "-".into()), |(s, t)| {
            (format!("{s:.2}"), format!("{t:.2}"))
        });
        format!(
            "{}\t{}\t{}\t{:.2}\t{}\t{:.1}\t{slide}\t{tremble}\t{}",
            self.clip,
            self.options,
            self.player,
            self.leg_rms,
            self.tempo.map_or("-".into(), |t| format!("{t:.3}")),
            self.speed_percent,
            self.held_out.map_or("-".into(), |h| format!("{h:.2}"))
        )
    }
}

fn parse_baseline(text: &str) -> Vec<Figures> {
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(HEADER),
        "{BASELINE}: the first line is the header"
    );
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let c: Vec<&str> = l.split('\t').collect();
            assert_eq!(c.len(), 9, "{BASELINE}:{}: nine tab-separated cells", i + 2);
            let num = |s: &str| -> f64 {
                s.parse()
                    .unwrap_or_else(|_| panic!("{BASELINE}:{}: {s:?} is not a number", i + 2))
            };
            Figures {
                clip: c[0].into(),
                options: c[1].into(),
                player: c[2].into(),
                leg_rms: num(c[3]),
                tempo: (c[4] != "-").then(|| num(c[4])),
                speed_percent: num(c[5]),
                feet: (c[6] != "-").then(|| (num(c[6]), num(c[7]))),
                held_out: (c[8] != "-").then(|| num(c[8])),
            }
        })
        .collect()
}

/// The clip's path: `mocap/NAME` in the shared mocap folder (`None` when missing outside CI), else relative
/// to the repository (`assets/clips/...`).
fn clip_path(clip: &str) -> Option<String> {
    let (file, anim) = clip
        .split_once('#')
        .map_or((clip, None), |(f, a)| (f, Some(a)));
    let path: PathBuf = match file.strip_prefix("mocap/") {
        Some(name) => puppetry_testdata::mocap(name)?,
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(file),
    };
    Some(match anim {
        Some(a) => format!("{}#{a}", path.display()),
        None => path.display().to_string(),
    })
}

fn number_after<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let at = text.find(key)? + key.len();
    text[at..].split_whitespace().next()
}

/// Run `puppetry eval` as a user runs it and read its figures.
fn measure(row: &Figures) -> Option<Figures> {
    let path = clip_path(&row.clip)?;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_puppetry"));
    cmd.args(["eval", "--clip", &path, "--player", &row.player]);
    if row.options != "-" {
        cmd.args(row.options.split(' '));
    }
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "puppetry eval {} {}: {}",
        row.clip,
        row.options,
        String::from_utf8_lossy(&out.stderr)
    );
    let leg = number_after(&text, "leg RMS ").and_then(|v| v.parse().ok());
    let tempo = number_after(&text, "period ratio ").and_then(|v| v.parse().ok());
    let speed =
        number_after(&text, "root speed error ").and_then(|v| v.trim_end_matches('%').parse().ok());
    let slide = number_after(&text, "slide during contacts ").and_then(|v| v.parse().ok());
    let tremble =
        number_after(&text, "tremble ").and_then(|v| v.trim_end_matches('%').parse().ok());
    let feet = slide.zip(tremble);
    let held_out = number_after(&text, "self-check: ").and_then(|v| v.parse().ok());
    let (Some(leg_rms), Some(speed_percent)) = (leg, speed) else {
        panic!("puppetry eval {}: no figures in {text}", row.clip);
    };
    Some(Figures {
        leg_rms,
        tempo,
        speed_percent,
        feet,
        held_out,
        ..row.clone()
    })
}

/// Why `now` is worse than `then` beyond the tolerances, if it is.
fn worse(then: &Figures, now: &Figures) -> Vec<String> {
    let mut out = Vec::new();
    if now.leg_rms > then.leg_rms + 0.2 {
        out.push(format!(
            "leg RMS {:.2} deg, baseline {:.2}",
            now.leg_rms, then.leg_rms
        ));
    }
    let off = |t: Option<f64>| t.map(|t| 100.0 * (t / 1.5 - 1.0).abs());
    match (off(then.tempo), off(now.tempo)) {
        (Some(a), Some(b)) if b > a + 0.5 => {
            out.push(format!("tempo {b:.2}% off 1.5, baseline {a:.2}%"));
        }
        (Some(_), None) => out.push("no period at 1.5x any more".into()),
        _ => {}
    }
    match (then.feet, now.feet) {
        (Some((s0, t0)), Some((s1, t1))) => {
            if s1 > s0 + 0.05 {
                out.push(format!(
                    "feet slide {s1:.2} of the body's speed, baseline {s0:.2}"
                ));
            }
            if t1 > t0 + 0.1 {
                out.push(format!(
                    "feet tremble {t1:.2}% of the body's height, baseline {t0:.2}%"
                ));
            }
        }
        (Some(_), None) => out.push("no feet figures any more".into()),
        _ => {}
    }
    match (then.held_out, now.held_out) {
        (Some(a), Some(b)) if b > a + 0.2 => {
            out.push(format!(
                "self-check {b:.2} deg on cycles never fitted, baseline {a:.2}"
            ));
        }
        (Some(_), None) => out.push("no self-check any more".into()),
        _ => {}
    }
    if now.speed_percent > then.speed_percent + 0.5 {
        out.push(format!(
            "speed error {:.1}%, baseline {:.1}%",
            now.speed_percent, then.speed_percent
        ));
    }
    out
}

#[test]
fn no_figure_of_puppetry_eval_is_worse_than_its_committed_baseline() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(BASELINE);
    let baseline = parse_baseline(&std::fs::read_to_string(&file).unwrap());
    assert!(baseline.len() >= 26, "every shared clip, both players");
    // Two at a time (the machine's cores); each run is a separate process, as a user runs it.
    let chunks: Vec<&[Figures]> = baseline.chunks(baseline.len().div_ceil(2)).collect();
    let measured: Vec<(Figures, Option<Figures>)> = std::thread::scope(|s| {
        let handles: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|r| (r.clone(), measure(r)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let mut table = format!("{HEADER}\n");
    let mut failures = Vec::new();
    let mut better = Vec::new();
    for (then, now) in &measured {
        let Some(now) = now else {
            table.push_str(&then.line());
            table.push('\n');
            continue;
        };
        table.push_str(&now.line());
        table.push('\n');
        for why in worse(then, now) {
            failures.push(format!(
                "{} {} ({}): {why}",
                then.clip, then.options, then.player
            ));
        }
        if !worse(now, then).is_empty() {
            better.push(format!("{} {} ({})", then.clip, then.options, then.player));
        }
    }
    eprintln!("measured:\n{table}");
    if std::env::var_os("GLOVE_PUPPETRY_UPDATE_BASELINE").is_some() {
        glove_data::files::write_file(&file, table.as_bytes()).unwrap();
        eprintln!("{BASELINE} rewritten with the figures measured");
        return;
    }
    if !better.is_empty() {
        eprintln!(
            "better than the baseline (update {BASELINE} to keep the gain): {}",
            better.join("; ")
        );
    }
    assert!(
        failures.is_empty(),
        "worse than the committed baseline ({BASELINE}):\n  {}\nIf the trade is intended, update the \
         baseline in the same commit (GLOVE_PUPPETRY_UPDATE_BASELINE=1) and say so in its message.",
        failures.join("\n  ")
    );
}

#[test]
fn a_worse_figure_is_seen_and_noise_is_not() {
    let then = Figures {
        clip: "c".into(),
        options: "-".into(),
        player: "realistic".into(),
        leg_rms: 3.63,
        tempo: Some(1.497),
        speed_percent: 1.1,
        feet: Some((0.11, 1.11)),
        held_out: Some(2.5),
    };
    assert!(worse(&then, &then).is_empty());
    let slightly = Figures {
        leg_rms: 3.8,
        tempo: Some(1.5),
        speed_percent: 1.5,
        ..then.clone()
    };
    assert!(worse(&then, &slightly).is_empty(), "within the tolerances");
    let regressed = Figures {
        leg_rms: 3.9,
        tempo: Some(1.52),
        speed_percent: 1.7,
        feet: Some((0.2, 1.3)),
        held_out: Some(2.8),
        ..then.clone()
    };
    assert_eq!(
        worse(&then, &regressed).len(),
        6,
        "{:?}",
        worse(&then, &regressed)
    );
    let lost = Figures {
        tempo: None,
        ..then.clone()
    };
    assert_eq!(
        worse(&then, &lost),
        vec!["no period at 1.5x any more".to_string()]
    );
    assert_eq!(
        parse_baseline(&format!("{HEADER}\n{}\n", then.line())),
        vec![then]
    );
}
