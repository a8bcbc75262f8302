//! The windowed games' flow, the same with or without a window: the launcher's choice starts a game (its
//! input, its player's profile), a finished trial offers another, and an evaluation session runs a
//! participant's practice and trials in order, saving each result as it ends, and closes with a report of
//! their times and collisions. Enter goes on, Escape goes back to the launcher (and from it, quits).
//!
//! [`SessionFlowPlugin`] holds the state machine; [`crate::play`] adds the window, the launcher and the HUD.

use crate::character::CharacterKind;
use crate::choice::{InputChoice, LauncherChoice, LauncherRequest};
use crate::controls::GloveLog;
use crate::evaluation::{Condition, PlannedTrial, ResultsWriter, Session};
use crate::game::{
    ActiveLevel, GameSystems, Trial, TrialFinished, TrialInfo, TrialPhase, TrialResult, reset_trial,
};
use crate::level::Level;
use crate::setup::GloveBotSettings;
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;
use puppetry::prelude::*;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;

/// What the window shows: a Bevy state (the launcher's and the HUD's systems run in theirs). The flow changes
/// it with [`show`], which applies the change at once, so that the frame that starts a game already plays it.
#[derive(States, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum Screen {
    /// The launcher.
    #[default]
    Launcher,
    /// A trial (calibration stage included).
    Playing,
    /// Between the trials of a session: who and what is next.
    Between(String),
    /// The questionnaires after a condition ([`QuestionnaireRun`]).
    Questionnaire,
}

/// What a session does next for its participant.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    /// Play a trial (or the practice).
    Trial(PlannedTrial),
    /// Ask the questionnaires about a condition.
    Questionnaire(Condition),
}

/// The questionnaires being answered: the answers so far (saved after every change), the item picked.
#[derive(Resource, Clone, Debug)]
pub struct QuestionnaireRun {
    /// The answers so far.
    pub answers: crate::questionnaire::Answers,
    /// Where they are saved.
    pub path: PathBuf,
    /// The item picked (0..[`crate::questionnaire::ITEMS`]).
    pub cursor: usize,
    /// Changed since last saved (the panel sets it; the flow saves).
    pub dirty: bool,
    /// The participant confirmed (the panel's button; Enter does the same).
    pub submit: bool,
    /// The last save's error, shown on the panel.
    pub error: Option<String>,
}

/// A session being run in the window.
#[derive(Resource)]
pub struct SessionRun {
    session: Session,
    level: Level,
    writer: ResultsWriter,
    trials_dir: PathBuf,
    results_path: PathBuf,
    participant: String,
    pending: VecDeque<Step>,
    current: Option<PlannedTrial>,
    glove: InputChoice,
    keyboard: InputChoice,
    /// The participant's timed results so far in this run (for the closing report).
    results: Vec<TrialResult>,
}

impl SessionRun {
    /// The participant's timed results of this run, in the order they were played.
    pub fn results(&self) -> &[TrialResult] {
        &self.results
    }
}

/// The games' flow between trials (see the module docs): the [`Screen`], the launcher's choice, starting games
/// and sessions, saving results, and the keys that go on (Enter) or back (Escape). Needs the games' plugins
/// ([`crate::game::GamePlugin`], [`crate::controls::ControlsPlugin`], puppetry, glove input) and Bevy's input.
pub struct SessionFlowPlugin;

impl Plugin for SessionFlowPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<bevy::state::app::StatesPlugin>() {
            app.add_plugins(bevy::state::app::StatesPlugin);
        }
        app.init_resource::<LauncherChoice>()
            .init_state::<Screen>()
            .add_systems(Update, apply_launcher_request.before(GameSystems::Spawn))
            .add_systems(
                Update,
                (keep_calibration, session_results, keys_after_trial)
                    .chain()
                    .after(GameSystems::Score),
            );
        // Nothing spawns until a game is started.
        app.world_mut().resource_mut::<Trial>().phase = TrialPhase::Finished;
    }
}

