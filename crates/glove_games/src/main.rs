//! `glove-games`: the glove-puppetry games, their headless runs, evaluation sessions and reports.
//!
//! ```text
//! glove-games                                  the launcher (pick a game, character, input, profile, session)
//! glove-games play --game hop|zigzag|maze [--level FILE.ron] [--input INPUT] [--character expressive|robot|dog]
//!                  [--profile NAME] [--keys faster=Up,...] [--save-trial DIR]
//!                  [--screenshot OUT.png [--frames N] [--also F:OUT.png]]
//! glove-games run --headless --game maze [--level FILE.ron] --input glove-bot|keyboard-bot [--seed N]
//!                 [--character expressive|robot|dog] [--hop-lead M] [--replay REC.csv --calibration CAL.ron]
//!                 [--results OUT.csv] [--save-trial DIR]
//! glove-games session SESSION.ron --headless [--results OUT.csv]
//! glove-games report RESULTS.csv [--chart OUT.svg]
//! glove-games levels [DIR]
//! glove-games monitor [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv] [--screenshot OUT.png]
//! glove-games --demo fox|cesium|expressive|robot|dog [--fox PATH/Fox.glb] [--cesium PATH/CesiumMan.glb]
//!                 [--expressive PATH/RobotExpressive.glb] [--source bot|...]
//!             [--countdown SECONDS] [--record-cycles N] [--review]
//! ```
//!
//! INPUT is `keyboard`, `p5`, `virtual`, `replay:FILE.csv`, `glove-bot` or `keyboard-bot`. `run` prints the
//! trial's result as one line of JSON on stdout.

use glove_games::bots::GloveBotSettings;
use glove_games::character::CharacterKind;
use glove_games::controls::{ControlMode, PlayerSetup};
use glove_games::evaluation::{ResultsWriter, Session};
use glove_games::game::TrialInfo;
use glove_games::keyboard::KeyBindings;
use glove_games::launcher::{InputChoice, LauncherChoice};
use glove_games::level::{GameKind, Level};
use glove_games::monitor::monitor_app;
use glove_games::play::{PlayOptions, play_app};
use glove_games::screenshot::ScreenshotRequest;
use glove_games::source_args::SourceChoice;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        None => launch(PlayOptions {
            launcher: true,
            choice: LauncherChoice::default(),
            screenshot: None,
        }),
        Some("play") => play(&args[1..]),
        Some("launcher") => launcher(&args[1..]),
        Some("run") => run(&args[1..]),
        Some("session") => session(&args[1..]),
        Some("report") => report(&args[1..]),
        Some("levels") => levels(&args[1..]),
        Some("monitor") => return demos(args[1..].to_vec()),
        Some("-h" | "--help") => {
            println!("{}", USAGE);
            Ok(())
        }
        Some(_) => return demos(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glove-games: {e}");
            ExitCode::from(2)
        }
    }
}

const USAGE: &str =
    "glove-games [play|run|session|report|levels|monitor] ... (see the crate docs or docs/games.md)
  glove-games                       the launcher
  glove-games play --game maze --input keyboard
  glove-games run --headless --game maze --input glove-bot --seed 1 [--results OUT.csv]
  glove-games session assets/sessions/pilot.ron --headless
  glove-games report RESULTS.csv --chart chart.svg
  glove-games levels";

