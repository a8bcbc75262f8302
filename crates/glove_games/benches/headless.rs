//! Headless simulation speed of the games: frames of the maze per second of one core, with the glove bot
//! (the whole glove pipeline, the puppetry controller, rapier and the game) and with the keyboard bot.
//!
//! `cargo bench -p glove_games --bench headless`. Figures are in docs/benchmarks.md.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use criterion::{Criterion, criterion_group, criterion_main};
use glove_games::bots::GloveBotSettings;
use glove_games::character::CharacterKind;
use glove_games::controls::{ControlMode, PlayerSetup};
use glove_games::game::TrialInfo;
use glove_games::headless::headless_app;
use glove_games::level::{GameKind, Level};

/// 600 frames (10 s of play at 60 Hz) of the maze from the start, per iteration.
fn maze(c: &mut Criterion) {
    let level = Level::load(GameKind::Maze.default_level()).unwrap();
    for (name, mode) in [
        (
            "maze_glove_bot_600_frames",
            ControlMode::GloveBot(GloveBotSettings::default()),
        ),
        ("maze_keyboard_bot_600_frames", ControlMode::KeyboardBot),
    ] {
        // The bot's calibration is made once, outside the timing (a player calibrates before playing).
        let setup = PlayerSetup::prepared(mode, CharacterKind::Robot).unwrap();
        c.bench_function(name, |b| {
            b.iter_batched(
                || headless_app(level.clone(), setup.clone(), TrialInfo::default()),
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

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = maze
}
criterion_main!(benches);