/// Apply the launcher's request (needs the whole world).
pub fn apply_launcher_request(world: &mut World) {
    let Some(request) = world.remove_resource::<LauncherRequest>() else {
        return;
    };
    let choice = world.resource::<LauncherChoice>().clone();
    // Free play's simulated participant is a first run, not a session's next trial.
    world.remove_resource::<SessionParticipant>();
    let result = match request {
        LauncherRequest::Play => Level::load(&choice.level)
            .map_err(|e| e.to_string())
            .and_then(|level| start_game(world, &choice, level, TrialInfo::default())),
        LauncherRequest::Session => start_session(world, &choice),
    };
    world.resource_mut::<LauncherChoice>().error = result.err();
}

/// Show `screen` now: the state changes at once (its `OnEnter`/`OnExit` run), not at the next frame's
/// transition, so that the flow's next step in this frame sees it.
pub fn show(world: &mut World, screen: Screen) {
    world.resource_mut::<NextState<Screen>>().set(screen);
    let _ = world.try_run_schedule(StateTransition);
}

/// Start in the launcher, or straight into the launcher's current choice.
///
/// # Errors
/// When the choice cannot be started (its level, its input).
pub fn begin(world: &mut World, launcher: bool) -> Result<(), String> {
    if launcher {
        show(world, Screen::Launcher);
        return Ok(());
    }
    let choice = world.resource::<LauncherChoice>().clone();
    let level = Level::load(&choice.level).map_err(|e| e.to_string())?;
    start_game(world, &choice, level, TrialInfo::default())
}

/// The control mode of the chosen input; the glove bot mimics with `seed` (0: its default seed).
fn glove_mode(
    choice: &LauncherChoice,
    seed: u64,
    world: &mut World,
) -> Result<ControlMode, String> {
    let spec = match (choice.input, choice.glove_spec()?) {
        (InputChoice::KeyboardBot, _) => return Ok(ControlMode::KeyboardBot),
        (InputChoice::ParticipantBot, _) => {
            return Ok(ControlMode::ParticipantGlove(participant_trial(
                world, seed,
            )));
        }
        (InputChoice::ParticipantKeyboardBot, _) => {
            return Ok(ControlMode::ParticipantKeyboard(participant_trial(
                world, seed,
            )));
        }
        (InputChoice::Bot, _) => {
            let defaults = GloveBotSettings::default();
            return Ok(ControlMode::GloveBot(GloveBotSettings {
                seed: if seed == 0 { defaults.seed } else { seed },
                ..defaults
            }));
        }
        (_, None) => return Ok(ControlMode::Keyboard),
        (_, Some(spec)) => spec,
    };
    // glove_input starts each source once (the next game finds it running); a replay starts over.
    glove_input::start_glove_source(world, &spec).map_err(|e| e.to_string())?;
    Ok(ControlMode::Glove)
}

/// The simulated participant of a session's trial ([`SessionParticipant`]), or a first run drawn from `seed`.
fn participant_trial(world: &World, seed: u64) -> Box<crate::participant::ParticipantTrial> {
    Box::new(world.get_resource::<SessionParticipant>().map_or_else(
        || crate::participant::ParticipantTrial::first_run(seed.max(1)),
        |p| p.0.clone(),
    ))
}

/// The simulated participant of the session's next trial: who, and what it has done before.
#[derive(Resource, Clone, Debug)]
pub struct SessionParticipant(pub crate::participant::ParticipantTrial);

/// The player's profile file for a character (`profiles/NAME-CHARACTER.profile.ron`: the bend range and
/// one calibration per clip of the character).
pub fn profile_path(name: &str, character: CharacterKind) -> PathBuf {
    let clean: String = name
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
        .collect();
    PathBuf::from("profiles").join(format!(
        "{}-{}.profile.ron",
        if clean.is_empty() { "player" } else { &clean },
        character.name()
    ))
}

