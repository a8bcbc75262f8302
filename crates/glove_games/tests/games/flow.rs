//! The windowed games' flow, headless: the launcher starts a session, Enter goes from practice to trial to the
//! closing report and back to the launcher, every timed trial is saved as it ends, and a session started again
//! resumes where it stopped. The same state machine as the window ([`glove_games::session`]), driven by
//! keyboard messages as Bevy's input reads them.

use bevy::input::ButtonState;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use glove_games::choice::{InputChoice, LauncherChoice, LauncherRequest};
use glove_games::evaluation::read_results;
use glove_games::game::{Trial, TrialInfo, TrialPhase};
use glove_games::headless::headless_flow_app;
use glove_games::session::{Screen, SessionRun};
use glove_games::setup::{ControlMode, PlayerSetup};

fn key(app: &mut App, code: KeyCode, state: ButtonState) {
    app.world_mut().write_message(KeyboardInput {
        key_code: code,
        logical_key: Key::Enter,
        state,
        text: None,
        repeat: false,
        window: Entity::PLACEHOLDER,
    });
}

/// Press and release a key over two frames, as a player does.
fn press(app: &mut App, code: KeyCode) {
    key(app, code, ButtonState::Pressed);
    app.update();
    key(app, code, ButtonState::Released);
    app.update();
}

/// The flow with `choice`, its session started as the launcher's "Start session" starts it.
fn session_app(choice: LauncherChoice) -> App {
    let mut app = headless_flow_app(choice).unwrap();
    app.world_mut().insert_resource(LauncherRequest::Session);
    app.update();
    app
}

fn screen(app: &App) -> Screen {
    app.world().resource::<State<Screen>>().get().clone()
}

/// Step until the screen is no longer `Playing` (the trial ended and the flow moved on); at most `seconds`.
fn play_out(app: &mut App, seconds: f64) -> Screen {
    for _ in 0..(seconds * 60.0) as u32 {
        app.update();
        if screen(app) != Screen::Playing {
            return screen(app);
        }
    }
    panic!(
        "the trial did not end within {seconds} s: {:?}",
        app.world().resource::<Trial>().phase
    );
}

/// Enter on the panel, then the trial it starts played out (at most two minutes).
fn start_and_play(app: &mut App) -> Screen {
    press(app, KeyCode::Enter);
    play_out(app, 120.0)
}

fn between(s: &Screen) -> &str {
    match s {
        Screen::Between(msg) => msg,
        other => panic!("expected the between-trials panel, got {other:?}"),
    }
}

