//! The glove-puppetry games: hop over obstacles, zigzag between boxes and shoot, and the maze; keyboard mode
//! (the paper's baseline), bots, headless runs, evaluation sessions and their report, the launcher, and the
//! glove monitor.

pub mod bots;
pub mod character;
pub mod choice;
pub mod controls;
pub mod evaluation;
pub mod feedback;
pub mod game;
pub mod headless;
pub mod hop;
pub mod hud;
pub mod keyboard;
pub mod launcher;
pub mod layout;
pub mod level;
pub mod maze;
pub mod monitor;
pub mod participant;
pub mod participant_bot;
pub mod play;
pub mod plugins;
pub mod power;
pub mod puppet_demo;
pub mod questionnaire;
pub mod questionnaire_ui;
pub mod report;
pub mod report_page;
pub mod results;
pub mod robots;
pub mod screenshot;
pub mod session;
pub mod setup;
pub mod sound;
pub mod source_args;
pub mod stats;
pub mod trial_files;
pub mod trial_picture;
pub mod zigzag;

pub use plugins::GamesPlugins;

/// The window every `glove-games` app opens: 1280x720 (the size of the docs' screenshots and of the rendering
/// tests' pictures), with `title`.
pub fn window_plugin(title: &str) -> bevy::window::WindowPlugin {
    bevy::window::WindowPlugin {
        primary_window: Some(bevy::window::Window {
            title: title.into(),
            resolution: (1280, 720).into(),
            ..Default::default()
        }),
        ..Default::default()
    }
}
