//! The launcher: pick a level, a character, an input and a player profile, or an evaluation session and a
//! participant. Its choices are applied by [`crate::session`]'s flow.

use crate::character::CharacterKind;
use crate::evaluation::Session;
use crate::game::TrialInfo;
use crate::level::{GameKind, Level};
use crate::session::{Screen, profile_path, start_game, start_session};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use std::path::PathBuf;

/// The launcher's choices.
#[derive(Resource, Clone, Debug)]
pub struct LauncherChoice {
    /// The level file.
    pub level: PathBuf,
    /// The character.
    pub character: CharacterKind,
    /// The input.
    pub input: InputChoice,
    /// A replay file for [`InputChoice::Replay`].
    pub replay: String,
    /// The port for [`InputChoice::Udp`].
    pub udp_port: u16,
    /// The cadence for [`InputChoice::Synthetic`], Hz.
    pub synth_hz: f64,
    /// The player's profile name (calibrations are saved as `profiles/NAME.calibration.ron`).
    pub profile: String,
    /// Calibrate again even if the profile has a calibration.
    pub recalibrate: bool,
    /// An evaluation session file.
    pub session: String,
    /// The participant to run in the session.
    pub participant: usize,
    /// The last error to show.
    pub error: Option<String>,
}

/// Inputs the launcher offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputChoice {
    /// Arrow keys.
    Keyboard,
    /// A P5 glove.
    P5,
    /// The keyboard/mouse glove (J/K walk, mouse turns, Space hops).
    VirtualGlove,
    /// A glove recording, looped.
    Replay,
    /// A hand tracker sending UDP JSON samples (docs/formats.md).
    Udp,
    /// A synthetic glove walking at a steady cadence.
    Synthetic,
    /// The glove bot.
    GloveBot,
    /// The keyboard bot.
    KeyboardBot,
}

impl InputChoice {
    const ALL: [InputChoice; 8] = [
        InputChoice::Keyboard,
        InputChoice::P5,
        InputChoice::VirtualGlove,
        InputChoice::Replay,
        InputChoice::Udp,
        InputChoice::Synthetic,
        InputChoice::GloveBot,
        InputChoice::KeyboardBot,
    ];

    fn label(self) -> &'static str {
        match self {
            InputChoice::Keyboard => "Keyboard (arrows)",
            InputChoice::P5 => "P5 glove",
            InputChoice::VirtualGlove => "Virtual glove (J/K, mouse, Space)",
            InputChoice::Replay => "Glove recording (replay)",
            InputChoice::Udp => "Hand tracker (UDP)",
            InputChoice::Synthetic => "Synthetic glove",
            InputChoice::GloveBot => "Glove bot",
            InputChoice::KeyboardBot => "Keyboard bot",
        }
    }

    /// Whether a person's glove (or a stand-in for one) is calibrated and saved in a profile.
    pub fn calibrates(self) -> bool {
        !matches!(
            self,
            InputChoice::Keyboard | InputChoice::KeyboardBot | InputChoice::GloveBot
        )
    }
}

impl LauncherChoice {
    /// Set the input from its command-line name: `keyboard`, `keyboard-bot`, or a glove source
    /// ([`glove_device::SOURCE_FORMS`]; `bot`, or `glove-bot`, is the glove bot).
    ///
    /// # Errors
    /// A message listing the names.
    pub fn set_input(&mut self, text: &str) -> Result<(), String> {
        use glove_device::GloveSourceSpec as Spec;
        self.input = match text {
            "keyboard" => InputChoice::Keyboard,
            "keyboard-bot" => InputChoice::KeyboardBot,
            glove => match Spec::parse(glove).map_err(|_| {
                format!(
                    "unknown input {text:?}; use keyboard, keyboard-bot or a glove: {}",
                    glove_device::SOURCE_FORMS
                )
            })? {
                Spec::P5 => InputChoice::P5,
                Spec::Virtual => InputChoice::VirtualGlove,
                Spec::Bot => InputChoice::GloveBot,
                Spec::Replay(file) => {
                    self.replay = file.display().to_string();
                    InputChoice::Replay
                }
                Spec::Udp(port) => {
                    self.udp_port = port;
                    InputChoice::Udp
                }
                Spec::Synth(hz) => {
                    self.synth_hz = hz;
                    InputChoice::Synthetic
                }
            },
        };
        Ok(())
    }
}

impl Default for LauncherChoice {
    fn default() -> Self {
        LauncherChoice {
            level: GameKind::Maze.default_level(),
            character: CharacterKind::default(),
            input: InputChoice::Keyboard,
            replay: String::new(),
            udp_port: glove_device::network::DEFAULT_PORT,
            synth_hz: glove_device::GloveSourceSpec::DEFAULT_SYNTH_HZ,
            profile: "player".into(),
            recalibrate: false,
            session: crate::level::assets_dir()
                .join("sessions/pilot.ron")
                .display()
                .to_string(),
            participant: 0,
            error: None,
        }
    }
}

/// Requests from the launcher UI, applied with world access.
#[derive(Resource)]
pub enum LauncherRequest {
    /// Play the chosen level with the chosen input.
    Play,
    /// Run the chosen session for the chosen participant.
    Session,
}

pub(crate) fn launcher_ui(
    mut commands: Commands,
    mut contexts: EguiContexts,
    screen: Res<Screen>,
    mut choice: ResMut<LauncherChoice>,
) -> Result {
    if *screen != Screen::Launcher {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("glove-puppetry")
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .resizable(false)
        .collapsible(false)
        .show(ctx, |ui| {
            ui.heading("Play");
            let levels = Level::list(&crate::level::assets_dir().join("levels"));
            egui::ComboBox::from_label("Level")
                .selected_text(
                    levels
                        .iter()
                        .find(|(p, _)| *p == choice.level)
                        .and_then(|(_, l)| l.as_ref().ok().map(|l| l.name.clone()))
                        .unwrap_or_else(|| choice.level.display().to_string()),
                )
                .show_ui(ui, |ui| {
                    for (path, level) in &levels {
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
            if choice.input == InputChoice::Udp {
                ui.horizontal(|ui| {
                    ui.label("UDP port");
                    ui.add(egui::DragValue::new(&mut choice.udp_port));
                });
            }
            if choice.input.calibrates() {
                let saved = profile_path(&choice.profile, choice.character);
                ui.label(if saved.exists() {
                    format!("calibration saved in {}", saved.display())
                } else {
                    "no saved calibration: the glove is calibrated first".into()
                });
                ui.checkbox(&mut choice.recalibrate, "Calibrate again");
            }
            if ui.button("Start").clicked() {
                commands.insert_resource(LauncherRequest::Play);
            }
            ui.separator();
            ui.heading("Evaluation session");
            ui.horizontal(|ui| {
                ui.label("Session file");
                ui.text_edit_singleline(&mut choice.session);
            });
            match Session::load(std::path::Path::new(&choice.session)) {
                Ok(s) => {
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
                Err(e) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                }
            }
            if let Some(e) = &choice.error {
                ui.separator();
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
        });
    Ok(())
}

/// Apply the launcher's request (needs the whole world).
pub fn apply_launcher_request(world: &mut World) {
    let Some(request) = world.remove_resource::<LauncherRequest>() else {
        return;
    };
    let choice = world.resource::<LauncherChoice>().clone();
    let result = match request {
        LauncherRequest::Play => Level::load(&choice.level)
            .map_err(|e| e.to_string())
            .and_then(|level| start_game(world, &choice, level, TrialInfo::default())),
        LauncherRequest::Session => start_session(world, &choice),
    };
    world.resource_mut::<LauncherChoice>().error = result.err();
}