/// Command-line options shared by `play` and `run`.
#[derive(Default)]
struct Options {
    game: Option<GameKind>,
    level: Option<PathBuf>,
    input: Option<String>,
    character: Option<String>,
    seed: u64,
    hop_lead: Option<f32>,
    replay: Option<PathBuf>,
    calibration: Option<PathBuf>,
    results: Option<PathBuf>,
    save_trial: Option<PathBuf>,
    headless: bool,
    profile: Option<String>,
    keys: Option<String>,
    screenshot: Option<PathBuf>,
    frames: u32,
    also: Vec<(u32, PathBuf)>,
    positional: Vec<String>,
    chart: Option<PathBuf>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        seed: 1,
        frames: 240,
        ..Default::default()
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{a} needs a value"))
        };
        let num = |v: String, what: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{what} {v:?} is not a number"))
        };
        match a.as_str() {
            "--game" => o.game = Some(GameKind::parse(&value()?)?),
            "--level" => o.level = Some(value()?.into()),
            "--input" => o.input = Some(value()?),
            "--character" => o.character = Some(value()?),
            "--seed" => {
                let v = value()?;
                o.seed = v
                    .parse()
                    .map_err(|_| format!("--seed {v:?} is not a whole number"))?;
            }
            "--hop-lead" => o.hop_lead = Some(num(value()?, "--hop-lead")? as f32),
            "--replay" => o.replay = Some(value()?.into()),
            "--calibration" => o.calibration = Some(value()?.into()),
            "--results" => o.results = Some(value()?.into()),
            "--save-trial" => o.save_trial = Some(value()?.into()),
            "--headless" => o.headless = true,
            "--profile" => o.profile = Some(value()?),
            "--keys" => o.keys = Some(value()?),
            "--screenshot" => o.screenshot = Some(value()?.into()),
            "--frames" => o.frames = num(value()?, "--frames")? as u32,
            "--chart" => o.chart = Some(value()?.into()),
            "--also" => {
                let v = value()?;
                let (f, p) = v
                    .split_once(':')
                    .ok_or_else(|| format!("--also {v:?}: use FRAME:OUT.png"))?;
                let f = num(f.to_owned(), "--also frame")? as u32;
                o.also.push((f, p.into()));
            }
            flag if flag.starts_with("--") => {
                return Err(format!("unknown option {flag:?}; see --help"));
            }
            other => o.positional.push(other.to_owned()),
        }
    }
    Ok(o)
}

impl Options {
    /// The first positional argument as a path, or `usage` as the error.
    fn file(&self, usage: &str) -> Result<PathBuf, String> {
        self.positional
            .first()
            .map(PathBuf::from)
            .ok_or_else(|| usage.to_owned())
    }

    fn level(&self) -> Result<Level, String> {
        let path = match (&self.level, self.game) {
            (Some(p), _) => p.clone(),
            (None, Some(g)) => g.default_level(),
            (None, None) => {
                return Err("say which game: --game hop|zigzag|maze (or --level FILE.ron)".into());
            }
        };
        let level = Level::load(&path).map_err(|e| e.to_string())?;
        if let Some(g) = self.game
            && g != level.game
        {
            return Err(format!(
                "{} is a {} level, not {}",
                path.display(),
                level.game.name(),
                g.name()
            ));
        }
        Ok(level)
    }

    fn character(&self) -> Result<CharacterKind, String> {
        self.character
            .as_deref()
            .map_or(Ok(CharacterKind::default()), CharacterKind::parse)
    }
}

fn launch(options: PlayOptions) -> Result<(), String> {
    play_app(options)?.run();
    Ok(())
}

fn screenshot_request(o: &Options) -> Option<glove_games::screenshot::ScreenshotRequest> {
    o.screenshot
        .clone()
        .map(|path| glove_games::screenshot::ScreenshotRequest {
            path,
            after_frames: o.frames,
            exit_after: Some(15),
            also: o.also.clone(),
        })
}

/// The launcher, optionally with a screenshot (for the docs and the rendering test).
fn launcher(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    launch(PlayOptions {
        launcher: true,
        choice: LauncherChoice::default(),
        screenshot: screenshot_request(&o),
    })
}

