//! `glove-games`: the glove-puppetry games, their headless runs, evaluation sessions and reports, the glove
//! monitor and the puppet demos. `glove-games --help` (and `glove-games COMMAND --help`) say it all; with no
//! command it opens the launcher.
//!
//! Glove sources have one vocabulary in every tool: `p5`, `virtual`, `synth[:HZ]`, `udp[:PORT]`,
//! `replay:FILE.csv` and `bot` (`--source` of `monitor` and `demo`; `--input` of `play` and `run`, which also
//! take `keyboard` and `keyboard-bot`). `run --headless` prints the trial's result as one line of JSON.

use clap::{Args, Parser, Subcommand, ValueEnum};
use glove_device::GloveSourceSpec;
use glove_device::options::{whole_within, within_f32};
use glove_games::character::CharacterKind;
use glove_games::choice::{InputChoice, LauncherChoice};
use glove_games::evaluation::{ResultsWriter, Session};
use glove_games::game::TrialInfo;
use glove_games::keyboard::KeyBindings;
use glove_games::level::{GameKind, Level};
use glove_games::play::{PlayOptions, play_app};
use glove_games::screenshot::ScreenshotRequest;
use glove_games::setup::GloveBotSettings;
use glove_games::setup::{ControlMode, PlayerSetup};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "glove-games",
    version,
    about = "The glove-puppetry games (hop, zigzag, maze), their evaluation sessions, the glove monitor and the puppet demos",
    after_help = "With no command: the launcher. Glove sources: p5, virtual, synth[:HZ], udp[:PORT], replay:FILE.csv, bot."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// The launcher: pick a game, a character, an input and a profile, or an evaluation session.
    Launcher(ShotArgs),
    /// Straight into a game.
    Play(PlayArgs),
    /// One trial: headless with a bot or a replay (one line of JSON), or in the window without --headless.
    Run(RunArgs),
    /// An evaluation session: in the launcher, or run by the bots with --headless.
    Session(SessionArgs),
    /// A session's results as the paper's two tables, and a chart.
    Report(ReportArgs),
    /// Answer (or finish) a participant's questionnaires about a condition in the window, outside a session:
    /// saved beside the results as a session saves them.
    Questionnaire(QuestionnaireArgs),
    /// How many participants a session needs: simulated participants play it, then many sessions of each
    /// size are drawn from them and analysed (the power of the paired tests).
    Power(PowerArgs),
    /// Check the level files of a folder (default: the bundled levels).
    Levels {
        /// The folder.
        dir: Option<PathBuf>,
    },
    /// The glove monitor: each glove's bends, wrist and buttons live.
    Monitor {
        /// The glove source.
        #[arg(long, default_value = "virtual", value_parser = GloveSourceSpec::parse)]
        source: GloveSourceSpec,
        #[command(flatten)]
        shot: ShotArgs,
    },
    /// A puppet demo: a character calibrated on screen from a glove (or the bot), then puppeteered.
    Demo(DemoArgs),
}

/// A screenshot to take (for the docs and the rendering tests).
#[derive(Args, Clone, Default)]
struct ShotArgs {
    /// Save a screenshot here and quit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames to wait before the screenshot, 1 to 100000 (default 240 in the games, 120 in the monitor and the
    /// demos).
    #[arg(long, value_parser = frame_count)]
    frames: Option<u32>,
    /// Another screenshot on the way, FRAME:OUT.png (repeatable).
    #[arg(long, value_parser = parse_also)]
    also: Vec<(u32, PathBuf)>,
}

fn parse_also(text: &str) -> Result<(u32, PathBuf), String> {
    let (f, p) = text
        .split_once(':')
        .ok_or_else(|| format!("{text:?}: use FRAME:OUT.png"))?;
    let f = frame_count(f).map_err(|e| format!("{text:?}: {e}"))?;
    if p.is_empty() {
        return Err(format!("{text:?}: say where to save it, FRAME:OUT.png"));
    }
    Ok((f, p.into()))
}