/// Start a game of `level` with `choice`'s input and character (a trial of a session when `info` says so).
///
/// # Errors
/// When the input cannot be started or the character's clips cannot be read.
pub fn start_game(
    world: &mut World,
    choice: &LauncherChoice,
    level: Level,
    info: TrialInfo,
) -> Result<(), String> {
    let mode = glove_mode(choice, info.seed, world)?;
    let keep = world
        .get_resource::<PlayerSetup>()
        .filter(|s| s.mode.uses_glove() && s.character == choice.character)
        .and_then(|s| s.calibration.clone());
    let mut setup = PlayerSetup::prepared(mode, choice.character)?;
    setup.countdown = 3.0;
    if matches!(setup.mode, ControlMode::Glove)
        && choice.glove_spec()?.is_some_and(|s| !s.may_track_wrist())
    {
        setup.without_wrist();
    }
    if matches!(setup.mode, ControlMode::Glove) {
        let profile = profile_path(&choice.profile, choice.character);
        if !choice.recalibrate {
            // The puppet takes what the profile has (its bend range, the clips it calibrated) and the stage
            // calibrates the rest.
            setup.calibration = keep.or_else(|| match puppetry_core::Profile::load(&profile) {
                Ok(p) => Some(Arc::new(p)),
                Err(e) => {
                    if profile.exists() {
                        warn!("{e}");
                    }
                    None
                }
            });
        }
        let _ = std::fs::create_dir_all("profiles");
        setup.profile = Some(profile);
    }
    let info = TrialInfo {
        input: setup.mode.name().into(),
        condition: if info.condition.is_empty() {
            setup.mode.condition().into()
        } else {
            info.condition
        },
        ..info
    };
    world.insert_resource(setup);
    reset_trial(world, level, info);
    show(world, Screen::Playing);
    Ok(())
}

/// Keep an accepted calibration for the next trials (sessions calibrate once per participant).
fn keep_calibration(puppets: Query<&PuppetMode>, mut setup: ResMut<PlayerSetup>) {
    if setup.calibration.is_some() {
        return;
    }
    let controlling = puppets.iter().find_map(|m| match m {
        PuppetMode::Controlling(c) => Some(puppetry_core::Profile::new(
            c.bend_range,
            c.controller.calibrations().cloned().collect(),
        )),
        _ => None,
    });
    if let Some(profile) = controlling {
        setup.calibration = Some(Arc::new(profile));
    }
}

/// Save every finished trial of free play (result, path, glove recording, calibration) in this folder.
#[derive(Resource, Clone, Debug)]
pub struct SaveTrials(pub PathBuf);

#[derive(Default)]
struct SavedCount(u32);

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn session_results(
    mut commands: Commands,
    mut finished: MessageReader<TrialFinished>,
    run: Option<ResMut<SessionRun>>,
    trial: Res<Trial>,
    log: Res<GloveLog>,
    setup: Res<PlayerSetup>,
    save: Option<Res<SaveTrials>>,
    mut count: Local<SavedCount>,
) {
    let Some(mut run) = run else {
        if let Some(dir) = save.as_ref().map(|s| s.0.clone()) {
            for f in finished.read() {
                let n = count.0;
                count.0 += 1;
                let stem = format!("{}-{}-{n}", f.0.game, f.0.input);
                match save_finished(&dir, &stem, &f.0, &trial, &log, &setup) {
                    Ok(files) => info!("trial saved: {}", files.result.display()),
                    Err(e) => error!("cannot save the trial: {e}"),
                }
            }
        }
        finished.clear();
        return;
    };
    for f in finished.read() {
        let Some(current) = run.current.take() else {
            continue;
        };
        if current.is_practice() {
            let next = describe_next(&run);
            let screen = Screen::Between(format!("Practice over. {next}"));
            commands.queue(move |world: &mut World| show(world, screen));
            continue;
        }
        let appended = run.writer.append(&f.0);
        if appended.is_ok() {
            run.results.push(f.0.clone());
        }
        let next = describe_next(&run);
        let msg = match appended {
            Ok(()) => format!(
                "Trial saved: {:.1} s, {} collisions. {next}",
                f.0.time_s, f.0.collisions
            ),
            Err(e) => {
                format!("COULD NOT SAVE THE TRIAL: {e}. Stop the session and check the disk.")
            }
        };
        if run.session.save_trials
            && let Err(e) =
                save_finished(&run.trials_dir, &current.stem(), &f.0, &trial, &log, &setup)
        {
            error!("cannot save the trial's recording: {e}");
        }
        commands.queue(move |world: &mut World| show(world, Screen::Between(msg)));
    }
}

