//! Integration tests, one binary with a module per crate (links once).

mod glove_input_plugin;
mod puppetry_plugin;
mod reflection;
#[cfg(unix)]
mod serial_glove;

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};
use bevy::prelude::*;

/// Make schedule ambiguities an error in the schedules the plugins add systems to: two systems that touch the
/// same data in no stated order fail the test instead of running in an order that changes from build to build.
pub fn deny_ambiguities(app: &mut App) {
    fn deny(app: &mut App, label: impl ScheduleLabel) {
        app.edit_schedule(label, |s| {
            s.set_build_settings(ScheduleBuildSettings {
                ambiguity_detection: LogLevel::Error,
                ..Default::default()
            });
        });
    }
    deny(app, PreUpdate);
    deny(app, Update);
    deny(app, PostUpdate);
}