fn play(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let level_path = match (&o.level, o.game) {
        (Some(p), _) => p.clone(),
        (None, Some(g)) => g.default_level(),
        (None, None) => GameKind::Maze.default_level(),
    };
    let (input, replay) = InputChoice::parse(o.input.as_deref().unwrap_or("keyboard"))?;
    let choice = LauncherChoice {
        level: level_path,
        character: o.character()?,
        input,
        replay,
        profile: o.profile.clone().unwrap_or_else(|| "player".into()),
        ..Default::default()
    };
    let screenshot = screenshot_request(&o);
    let mut app = play_app(PlayOptions {
        launcher: false,
        choice,
        screenshot,
    })?;
    if let Some(k) = &o.keys {
        app.insert_resource(KeyBindings::parse(k)?);
    }
    if let Some(dir) = &o.save_trial {
        app.insert_resource(glove_games::session::SaveTrials(dir.clone()));
    }
    app.run();
    Ok(())
}

fn run(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    if !o.headless {
        return play(args);
    }
    let level = o.level()?;
    let character = o.character()?;
    let input = o.input.as_deref().unwrap_or(if o.replay.is_some() {
        "replay"
    } else {
        "glove-bot"
    });
    let mode = match (input, &o.replay) {
        (_, Some(rec)) => {
            let recording = glove_device::Recording::load(rec).map_err(|e| e.to_string())?;
            ControlMode::Replay(Arc::new(recording))
        }
        ("glove-bot", None) => {
            let mut bot = GloveBotSettings {
                seed: o.seed,
                ..Default::default()
            };
            if let Some(l) = o.hop_lead {
                bot.hop_lead = l;
            }
            ControlMode::GloveBot(bot)
        }
        ("keyboard-bot", None) => ControlMode::KeyboardBot,
        (other, None) => {
            return Err(format!(
                "headless runs take --input glove-bot or keyboard-bot, or --replay REC.csv (not {other:?}); a person plays with `glove-games play`"
            ));
        }
    };
    let mut setup = PlayerSetup::prepared(mode, character)?;
    if let ControlMode::Replay(_) = setup.mode {
        let cal = match &o.calibration {
            Some(p) => puppetry_core::Profile::load(p).map_err(|e| e.to_string())?,
            None => {
                // A recording saved next to its calibrations (`--save-trial`) replays with them.
                let rec = o.replay.as_ref().expect("replay mode has a recording");
                let name = rec.file_name().and_then(|f| f.to_str()).unwrap_or("");
                let guess = [".profile.ron", ".calibration.ron"]
                    .map(|ext| rec.with_file_name(name.replace(".glove.csv", ext)))
                    .into_iter()
                    .find(|p| name.ends_with(".glove.csv") && p.exists());
                match guess {
                    Some(p) => puppetry_core::Profile::load(&p).map_err(|e| e.to_string())?,
                    None => return Err("--replay needs the calibrations the trial was played with: --calibration FILE (a .profile.ron or .calibration.ron)".into()),
                }
            }
        };
        setup.calibration = Some(Arc::new(cal));
    }
    let calibration = setup.calibration.clone();
    let info = TrialInfo {
        input: setup.mode.name().into(),
        condition: setup.mode.condition().into(),
        seed: o.seed,
        ..Default::default()
    };
    let run = glove_games::headless::run_headless(level, setup, info)?;
    println!(
        "{}",
        serde_json::to_string(&run.result).map_err(|e| e.to_string())?
    );
    if let Some(dir) = &o.save_trial {
        glove_games::headless::save_trial(dir, "trial", &run, calibration.as_deref())?;
    }
    if let Some(path) = &o.results {
        ResultsWriter::open(path)
            .and_then(|mut w| w.append(&run.result))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn session(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let file = o.file("say which session: glove-games session SESSION.ron --headless")?;
    let s = Session::load(&file).map_err(|e| e.to_string())?;
    if !o.headless {
        let choice = LauncherChoice {
            session: file.display().to_string(),
            ..Default::default()
        };
        return launch(PlayOptions {
            launcher: true,
            choice,
            screenshot: None,
        });
    }
    let level = Level::load(s.level_path(&file)).map_err(|e| e.to_string())?;
    let results = o
        .results
        .clone()
        .unwrap_or_else(|| Session::resolve(&file, &s.results));
    let existing =
        glove_games::evaluation::read_results_if_any(&results).map_err(|e| e.to_string())?;
    if let Some(partial) = &existing.incomplete {
        eprintln!(
            "glove-games: an interrupted row is dropped and its trial run again: {partial:?}"
        );
    }
    let done = existing.rows;
    let mut writer = ResultsWriter::open(&results).map_err(|e| e.to_string())?;
    let pending = s.pending(&done);
    eprintln!(
        "glove-games: session {:?}: {} trials done, {} to run (bots play: glove-bot and keyboard-bot)",
        s.name,
        done.len(),
        pending.iter().filter(|t| !t.is_practice()).count()
    );
    for t in pending.into_iter().filter(|t| !t.is_practice()) {
        let seed = 1000 * (t.participant_index as u64 + 1) + u64::from(t.trial);
        let mode = match t.condition {
            glove_games::evaluation::Condition::Glove => ControlMode::GloveBot(GloveBotSettings {
                seed,
                ..Default::default()
            }),
            glove_games::evaluation::Condition::Keyboard => ControlMode::KeyboardBot,
        };
        let setup = PlayerSetup::prepared(mode, o.character()?)?;
        let calibration = setup.calibration.clone();
        let info = TrialInfo {
            input: setup.mode.name().into(),
            condition: t.condition.name().into(),
            participant: t.participant.clone(),
            trial: t.trial,
            seed,
            practice: false,
        };
        let run = glove_games::headless::run_headless(level.clone(), setup, info)?;
        if s.save_trials {
            glove_games::headless::save_trial(
                &glove_games::evaluation::trials_dir(&results),
                &t.stem(),
                &run,
                calibration.as_deref(),
            )?;
        }
        writer.append(&run.result).map_err(|e| e.to_string())?;
        println!(
            "{}",
            serde_json::to_string(&run.result).map_err(|e| e.to_string())?
        );
    }
    Ok(())
}

fn report(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let file = o.file("say which results: glove-games report RESULTS.csv [--chart OUT.svg]")?;
    let results = glove_games::evaluation::read_results(&file).map_err(|e| e.to_string())?;
    if let Some(p) = &results.incomplete {
        eprintln!("glove-games: ignoring an interrupted last row: {p:?}");
    }
    if results.rows.iter().all(|r| r.trial == 0) {
        return Err(format!("{}: no timed trials to report", file.display()));
    }
    print!("{}", glove_games::report::render(&results.rows));
    if let Some(chart) = &o.chart {
        std::fs::write(chart, glove_games::report::chart_svg(&results.rows))
            .map_err(|e| format!("{}: {e}", chart.display()))?;
        eprintln!("glove-games: chart written to {}", chart.display());
    }
    Ok(())
}

fn levels(args: &[String]) -> Result<(), String> {
    let dir = args.first().map_or_else(
        || glove_games::level::assets_dir().join("levels"),
        PathBuf::from,
    );
    let mut bad = 0;
    for (path, level) in Level::list(&dir) {
        match level {
            Ok(l) => println!("{}: {} ({})", path.display(), l.name, l.game.name()),
            Err(e) => {
                bad += 1;
                println!("{e}");
            }
        }
    }
    if bad > 0 {
        return Err(format!(
            "{bad} level file(s) in {} have errors",
            dir.display()
        ));
    }
    Ok(())
}

fn demos(raw: Vec<String>) -> ExitCode {
    let mut args = raw.into_iter();
    let mut source = SourceChoice::Virtual;
    let mut screenshot: Option<std::path::PathBuf> = None;
    let mut frames = 120u32;
    let mut demo: Option<String> = None;
    let mut fox = std::path::PathBuf::from("../shared/data/mocap/Fox.glb");
    let mut cesium = std::path::PathBuf::from("../shared/data/mocap/CesiumMan.glb");
    let mut expressive =
        glove_games::character::mocap_dir().join(glove_games::character::EXPRESSIVE_FILE);
    let mut fox_source = "bot".to_owned();
    let mut record_cycles = 8.0f32;
    let mut countdown = 1.0f32;
    let mut auto_accept = true;
    let mut also: Vec<(u32, std::path::PathBuf)> = Vec::new();
    while let Some(arg) = args.next() {
        let value = |args: &mut std::vec::IntoIter<String>| {
            args.next().ok_or_else(|| format!("{arg} needs a value"))
        };
        let result = match arg.as_str() {
            "--source" => value(&mut args).and_then(|v| {
                fox_source.clone_from(&v);
                if v == "bot" {
                    Ok(())
                } else {
                    SourceChoice::parse(&v).map(|s| source = s)
                }
            }),
            "--demo" => value(&mut args).map(|v| demo = Some(v)),
            "--review" => {
                auto_accept = false;
                Ok(())
            }
            "--fox" => value(&mut args).map(|v| fox = v.into()),
            "--cesium" => value(&mut args).map(|v| cesium = v.into()),
            "--expressive" => value(&mut args).map(|v| expressive = v.into()),
            "--record-cycles" => value(&mut args).and_then(|v| {
                v.parse()
                    .map(|n| record_cycles = n)
                    .map_err(|_| format!("--record-cycles {v:?} is not a number"))
            }),
            "--countdown" => value(&mut args).and_then(|v| {
                v.parse()
                    .ok()
                    .filter(|s: &f32| s.is_finite() && *s >= 0.0)
                    .map(|s| countdown = s)
                    .ok_or_else(|| format!("--countdown {v:?} is not a number of seconds"))
            }),
            "--also" => value(&mut args).and_then(|v| {
                let (f, p) = v
                    .split_once(':')
                    .ok_or_else(|| format!("--also {v:?}: use FRAME:OUT.png"))?;
                let f = f
                    .parse()
                    .map_err(|_| format!("--also {v:?}: {f:?} is not a frame number"))?;
                also.push((f, p.into()));
                Ok(())
            }),
            "--screenshot" => value(&mut args).map(|v| screenshot = Some(v.into())),
            "--frames" => value(&mut args).and_then(|v| {
                v.parse()
                    .map(|n| frames = n)
                    .map_err(|_| format!("--frames {v:?} is not a number"))
            }),
            "-h" | "--help" => {
                println!(
                    "glove-games [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv] [--screenshot OUT.png [--frames N]]"
                );
                return ExitCode::SUCCESS;
            }
            other => Err(format!("unknown argument {other:?}; see --help")),
        };
        if let Err(e) = result {
            eprintln!("glove-games: {e}");
            return ExitCode::from(2);
        }
    }
    let request = screenshot.map(|path| ScreenshotRequest {
        path,
        after_frames: frames,
        exit_after: Some(15),
        also,
    });
    match demo.as_deref() {
        None => {
            monitor_app(&source, request).run();
        }
        Some(kind @ ("fox" | "cesium" | "expressive" | "robot" | "dog")) => {
            let settings = puppetry::PuppetrySettings {
                auto_accept,
                record_cycles,
                countdown,
                ..Default::default()
            };
            let app = if kind == "fox" {
                glove_games::puppet_demo::fox_app(&fox, &fox_source, settings)
            } else if kind == "cesium" {
                glove_games::puppet_demo::cesium_app(&cesium, &fox_source, settings)
            } else if kind == "expressive" {
                glove_games::puppet_demo::expressive_app(&expressive, &fox_source, settings)
            } else {
                glove_games::puppet_demo::robot_app(&fox_source, settings, kind == "dog")
            };
            match app {
                Ok(mut app) => {
                    if let Some(r) = request {
                        app.add_plugins(glove_games::screenshot::ScreenshotPlugin(r));
                    }
                    app.run();
                }
                Err(e) => {
                    eprintln!("glove-games: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        Some(other) => {
            eprintln!(
                "glove-games: unknown demo {other:?}; the demos are: fox, cesium, expressive, robot, dog"
            );
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
