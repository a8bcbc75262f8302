//! Headless simulation speed of the games: 600 frames of the maze with the glove bot (the whole glove pipeline,
//! the puppetry controller, rapier and the game) and with the keyboard bot, on the single-threaded executor
//! the headless runs use and on Bevy's multi-threaded one.
//!
//! `cargo bench --workspace --bench headless` (with `--workspace`, so that the release build shares the
//! games' Bevy features). Figures are in docs/benchmarks.md.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use criterion::{Criterion, criterion_group, criterion_main};
use glove_games::character::CharacterKind;
use glove_games::game::TrialInfo;
use glove_games::headless::{HeadlessExecutor, headless_app_on};
use glove_games::level::{GameKind, Level};
use glove_games::setup::GloveBotSettings;
use glove_games::setup::{ControlMode, PlayerSetup};

/// 600 frames (10 s of play at 60 Hz) of the maze from the start, per iteration, on each executor.
fn maze(c: &mut Criterion) {
    let level = Level::load(GameKind::Maze.default_level()).unwrap();
    let expressive = puppetry_testdata::mocap("RobotExpressive.glb").is_some();
    let glove_bot = || ControlMode::GloveBot(GloveBotSettings::default());
    let mut cases = vec![
        ("glove bot, box robot", glove_bot(), CharacterKind::Robot),
        (
            "keyboard bot, box robot",
            ControlMode::KeyboardBot,
            CharacterKind::Robot,
        ),
    ];
    if expressive {
        cases.push((
            "glove bot, RobotExpressive",
            glove_bot(),
            CharacterKind::Expressive,
        ));
    }
    let mut g = c.benchmark_group("maze 600 frames");
    g.sample_size(10);
    for (name, mode, character) in cases {
        // The bot's calibration is made once, outside the timing (a player calibrates before playing).
        let setup = PlayerSetup::prepared(mode, character).unwrap();
        for (executor, label) in [
            (HeadlessExecutor::SingleThreaded, "single-threaded"),
            (HeadlessExecutor::MultiThreaded, "multi-threaded"),
        ] {
            g.bench_function(format!("{name}, {label}"), |b| {
                b.iter_batched(
                    || {
                        headless_app_on(
                            level.clone(),
                            setup.clone(),
                            TrialInfo::default(),
                            executor,
                        )
                    },
                    |mut app| {
                        for _ in 0..600 {
                            app.update();
                        }
                        app
                    },
                    criterion::BatchSize::LargeInput,
                );
            });
        }
    }
    g.finish();
}

criterion_group!(benches, maze);
criterion_main!(benches);