#[test]
fn a_session_runs_practice_trials_and_report_through_the_windows_flow() {
    let Some(character) = crate::headless::character() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let session = crate::cli::write_session(dir.path(), 1, 2.0);
    let choice = LauncherChoice {
        session: session.display().to_string(),
        // P02 starts with the keyboard (conditions rotate per participant).
        participant: 1,
        // A bot rehearses the session: the glove bot and the keyboard bot.
        input: InputChoice::Bot,
        character,
        ..Default::default()
    };
    let mut app = headless_flow_app(choice).unwrap();
    app.update();
    assert_eq!(screen(&app), Screen::Launcher);

    // The launcher's "Start session" button.
    app.world_mut().insert_resource(LauncherRequest::Session);
    app.update();
    let msg = between(&screen(&app)).to_owned();
    assert!(
        msg.starts_with("Session for P02. Next: keyboard practice"),
        "{msg}"
    );

    // Keyboard practice: untimed (the session's 2 s), by the keyboard bot, not saved.
    press(&mut app, KeyCode::Enter);
    assert_eq!(screen(&app), Screen::Playing);
    let info = app.world().resource::<TrialInfo>().clone();
    assert!(info.practice && info.condition == "keyboard", "{info:?}");
    assert!(matches!(
        app.world().resource::<PlayerSetup>().mode,
        ControlMode::KeyboardBot
    ));
    let s = play_out(&mut app, 10.0);
    assert!(
        between(&s).starts_with("Practice over. Next: keyboard trial 1 of 1 for P02"),
        "{s:?}"
    );
    let results = dir.path().join("results.csv");
    assert!(
        read_results(&results).map_or(true, |r| r.rows.is_empty()),
        "practice is not recorded"
    );

    // The keyboard trial: timed, saved as soon as it ends.
    let s = start_and_play(&mut app);
    assert!(between(&s).starts_with("Trial saved: "), "{s:?}");
    assert!(
        between(&s).contains("Next: glove practice for P02"),
        "{s:?}"
    );
    let rows = read_results(&results).unwrap().rows;
    assert_eq!(rows.len(), 1);
    assert_eq!(
        (rows[0].participant.as_str(), rows[0].condition.as_str()),
        ("P02", "keyboard")
    );
    assert!(rows[0].reached_goal, "{:?}", rows[0]);

    // Glove practice, then the glove trial, by the glove bot.
    press(&mut app, KeyCode::Enter);
    assert!(matches!(
        app.world().resource::<PlayerSetup>().mode,
        ControlMode::GloveBot(_)
    ));
    play_out(&mut app, 10.0);
    let s = start_and_play(&mut app);
    // The closing report: each condition's trials, mean time and collisions.
    let report = between(&s).to_owned();
    assert!(
        report.contains("The session is complete for this participant."),
        "{report}"
    );
    let run = app.world().resource::<SessionRun>();
    assert_eq!(run.results().len(), 2);
    let glove = &run.results()[1];
    assert!(
        report.contains(&format!(
            "glove: 1 trial, mean {:.1} s, {:.1} collisions.",
            glove.time_s,
            f64::from(glove.collisions)
        )),
        "{report}"
    );
    assert!(report.contains("keyboard: 1 trial"), "{report}");
    let rows = read_results(&results).unwrap().rows;
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].condition, "glove");
    // The glove trial's recording, path and profile are saved beside the results.
    let trials = glove_games::evaluation::trials_dir(&results);
    assert!(trials.join("P02_glove_1.glove.csv").exists());
    assert!(trials.join("P02_glove_1.profile.ron").exists());
    assert!(trials.join("P02_keyboard_1.json").exists());

    // Enter: back to the launcher; nothing is playing.
    press(&mut app, KeyCode::Enter);
    assert_eq!(screen(&app), Screen::Launcher);
    assert!(!app.world().contains_resource::<SessionRun>());

    // The same participant again: nothing is left to run.
    app.world_mut().insert_resource(LauncherRequest::Session);
    app.update();
    let msg = between(&screen(&app)).to_owned();
    assert!(msg.contains("The session is complete"), "{msg}");

    // Escape goes back to the launcher, and from the launcher quits.
    press(&mut app, KeyCode::Escape);
    assert_eq!(screen(&app), Screen::Launcher);
    key(&mut app, KeyCode::Escape, ButtonState::Pressed);
    app.update();
    let exits = app
        .world()
        .resource::<bevy::ecs::message::Messages<AppExit>>()
        .len();
    assert_eq!(exits, 1, "Escape in the launcher quits");
}

/// Escape mid-session stops it: the trials that finished stay saved, and starting the session again resumes
/// with the first one not done.
#[test]
fn escape_stops_a_session_and_starting_it_again_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let session = crate::cli::write_session(dir.path(), 1, 2.0);
    let choice = LauncherChoice {
        session: session.display().to_string(),
        participant: 0,
        input: InputChoice::KeyboardBot,
        character: glove_games::character::CharacterKind::Robot,
        ..Default::default()
    };
    let mut app = session_app(choice);
    // P01: glove practice first; skip through it and play the glove trial.
    press(&mut app, KeyCode::Enter);
    play_out(&mut app, 10.0);
    let s = start_and_play(&mut app);
    assert!(
        between(&s).contains("Next: keyboard practice for P01"),
        "{s:?}"
    );
    // Stop mid-way through the keyboard practice.
    press(&mut app, KeyCode::Enter);
    assert_eq!(screen(&app), Screen::Playing);
    press(&mut app, KeyCode::Escape);
    assert_eq!(screen(&app), Screen::Launcher);
    assert_eq!(
        app.world().resource::<Trial>().phase,
        TrialPhase::Finished,
        "nothing plays behind the launcher"
    );
    let results = dir.path().join("results.csv");
    assert_eq!(read_results(&results).unwrap().rows.len(), 1);

    // Start again: the glove condition is done, so it resumes at the keyboard practice.
    app.world_mut().insert_resource(LauncherRequest::Session);
    app.update();
    let msg = between(&screen(&app)).to_owned();
    assert!(
        msg.starts_with("Session for P01. Next: keyboard practice"),
        "{msg}"
    );
}