/// A number of frames to wait: 1 to 100 000 (about 28 minutes at 60 Hz), so that no screenshot waits forever.
fn frame_count(text: &str) -> Result<u32, String> {
    whole_within(1, 100_000, "frames")(text).map(|v| v as u32)
}

impl ShotArgs {
    fn request(&self, default_frames: u32) -> Option<ScreenshotRequest> {
        self.screenshot.clone().map(|path| ScreenshotRequest {
            path,
            after_frames: self.frames.unwrap_or(default_frames),
            exit_after: Some(15),
            also: self.also.clone(),
        })
    }
}

/// Which level.
#[derive(Args, Clone)]
struct GameArgs {
    /// The game (its bundled level).
    #[arg(long, value_parser = GameKind::parse)]
    game: Option<GameKind>,
    /// A level file.
    #[arg(long)]
    level: Option<PathBuf>,
}

impl GameArgs {
    fn path(&self) -> PathBuf {
        match (&self.level, self.game) {
            (Some(p), _) => p.clone(),
            (None, Some(g)) => g.default_level(),
            (None, None) => GameKind::Maze.default_level(),
        }
    }

    /// The level, checked against `--game`.
    fn level(&self) -> Result<Level, String> {
        let path = match (&self.level, self.game) {
            (None, None) => {
                return Err("say which game: --game hop|zigzag|maze (or --level FILE.ron)".into());
            }
            _ => self.path(),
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
}

#[derive(Args, Clone)]
struct PlayArgs {
    #[command(flatten)]
    game: GameArgs,
    /// keyboard, keyboard-bot, or a glove source (p5, virtual, synth[:HZ], udp[:PORT], replay:FILE.csv, bot).
    #[arg(long)]
    input: Option<String>,
    /// The character.
    #[arg(long, default_value = "expressive", value_parser = CharacterKind::parse)]
    character: CharacterKind,
    /// The player's profile name (profiles/NAME-CHARACTER.profile.ron).
    #[arg(long, default_value = "player")]
    profile: String,
    /// Keyboard mode's keys, e.g. faster=W,slower=S,left=A,right=D,hop=Space,fire=Enter.
    #[arg(long, value_parser = KeyBindings::parse)]
    keys: Option<KeyBindings>,
    /// Save every finished trial (result, path, glove recording, profile) in this folder.
    #[arg(long)]
    save_trial: Option<PathBuf>,
    #[command(flatten)]
    shot: ShotArgs,
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    play: PlayArgs,
    /// No window: as fast as the machine allows, at 60 Hz of game time.
    #[arg(long)]
    headless: bool,
    /// The glove bot's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Metres before a hop obstacle at which the glove bot raises its hand (0 to 10).
    #[arg(long, value_parser = within_f32(0.0, 10.0, "m"))]
    hop_lead: Option<f32>,
    /// Replay a saved trial's glove recording.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// The calibrations the replayed trial was played with (a .profile.ron or .calibration.ron; found beside
    /// the recording when saved with --save-trial).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Append the result to this results file.
    #[arg(long)]
    results: Option<PathBuf>,
}

#[derive(Args)]
struct SessionArgs {
    /// The session file.
    file: PathBuf,
    /// Run it with the bots, without a window.
    #[arg(long)]
    headless: bool,
    /// Write the results here instead of the session's results file (headless runs).
    #[arg(long)]
    results: Option<PathBuf>,
    /// Who plays a headless run: bot (the glove bot and the keyboard bot, perfect and the same every
    /// trial) or participant-bot (simulated participants: reaction time, noise, learning; docs/evaluation.md).
    #[arg(long, default_value = "bot", value_parser = session_input)]
    input: InputChoice,
    /// The character.
    #[arg(long, default_value = "expressive", value_parser = CharacterKind::parse)]
    character: CharacterKind,
}

#[derive(Args)]
struct ReportArgs {
    /// The results file.
    file: PathBuf,
    /// Write a chart of time and collisions per participant (SVG).
    #[arg(long)]
    chart: Option<PathBuf>,
    /// Write one HTML page with the tables, the chart and a top-down picture of every trial whose path was
    /// saved (the results' .trials folder).
    #[arg(long)]
    html: Option<PathBuf>,
    /// Write each trial's top-down picture as DIR/STEM.svg.
    #[arg(long)]
    pictures: Option<PathBuf>,
    /// The level the trials were played on (default: the bundled level of the results' level name).
    #[arg(long)]
    level: Option<PathBuf>,
}

#[derive(Args)]
struct QuestionnaireArgs {
    /// The session's results file (the answers go to its .trials folder).
    results: PathBuf,
    /// The participant id.
    #[arg(long)]
    participant: String,
    /// The condition the questionnaires are about: glove or keyboard.
    #[arg(long, value_parser = condition_name)]
    condition: glove_games::evaluation::Condition,
    #[command(flatten)]
    shot: ShotArgs,
}

fn condition_name(text: &str) -> Result<glove_games::evaluation::Condition, String> {
    use glove_games::evaluation::Condition;
    [Condition::Glove, Condition::Keyboard]
        .into_iter()
        .find(|c| c.name() == text)
        .ok_or_else(|| format!("{text:?}: the condition is glove or keyboard"))
}

/// The numbers of participants to try.
#[derive(Clone, Debug)]
struct Sizes(Vec<usize>);

#[derive(Args)]
struct PowerArgs {
    /// The session file (its level, conditions, trials and practice; its participants are replaced by the
    /// simulated pool).
    file: PathBuf,
    /// Numbers of participants to try: N or A..B (2 to 200).
    #[arg(long, default_value = "4..24", value_parser = |t: &str| glove_games::power::parse_sizes(t).map(Sizes))]
    participants: Sizes,
    /// Simulated participants who play the whole session (2 to 200).
    #[arg(long, default_value_t = 24, value_parser = whole_within(2, 200, "participants"))]
    pool: u64,
    /// Sessions drawn per number of participants (10 to 100000).
    #[arg(long, default_value_t = 2000, value_parser = whole_within(10, 100_000, "sessions"))]
    samples: u64,
    /// Seed of the draws (the pool's participants are the session's: 1000 * (index + 1)).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The significance level (0.001 to 0.5).
    #[arg(long, default_value_t = 0.05, value_parser = glove_device::options::within(0.001, 0.5, ""))]
    alpha: f64,
    /// Keep the pool's results here (a results file; an interrupted simulation resumes from it).
    #[arg(long)]
    pool_results: Option<PathBuf>,
    /// Draw the sessions from the participants of this results file instead (a pilot study with people):
    /// nothing is simulated.
    #[arg(long, conflicts_with = "pool_results")]
    from_results: Option<PathBuf>,
    /// The character.
    #[arg(long, default_value = "expressive", value_parser = CharacterKind::parse)]
    character: CharacterKind,
}

#[derive(Clone, Copy, ValueEnum)]
enum DemoKind {
    /// The Fox (../shared/data/mocap/Fox.glb) and its walk.
    Fox,
    /// CesiumMan and its walk (needs the `jpeg` feature for its skin).
    Cesium,
    /// RobotExpressive: walk, run and jump calibrated in one stage.
    Expressive,
    /// The project's biped robot and its authored walk.
    Robot,
    /// The four-legged robot and its trot.
    Dog,
}

#[derive(Args)]
struct DemoArgs {
    /// Which demo.
    #[arg(value_enum)]
    kind: DemoKind,
    /// The glove source (bot: a simulated player who mimics each clip).
    #[arg(long, default_value = "bot", value_parser = GloveSourceSpec::parse)]
    source: GloveSourceSpec,
    /// The Fox's file.
    #[arg(long, default_value = "../shared/data/mocap/Fox.glb")]
    fox: PathBuf,
    /// CesiumMan's file.
    #[arg(long, default_value = "../shared/data/mocap/CesiumMan.glb")]
    cesium: PathBuf,
    /// RobotExpressive's file (default: in the shared mocap folder, or $GLOVE_PUPPETRY_MOCAP).
    #[arg(long)]
    expressive: Option<PathBuf>,
    /// Seconds of countdown before each recording (0 to 60).
    #[arg(long, default_value_t = 1.0, value_parser = within_f32(0.0, 60.0, "s"))]
    countdown: f32,
    /// Cycles of the clip to record (2 to 1000; the rendering tests hold the stage with 100).
    #[arg(long, default_value_t = 8.0, value_parser = within_f32(2.0, 1000.0, "cycles"))]
    record_cycles: f32,
    /// Wait for Accept in the panel instead of accepting a calibration that passes.
    #[arg(long)]
    review: bool,
    #[command(flatten)]
    shot: ShotArgs,
}

/// The command lines of earlier releases (`--demo fox ...`, and `--source ...` for the monitor) still work.
fn modern_args(mut args: Vec<String>) -> Vec<String> {
    let Some(first) = args.get(1).cloned() else {
        return args;
    };
    if let Some(i) = args.iter().position(|a| a == "--demo")
        && first.starts_with("--")
        && i + 1 < args.len()
    {
        let kind = args.remove(i + 1);
        args.remove(i);
        args.splice(1..1, ["demo".to_owned(), kind]);
    } else if first.starts_with("--source") || first.starts_with("--screenshot") {
        args.insert(1, "monitor".into());
    }
    args
}

fn main() -> ExitCode {
    let cli = Cli::parse_from(modern_args(std::env::args().collect()));
    let result = match cli.command {
        None => launch(PlayOptions {
            launcher: true,
            choice: LauncherChoice::default(),
            screenshot: None,
        }),
        Some(Command::Launcher(shot)) => launch(PlayOptions {
            launcher: true,
            choice: LauncherChoice::default(),
            screenshot: shot.request(240),
        }),
        Some(Command::Play(args)) => play(args),
        Some(Command::Run(args)) => run(args),
        Some(Command::Session(args)) => session(args),
        Some(Command::Report(args)) => report(args),
        Some(Command::Power(args)) => power(args),
        Some(Command::Questionnaire(args)) => questionnaire(args),
        Some(Command::Levels { dir }) => levels(dir),
        Some(Command::Monitor { source, shot }) => {
            glove_games::monitor::monitor_app(&source, shot.request(120)).map(|mut app| {
                app.run();
            })
        }
        Some(Command::Demo(args)) => demo(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glove-games: {e}");
            ExitCode::from(2)
        }
    }
}

fn launch(options: PlayOptions) -> Result<(), String> {
    play_app(options)?.run();
    Ok(())
}

fn play(o: PlayArgs) -> Result<(), String> {
    let mut choice = LauncherChoice {
        level: o.game.path(),
        character: o.character,
        profile: o.profile.clone(),
        ..Default::default()
    };
    choice.set_input(o.input.as_deref().unwrap_or("keyboard"))?;
    let mut app = play_app(PlayOptions {
        launcher: false,
        choice,
        screenshot: o.shot.request(240),
    })?;
    if let Some(k) = o.keys {
        app.insert_resource(k);
    }
    if let Some(dir) = &o.save_trial {
        app.insert_resource(glove_games::session::SaveTrials(dir.clone()));
    }
    app.run();
    Ok(())
}

fn run(o: RunArgs) -> Result<(), String> {
    if !o.headless {
        return play(o.play);
    }
    let level = o.play.game.level()?;
    let character = o.play.character;
    let input = o.play.input.as_deref().unwrap_or(if o.replay.is_some() {
        "replay"
    } else {
        "glove-bot"
    });
    let mode = match (input, &o.replay) {
        (_, Some(rec)) => {
            let recording = glove_device::Recording::load(rec).map_err(|e| e.to_string())?;
            ControlMode::Replay(Arc::new(recording))
        }
        ("glove-bot" | "bot", None) => {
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
        ("participant-bot", None) => ControlMode::ParticipantGlove(Box::new(
            glove_games::participant::ParticipantTrial::first_run(o.seed),
        )),
        ("participant-keyboard-bot", None) => ControlMode::ParticipantKeyboard(Box::new(
            glove_games::participant::ParticipantTrial::first_run(o.seed),
        )),
        (other, None) => {
            return Err(format!(
                "headless runs take --input bot (or glove-bot), keyboard-bot, participant-bot or participant-keyboard-bot, or --replay REC.csv (not {other:?}); a person plays with `glove-games play`"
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
    if let Some(dir) = &o.play.save_trial {
        glove_games::trial_files::save_trial(dir, "trial", &run, calibration.as_deref())?;
    }
    if let Some(path) = &o.results {
        ResultsWriter::open(path)
            .and_then(|mut w| w.append(&run.result))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn session_input(text: &str) -> Result<InputChoice, String> {
    match text {
        "bot" | "glove-bot" | "keyboard-bot" => Ok(InputChoice::Bot),
        "participant-bot" | "participant-keyboard-bot" => Ok(InputChoice::ParticipantBot),
        other => Err(format!(
            "{other:?}: a headless session is played by bot or participant-bot"
        )),
    }
}

fn session(o: SessionArgs) -> Result<(), String> {
    let file = o.file;
    let s = Session::load(&file).map_err(|e| e.to_string())?;
    if !o.headless {
        let choice = LauncherChoice {
            session: file.display().to_string(),
            character: o.character,
            ..Default::default()
        };
        return launch(PlayOptions {
            launcher: true,
            choice,
            screenshot: None,
        });
    }
    // The window's own flow, without the window (the same trial order, seeds and files).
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
    eprintln!(
        "glove-games: session {:?}: {} trials done, {} to run ({} play)",
        s.name,
        existing.rows.len(),
        s.pending(&existing.rows)
            .iter()
            .filter(|t| !t.is_practice())
            .count(),
        if o.input == InputChoice::ParticipantBot {
            "simulated participants"
        } else {
            "the glove bot and the keyboard bot"
        }
    );
    let mut printed = Ok(());
    glove_games::headless::rehearse_session(&file, o.character, o.input, o.results.clone(), |r| {
        match serde_json::to_string(r) {
            Ok(line) => println!("{line}"),
            Err(e) => printed = Err(e.to_string()),
        }
    })?;
    printed
}

fn report(o: ReportArgs) -> Result<(), String> {
    let file = o.file;
    let results = glove_games::evaluation::read_results(&file).map_err(|e| e.to_string())?;
    if let Some(p) = &results.incomplete {
        eprintln!("glove-games: ignoring an interrupted last row: {p:?}");
    }
    if results.rows.iter().all(|r| r.trial == 0) {
        return Err(format!("{}: no timed trials to report", file.display()));
    }
    // The questionnaires answered beside the trials (when the session asked them).
    let mut participants: Vec<String> = Vec::new();
    let mut conditions: Vec<String> = Vec::new();
    for r in &results.rows {
        if !participants.contains(&r.participant) {
            participants.push(r.participant.clone());
        }
        if !conditions.contains(&r.condition) {
            conditions.push(r.condition.clone());
        }
    }
    let (answers, notes) =
        glove_games::questionnaire::read_completed(&file, &participants, &conditions);
    for n in &notes {
        eprintln!("glove-games: {n}");
    }
    let text = glove_games::report::render_with(&results.rows, &answers);
    print!("{text}");
    // Every output atomically, and never over the results it was drawn from (nor the level).
    let mut inputs = vec![file.as_path()];
    if let Some(l) = &o.level {
        inputs.push(l.as_path());
    }
    let write = |out: &std::path::Path, bytes: &[u8]| -> Result<(), String> {
        glove_device::files::refuse_inputs(out, &inputs)?;
        glove_device::files::write_file(out, bytes).map_err(|e| format!("{}: {e}", out.display()))
    };
    let chart_svg = glove_games::report::chart_svg(&results.rows);
    if let Some(chart) = &o.chart {
        write(chart, chart_svg.as_bytes())?;
        eprintln!("glove-games: chart written to {}", chart.display());
    }
    if o.html.is_none() && o.pictures.is_none() {
        return Ok(());
    }
    let level = o
        .level
        .as_ref()
        .map(|p| Level::load(p).map_err(|e| e.to_string()))
        .transpose()?;
    let (pictures, notes) =
        glove_games::report_page::trial_pictures(&file, &results.rows, level.as_ref());
    for n in &notes {
        eprintln!("glove-games: {n}");
    }
    if let Some(dir) = &o.pictures {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for p in &pictures {
            write(&dir.join(format!("{}.svg", p.stem)), p.svg.as_bytes())?;
        }
        eprintln!(
            "glove-games: {} trial pictures written to {}",
            pictures.len(),
            dir.display()
        );
    }
    if let Some(page) = &o.html {
        let title = format!("Evaluation report: {}", file.display());
        let html =
            glove_games::report_page::html_page(&title, &text, &chart_svg, &pictures, &notes);
        write(page, html.as_bytes())?;
        eprintln!("glove-games: report page written to {}", page.display());
    }
    Ok(())
}

fn questionnaire(o: QuestionnaireArgs) -> Result<(), String> {
    let p = &o.participant;
    glove_games::evaluation::check_participant_id(p)?;
    let mut app = play_app(PlayOptions {
        launcher: true,
        choice: LauncherChoice::default(),
        screenshot: o.shot.request(120),
    })?;
    glove_games::session::open_questionnaire(app.world_mut(), &o.results, p, o.condition)?;
    app.run();
    Ok(())
}

fn power(o: PowerArgs) -> Result<(), String> {
    let rows = match &o.from_results {
        Some(pilot) => {
            glove_games::evaluation::read_results(pilot)
                .map_err(|e| e.to_string())?
                .rows
        }
        None => glove_games::power::simulate_pool(
            &o.file,
            o.pool as usize,
            o.character,
            o.pool_results.as_deref(),
        )?,
    };
    let table = glove_games::power::power(
        &rows,
        &o.participants.0,
        o.samples as usize,
        o.seed,
        o.alpha,
    )?;
    print!("{}", table.render());
    Ok(())
}

fn levels(dir: Option<PathBuf>) -> Result<(), String> {
    let dir = dir.unwrap_or_else(|| glove_games::level::assets_dir().join("levels"));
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

fn demo(o: DemoArgs) -> Result<(), String> {
    let settings = puppetry::PuppetrySettings {
        auto_accept: !o.review,
        record_cycles: o.record_cycles,
        countdown: o.countdown,
        ..Default::default()
    };
    let source = &o.source;
    let mut app = match o.kind {
        DemoKind::Fox => glove_games::puppet_demo::fox_app(&o.fox, source, settings),
        DemoKind::Cesium => glove_games::puppet_demo::cesium_app(&o.cesium, source, settings),
        DemoKind::Expressive => {
            let path = o.expressive.clone().unwrap_or_else(|| {
                glove_games::character::mocap_dir().join(glove_games::character::EXPRESSIVE_FILE)
            });
            glove_games::puppet_demo::expressive_app(&path, source, settings)
        }
        DemoKind::Robot => glove_games::puppet_demo::robot_app(source, settings, false),
        DemoKind::Dog => glove_games::puppet_demo::robot_app(source, settings, true),
    }?;
    if let Some(r) = o.shot.request(120) {
        app.add_plugins(glove_games::screenshot::ScreenshotPlugin(r));
    }
    app.run();
    Ok(())
}