/// Save the trial that has just finished (its result, path, glove recording and calibrations) as `dir/stem.*`.
fn save_finished(
    dir: &std::path::Path,
    stem: &str,
    result: &TrialResult,
    trial: &Trial,
    log: &GloveLog,
    setup: &PlayerSetup,
) -> Result<crate::trial_files::TrialFiles, String> {
    let saved = crate::trial_files::HeadlessRun {
        result: result.clone(),
        glove: log.0.clone(),
        path: trial.path.clone(),
        collisions: trial.collision_marks.clone(),
    };
    crate::trial_files::save_trial(dir, stem, &saved, setup.calibration.as_deref())
}

fn describe_next(run: &SessionRun) -> String {
    match run.pending.front() {
        Some(Step::Questionnaire(c)) => format!(
            "Next: the questionnaires about the {} (usability and workload). Press Enter to start.",
            c.name()
        ),
        Some(Step::Trial(t)) if t.is_practice() => format!(
            "Next: {} practice for {} (untimed). Press Enter to start.",
            t.condition.name(),
            t.participant
        ),
        Some(Step::Trial(t)) => format!(
            "Next: {} trial {} of {} for {}. Press Enter to start.",
            t.condition.name(),
            t.trial,
            run.session.trials,
            t.participant
        ),
        None => format!(
            "The session is complete for this participant.{} Press Enter for the launcher.",
            report(&run.results)
        ),
    }
}

/// The closing report of a participant's run: per condition, the trials, mean time and collisions.
fn report(results: &[TrialResult]) -> String {
    let mut out = String::new();
    for condition in [Condition::Glove, Condition::Keyboard] {
        let rows: Vec<&TrialResult> = results
            .iter()
            .filter(|r| r.condition == condition.name())
            .collect();
        if rows.is_empty() {
            continue;
        }
        let n = rows.len() as f64;
        let time = rows.iter().map(|r| r.time_s).sum::<f64>() / n;
        let collisions = rows.iter().map(|r| f64::from(r.collisions)).sum::<f64>() / n;
        out.push_str(&format!(
            " {}: {} trial{}, mean {:.1} s, {:.1} collisions.",
            condition.name(),
            rows.len(),
            if rows.len() == 1 { "" } else { "s" },
            time,
            collisions
        ));
    }
    out
}

/// Start the next trial of the running session (or go back to the launcher when it is done).
fn next_session_trial(world: &mut World) -> Result<(), String> {
    let Some(mut run) = world.remove_resource::<SessionRun>() else {
        return Ok(());
    };
    let t = match run.pending.pop_front() {
        None => {
            show(world, Screen::Launcher);
            return Ok(());
        }
        Some(Step::Questionnaire(c)) => {
            let (results, participant) = (run.results_path.clone(), run.participant.clone());
            world.insert_resource(run);
            return open_questionnaire(world, &results, &participant, c);
        }
        Some(Step::Trial(t)) => t,
    };
    let mut choice = world.resource::<LauncherChoice>().clone();
    choice.input = match t.condition {
        Condition::Glove => run.glove,
        Condition::Keyboard => run.keyboard,
    };
    choice.profile.clone_from(&t.participant);
    let mut level = run.level.clone();
    let info = TrialInfo {
        participant: t.participant.clone(),
        condition: t.condition.name().into(),
        trial: t.trial,
        practice: t.is_practice(),
        seed: t.seed(),
        ..Default::default()
    };
    if t.is_practice() {
        level.time_limit = run.session.practice_seconds;
    }
    if matches!(
        choice.input,
        InputChoice::ParticipantBot | InputChoice::ParticipantKeyboardBot
    ) {
        world.insert_resource(SessionParticipant(
            crate::participant::ParticipantTrial::in_session(&run.session, &t),
        ));
    } else {
        world.remove_resource::<SessionParticipant>();
    }
    run.current = Some(t);
    let result = start_game(world, &choice, level, info);
    world.insert_resource(run);
    result
}