/// One session runner: `glove-games session FILE --headless` rehearses a session through the window's own flow,
/// so that its results file and the one the window's flow writes (driven here by Enter, as an evaluator
/// drives it) are the same bytes: the same trial order, practices, seeds and rows.
#[test]
fn a_headless_rehearsal_and_the_windows_flow_write_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let session = crate::cli::write_session(dir.path(), 1, 2.0);
    let headless = dir.path().join("headless.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_glove-games"))
        .arg("session")
        .arg(&session)
        .args(["--headless", "--character", "robot", "--results"])
        .arg(&headless)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        printed.lines().count(),
        4,
        "one JSON line per timed trial: {printed}"
    );

    let windowed = dir.path().join("window.csv");
    for participant in 0..2 {
        let choice = LauncherChoice {
            session: session.display().to_string(),
            participant,
            input: InputChoice::Bot,
            character: glove_games::character::CharacterKind::Robot,
            session_results: Some(windowed.clone()),
            ..Default::default()
        };
        let mut app = headless_flow_app(choice).unwrap();
        app.update();
        app.world_mut().insert_resource(LauncherRequest::Session);
        app.update();
        // Practice, trial, practice, trial, then the closing report.
        for _ in 0..4 {
            between(&screen(&app));
            press(&mut app, KeyCode::Enter);
            play_out(&mut app, 120.0);
        }
        press(&mut app, KeyCode::Enter);
        assert_eq!(screen(&app), Screen::Launcher);
    }
    let a = std::fs::read(&headless).unwrap();
    let b = std::fs::read(&windowed).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&a),
        String::from_utf8_lossy(&b),
        "the same results, byte for byte"
    );
    let rows = read_results(&headless).unwrap().rows;
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0].seed, 1001, "P01's first trial: 1000 * (0 + 1) + 1");
    assert_eq!(rows[2].participant, "P02");
    assert_eq!(
        rows[2].condition, "keyboard",
        "P02 starts with the keyboard"
    );
    // The saved trials match too.
    for stem in ["P01_glove_1", "P02_glove_1"] {
        let a = std::fs::read(
            glove_games::evaluation::trials_dir(&headless).join(format!("{stem}.json")),
        );
        let b = std::fs::read(
            glove_games::evaluation::trials_dir(&windowed).join(format!("{stem}.json")),
        );
        assert_eq!(a.unwrap(), b.unwrap(), "{stem}");
    }
}

/// Answer the questionnaire's items from the cursor on with the keys: a SUS item with its digit (the cursor
/// moves on), a TLX subscale with Right (50, then 55 ...) and Down. Stops after `count` items.
fn answer(app: &mut App, count: usize) {
    for _ in 0..count {
        let cursor = app
            .world()
            .resource::<glove_games::session::QuestionnaireRun>()
            .cursor;
        if cursor < 10 {
            press(app, [KeyCode::Digit4, KeyCode::Digit2][cursor % 2]);
        } else {
            press(app, KeyCode::ArrowRight);
            press(app, KeyCode::ArrowRight);
            press(app, KeyCode::ArrowDown);
        }
    }
}

