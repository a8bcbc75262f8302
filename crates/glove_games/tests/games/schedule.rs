//! The games' schedules have a fixed order: two systems that touch the same data in no stated order are an
//! error here (as in the plugins' own tests), so a trial runs the same way on every build and executor.

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};
use bevy::prelude::*;
use glove_games::character::CharacterKind;
use glove_games::game::TrialInfo;
use glove_games::level::{GameKind, Level};
use glove_games::setup::{ControlMode, PlayerSetup};

fn deny(app: &mut App, label: impl ScheduleLabel) {
    app.edit_schedule(label, |s| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..Default::default()
        });
    });
}

#[test]
fn the_games_schedules_have_no_ambiguities() {
    for mode in [ControlMode::KeyboardBot, ControlMode::Keyboard] {
        let setup = PlayerSetup::prepared(mode, CharacterKind::Robot).unwrap();
        let level = Level::load(GameKind::Hop.default_level()).unwrap();
        let mut app = glove_games::headless::headless_app(level, setup, TrialInfo::default());
        deny(&mut app, PreUpdate);
        deny(&mut app, Update);
        deny(&mut app, PostUpdate);
        // The schedule is built (and checked) on its first run.
        app.update();
    }
}