fn keys_after_trial(world: &mut World) {
    let Some(keys) = world.get_resource::<ButtonInput<KeyCode>>() else {
        return;
    };
    let enter = keys.just_pressed(KeyCode::Enter);
    let escape = keys.just_pressed(KeyCode::Escape);
    let screen = world.resource::<State<Screen>>().get().clone();
    let finished = world.resource::<Trial>().phase == TrialPhase::Finished;
    match screen {
        Screen::Between(_) if enter => {
            if let Err(e) = next_session_trial(world) {
                world.resource_mut::<LauncherChoice>().error = Some(e);
                show(world, Screen::Launcher);
            }
        }
        Screen::Playing if finished && !world.contains_resource::<SessionRun>() && enter => {
            let choice = world.resource::<LauncherChoice>().clone();
            let level = world.resource::<ActiveLevel>().0.clone();
            let info = world.resource::<TrialInfo>().clone();
            if let Err(e) = start_game(world, &choice, level, info) {
                world.resource_mut::<LauncherChoice>().error = Some(e);
            }
        }
        Screen::Questionnaire if escape => {
            world.remove_resource::<QuestionnaireRun>();
            world.remove_resource::<SessionRun>();
            show(world, Screen::Launcher);
        }
        Screen::Questionnaire => questionnaire_keys(world, enter),
        Screen::Launcher if escape => {
            world.write_message(AppExit::Success);
        }
        Screen::Playing | Screen::Between(_) if escape => {
            world.remove_resource::<SessionRun>();
            reset_trial(
                world,
                world.resource::<ActiveLevel>().0.clone(),
                TrialInfo::default(),
            );
            world.resource_mut::<Trial>().phase = TrialPhase::Finished;
            show(world, Screen::Launcher);
        }
        _ => {}
    }
}

/// Show the questionnaires `participant` answers about `condition`, with the answers already saved beside
/// `results` (the cursor on the first one left).
///
/// # Errors
/// A saved answers file that cannot be read (named, with what to do).
pub fn open_questionnaire(
    world: &mut World,
    results: &std::path::Path,
    participant: &str,
    condition: Condition,
) -> Result<(), String> {
    let path = crate::questionnaire::answers_path(results, participant, condition.name());
    let answers = crate::questionnaire::Answers::load(&path, participant, condition.name())?
        .unwrap_or_else(|| crate::questionnaire::Answers::new(participant, condition.name()));
    world.insert_resource(QuestionnaireRun {
        cursor: answers.first_unanswered().unwrap_or(0),
        answers,
        path,
        dirty: false,
        submit: false,
        error: None,
    });
    show(world, Screen::Questionnaire);
    Ok(())
}