/// The questionnaires after each condition: answers are saved as they are given, survive the program being
/// killed mid-questionnaire, resume where they stopped, and are scored in the report.
#[test]
fn questionnaire_answers_survive_a_kill_and_are_scored() {
    use glove_games::questionnaire::{Answers, answers_path};
    let dir = tempfile::tempdir().unwrap();
    let session = crate::cli::write_session(dir.path(), 1, 0.0);
    let text = std::fs::read_to_string(&session).unwrap();
    std::fs::write(
        &session,
        text.replace(
            "save_trials: true,",
            "save_trials: true,\n    questionnaires: true,",
        ),
    )
    .unwrap();
    let choice = LauncherChoice {
        session: session.display().to_string(),
        participant: 0,
        input: InputChoice::KeyboardBot,
        character: glove_games::character::CharacterKind::Robot,
        ..Default::default()
    };
    let results = dir.path().join("results.csv");
    let glove = answers_path(&results, "P01", "glove");
    {
        let mut app = session_app(choice.clone());
        let s = start_and_play(&mut app);
        assert!(
            between(&s).contains("Next: the questionnaires about the glove"),
            "{s:?}"
        );
        press(&mut app, KeyCode::Enter);
        assert_eq!(screen(&app), Screen::Questionnaire);
        // Enter before everything is answered goes to the first item left, not on.
        press(&mut app, KeyCode::Enter);
        assert_eq!(screen(&app), Screen::Questionnaire);
        answer(&mut app, 12);
        // Killed here: the app is dropped with the questionnaire open.
    }
    let saved = Answers::load(&glove, "P01", "glove").unwrap().unwrap();
    assert!(!saved.complete);
    assert_eq!(saved.sus, [4, 2, 4, 2, 4, 2, 4, 2, 4, 2].map(Some));
    assert_eq!(saved.tlx[..2], [Some(55), Some(55)]);
    assert_eq!(saved.tlx[2], None);
    {
        let mut app = session_app(choice);
        let msg = between(&screen(&app)).to_owned();
        assert!(
            msg.contains("Next: the questionnaires about the glove"),
            "{msg}"
        );
        press(&mut app, KeyCode::Enter);
        let q = app
            .world()
            .resource::<glove_games::session::QuestionnaireRun>();
        assert_eq!(q.answers, saved, "resumed with the answers given");
        assert_eq!(q.cursor, 12, "at the first item left");
        answer(&mut app, 4);
        press(&mut app, KeyCode::Enter);
        let msg = between(&screen(&app)).to_owned();
        assert!(
            msg.contains("Questionnaires saved. Next: keyboard trial 1"),
            "{msg}"
        );
        press(&mut app, KeyCode::Enter);
        play_out(&mut app, 120.0);
        press(&mut app, KeyCode::Enter);
        answer(&mut app, 16);
        press(&mut app, KeyCode::Enter);
        let msg = between(&screen(&app)).to_owned();
        assert!(msg.contains("The session is complete"), "{msg}");
    }
    let done = Answers::load(&glove, "P01", "glove").unwrap().unwrap();
    assert!(done.complete);
    // 4 on the odd items, 2 on the even: (3 + 3) x 5 x 2.5 = 75; the TLX all 55.
    assert_eq!(done.sus_score(), Some(75.0));
    assert_eq!(done.tlx_raw(), Some(55.0));
    let (answers, notes) = glove_games::questionnaire::read_completed(
        &results,
        &["P01".into()],
        &["glove".into(), "keyboard".into()],
    );
    assert!(notes.is_empty(), "{notes:?}");
    let rows = read_results(&results).unwrap().rows;
    let report = glove_games::report::render_with(&rows, &answers);
    assert!(report.contains("Table 5: SUS score"), "{report}");
    assert!(report.contains("Table 6: raw NASA-TLX"), "{report}");
    let sus_row = report
        .lines()
        .skip_while(|l| !l.starts_with("Table 5"))
        .find(|l| l.starts_with("P01"))
        .unwrap();
    assert!(sus_row.contains("75.00"), "{sus_row}");
}
