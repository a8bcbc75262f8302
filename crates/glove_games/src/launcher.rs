//! The launcher: pick a level, a character, an input and a player profile, or an evaluation session and a
//! participant. Its choices are applied by [`crate::session`]'s flow.

use crate::character::CharacterKind;
use crate::choice::{InputChoice, LauncherChoice, LauncherRequest};
use crate::evaluation::Session;
use crate::level::Level;
use crate::session::profile_path;
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use std::path::PathBuf;

/// What the launcher shows from disk, read again about once a second (a level saved, a session edited) or
/// when the session file's name changes, not every frame.
#[derive(Resource, Default)]
pub struct LauncherFiles {
    levels: Vec<(PathBuf, Result<Level, crate::level::LevelError>)>,
    session_file: String,
    session: Option<Result<Session, String>>,
    profile_saved: Option<(PathBuf, bool)>,
    read_at: Option<f64>,
}

/// Seconds between two readings of the launcher's files.
pub const LAUNCHER_REFRESH_S: f64 = 1.0;

impl LauncherFiles {
    /// Read the files again if they are older than [`LAUNCHER_REFRESH_S`] or the choice names another
    /// session or profile.
    pub fn refresh(&mut self, choice: &LauncherChoice, now: f64) {
        let stale = self.read_at.is_none_or(|t| now - t >= LAUNCHER_REFRESH_S);
        if stale {
            self.levels = Level::list(&crate::level::assets_dir().join("levels"));
        }
        if stale || self.session_file != choice.session || self.session.is_none() {
            self.session_file.clone_from(&choice.session);
            self.session = Some(
                Session::load(std::path::Path::new(&choice.session)).map_err(|e| e.to_string()),
            );
        }
        let profile = profile_path(&choice.profile, choice.character);
        if stale
            || self
                .profile_saved
                .as_ref()
                .is_none_or(|(p, _)| *p != profile)
        {
            let exists = profile.exists();
            self.profile_saved = Some((profile, exists));
        }
        if stale {
            self.read_at = Some(now);
        }
    }

    /// The level files found, each read or with its error.
    pub fn levels(&self) -> &[(PathBuf, Result<Level, crate::level::LevelError>)] {
        &self.levels
    }
}

/// The launcher's window (run in [`crate::session::Screen::Launcher`]).
pub(crate) fn launcher_ui(
    mut commands: Commands,
    mut contexts: EguiContexts,
    time: Res<Time<Real>>,
    mut files: ResMut<LauncherFiles>,
    mut choice: ResMut<LauncherChoice>,
) -> Result {
    files.refresh(&choice, time.elapsed_secs_f64());
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("glove-puppetry")
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .resizable(false)
        .collapsible(false)
        .show(ctx, |ui| {
            play_section(ui, &mut choice, &files, &mut commands);
            ui.separator();
            session_section(ui, &mut choice, &files, &mut commands);
            if let Some(e) = &choice.error {
                ui.separator();
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
        });
    Ok(())
}

/// Level, character, input and profile, and Start.
fn play_section(
    ui: &mut egui::Ui,
    choice: &mut LauncherChoice,
    files: &LauncherFiles,
    commands: &mut Commands,
) {
    ui.heading("Play");
    let levels = files.levels();
    egui::ComboBox::from_label("Level")
        .selected_text(
            levels
                .iter()
                .find(|(p, _)| *p == choice.level)
                .and_then(|(_, l)| l.as_ref().ok().map(|l| l.name.clone()))
                .unwrap_or_else(|| choice.level.display().to_string()),
        )
        .show_ui(ui, |ui| {
            for (path, level) in levels {
                match level {
                    Ok(l) => {
                        let label = format!("{} ({})", l.name, l.game.name());
                        ui.selectable_value(&mut choice.level, path.clone(), label);
                    }
                    Err(e) => {
                        ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                    }
                }
            }
        });
    egui::ComboBox::from_label("Character")
        .selected_text(choice.character.label())
        .show_ui(ui, |ui| {
            for c in CharacterKind::ALL {
                ui.selectable_value(&mut choice.character, c, c.label());
            }
        });
    egui::ComboBox::from_label("Input")
        .selected_text(choice.input.label())
        .show_ui(ui, |ui| {
            for i in InputChoice::ALL {
                ui.selectable_value(&mut choice.input, i, i.label());
            }
        });
    if choice.input == InputChoice::Replay {
        ui.horizontal(|ui| {
            ui.label("Recording (CSV)");
            ui.text_edit_singleline(&mut choice.replay);
        });
    }
    ui.horizontal(|ui| {
        ui.label("Player profile");
        ui.text_edit_singleline(&mut choice.profile);
    });
    if choice.input == InputChoice::Serial {
        ui.horizontal(|ui| {
            ui.label("Serial port");
            ui.text_edit_singleline(&mut choice.serial_port);
        });
        ui.label("No tracked wrist: the joystick steers and its click hops (docs/lucidgloves.md).");
    }
    if choice.input == InputChoice::Udp {
        ui.horizontal(|ui| {
            ui.label("UDP port");
            ui.add(egui::DragValue::new(&mut choice.udp_port));
        });
    }
    if choice.input.calibrates() {
        ui.label(match &files.profile_saved {
            Some((saved, true)) => format!("calibration saved in {}", saved.display()),
            _ => "no saved calibration: the glove is calibrated first".into(),
        });
        ui.checkbox(&mut choice.recalibrate, "Calibrate again");
    }
    if ui.button("Start").clicked() {
        commands.insert_resource(LauncherRequest::Play);
    }
}

/// The session file, its participants, and Start session.
fn session_section(
    ui: &mut egui::Ui,
    choice: &mut LauncherChoice,
    files: &LauncherFiles,
    commands: &mut Commands,
) {
    ui.heading("Evaluation session");
    ui.horizontal(|ui| {
        ui.label("Session file");
        ui.text_edit_singleline(&mut choice.session);
    });
    match &files.session {
        Some(Ok(s)) => {
            ui.label(format!(
                "{}: {} participants, {} trials per condition",
                s.name,
                s.participants.len(),
                s.trials
            ));
            let current = choice.participant.min(s.participants.len() - 1);
            egui::ComboBox::from_label("Participant")
                .selected_text(s.participants[current].clone())
                .show_ui(ui, |ui| {
                    for (i, p) in s.participants.iter().enumerate() {
                        ui.selectable_value(&mut choice.participant, i, p);
                    }
                });
            ui.label(
                "The glove condition uses the input above (the keyboard means the P5; a bot rehearses the session with both bots).",
            );
            if ui.button("Start session").clicked() {
                commands.insert_resource(LauncherRequest::Session);
            }
        }
        Some(Err(e)) => {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        None => {}
    }
}