/// The questionnaire's keys (Up/Down pick an item, Left/Right step its answer, 1-5 answer a SUS item, Enter
/// confirms when all are answered or goes to the first left), and saving what changed.
fn questionnaire_keys(world: &mut World, enter: bool) {
    let Some(keys) = world.get_resource::<ButtonInput<KeyCode>>().cloned() else {
        return;
    };
    let Some(mut q) = world.get_resource::<QuestionnaireRun>().cloned() else {
        return;
    };
    let last = crate::questionnaire::ITEMS - 1;
    if keys.just_pressed(KeyCode::ArrowDown) {
        q.cursor = (q.cursor + 1).min(last);
    }
    if keys.just_pressed(KeyCode::ArrowUp) {
        q.cursor = q.cursor.saturating_sub(1);
    }
    for (key, up) in [(KeyCode::ArrowRight, true), (KeyCode::ArrowLeft, false)] {
        if keys.just_pressed(key) {
            q.answers.step(q.cursor, up);
            q.dirty = true;
        }
    }
    let digits = [
        KeyCode::Digit1,
        KeyCode::Digit2,
        KeyCode::Digit3,
        KeyCode::Digit4,
        KeyCode::Digit5,
    ];
    if q.cursor < 10
        && let Some(v) = digits.iter().position(|d| keys.just_pressed(*d))
    {
        q.answers.set(q.cursor, v as i32 + 1);
        q.dirty = true;
        q.cursor = (q.cursor + 1).min(last);
    }
    if enter || q.submit {
        q.submit = false;
        match q.answers.first_unanswered() {
            Some(i) => q.cursor = i,
            None => {
                q.answers.complete = true;
                q.dirty = true;
            }
        }
    }
    if q.dirty {
        q.error = q.answers.save(&q.path).err();
        q.dirty = q.error.is_some();
    }
    let done = q.answers.complete && !q.dirty;
    if done {
        world.remove_resource::<QuestionnaireRun>();
        let msg = world
            .get_resource::<SessionRun>()
            .map_or_else(String::new, |run| {
                format!("Questionnaires saved. {}", describe_next(run))
            });
        show(world, Screen::Between(msg));
    } else {
        world.insert_resource(q);
    }
}

/// The participant's steps: per condition in their order, the trials left, then the questionnaires when the
/// session asks them and they are not completed.
fn steps(
    session: &Session,
    pending: &[PlannedTrial],
    participant: &str,
    index: usize,
    ask: bool,
    results: &std::path::Path,
) -> VecDeque<Step> {
    let mut out = VecDeque::new();
    for c in session.order(index) {
        out.extend(
            pending
                .iter()
                .filter(|t| t.participant == participant && t.condition == c)
                .cloned()
                .map(Step::Trial),
        );
        if ask && !crate::questionnaire::answered(results, participant, c.name()) {
            out.push_back(Step::Questionnaire(c));
        }
    }
    out
}

pub(crate) fn start_session(world: &mut World, choice: &LauncherChoice) -> Result<(), String> {
    let file = PathBuf::from(&choice.session);
    let session = Session::load(&file).map_err(|e| e.to_string())?;
    let level = Level::load(session.level_path(&file)).map_err(|e| e.to_string())?;
    let results = choice
        .session_results
        .clone()
        .unwrap_or_else(|| Session::resolve(&file, &session.results));
    let done = crate::evaluation::read_results_if_any(&results)
        .map_err(|e| e.to_string())?
        .rows;
    let participant = session
        .participants
        .get(choice.participant)
        .cloned()
        .ok_or("pick a participant")?;
    let ask = session.questionnaires && !choice.skip_questionnaires;
    let pending = steps(
        &session,
        &session.pending(&done),
        &participant,
        choice.participant,
        ask,
        &results,
    );
    let writer = ResultsWriter::open(&results).map_err(|e| e.to_string())?;
    // The glove condition uses the chosen glove (the keyboard means the P5); a bot rehearses the whole session
    // with both bots.
    let (glove, keyboard) = match choice.input {
        InputChoice::Keyboard => (InputChoice::P5, InputChoice::Keyboard),
        InputChoice::Bot | InputChoice::KeyboardBot => (InputChoice::Bot, InputChoice::KeyboardBot),
        InputChoice::ParticipantBot | InputChoice::ParticipantKeyboardBot => (
            InputChoice::ParticipantBot,
            InputChoice::ParticipantKeyboardBot,
        ),
        other => (other, InputChoice::Keyboard),
    };
    let trials_dir = crate::evaluation::trials_dir(&results);
    let run = SessionRun {
        session,
        level,
        writer,
        trials_dir,
        results_path: results.clone(),
        participant: participant.clone(),
        pending,
        current: None,
        glove,
        keyboard,
        results: Vec::new(),
    };
    let msg = describe_next(&run);
    world.insert_resource(run);
    show(
        world,
        Screen::Between(format!("Session for {participant}. {msg}")),
    );
    Ok(())
}
