//! The HUD over a trial (time, collisions, the game's score, the input and its cadence, the countdown, the
//! result) and the session's between-trials panel.

use crate::controls::Countdown;
use crate::game::{ActiveLevel, CharacterMotion, PlayerCharacter, Trial, TrialInfo, TrialPhase};
use crate::level::GameKind;
use crate::session::Screen;
use crate::setup::PlayerSetup;
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use glove_input::GloveConnected;
use puppetry::prelude::*;

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
pub(crate) fn hud_ui(
    mut contexts: EguiContexts,
    screen: Res<State<Screen>>,
    level: Res<ActiveLevel>,
    trial: Res<Trial>,
    setup: Res<PlayerSetup>,
    info: Res<TrialInfo>,
    characters: Query<&CharacterMotion, With<PlayerCharacter>>,
    puppets: Query<(&PuppetMode, &LocomotionIntent)>,
    gloves: Query<(), With<GloveConnected>>,
    countdown: Res<Countdown>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Screen::Between(msg) = screen.get() {
        egui::Window::new("Session")
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .collapsible(false)
            .show(ctx, |ui| {
                ui.label(msg);
                ui.label("Esc: stop the session (finished trials are saved).");
            });
        return Ok(());
    }
    if *screen.get() != Screen::Playing {
        return Ok(());
    }
    egui::Window::new("HUD")
        .title_bar(false)
        .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-12.0, 12.0))
        .resizable(false)
        .show(ctx, |ui| {
            let l = &level.0;
            ui.strong(if info.practice {
                format!("{} (practice)", l.name)
            } else {
                l.name.clone()
            });
            ui.label(format!("time {:.1} s", trial.time));
            ui.label(format!("collisions {}", trial.collisions));
            match l.game {
                GameKind::Hop => {
                    ui.label(format!(
                        "cleared {} of {}",
                        trial.score.obstacles_cleared, trial.score.obstacles_total
                    ));
                }
                GameKind::Zigzag => {
                    ui.label(match trial.score.hit {
                        None => "shot: not yet".to_string(),
                        Some(true) => "shot: hit".into(),
                        Some(false) => "shot: missed".into(),
                    });
                }
                GameKind::Maze => {}
            }
            ui.separator();
            ui.label(format!("input: {}", setup.mode.name()));
            if setup.mode.uses_glove() {
                ui.label(if gloves.is_empty() {
                    "glove: not connected".to_string()
                } else {
                    "glove: connected".into()
                });
                // What steers depends on what the glove tracks.
                ui.label(if setup.wrist {
                    "walk: two fingers   turn: the wrist   hop: raise the hand"
                } else {
                    "walk: two fingers   turn: the joystick   hop: its click"
                });
                for (mode, intent) in &puppets {
                    if let PuppetMode::Controlling(c) = mode {
                        let cycle = c.output().cycle;
                        ui.label(format!(
                            "cadence {:.2} Hz{}",
                            if cycle > 0.0 { 1.0 / cycle } else { 0.0 },
                            if intent.glove_active {
                                ""
                            } else {
                                " (no input)"
                            }
                        ));
                    }
                }
            }
            if let Ok(m) = characters.single() {
                ui.label(format!("speed {:.2} m/s", m.speed));
            }
            if let Some(msg) = &trial.message {
                ui.colored_label(egui::Color32::YELLOW, msg);
            }
            phase_lines(ui, &trial, &setup, &countdown);
        });
    Ok(())
}

/// What the HUD says of the trial's phase: the keyboard's countdown, the glove's calibration, the result.
fn phase_lines(ui: &mut egui::Ui, trial: &Trial, setup: &PlayerSetup, countdown: &Countdown) {
    match trial.phase {
        TrialPhase::Waiting if !setup.mode.uses_glove() => {
            ui.heading(format!(
                "{:.0}",
                (setup.countdown - countdown.0).max(0.0).ceil()
            ));
        }
        TrialPhase::Waiting => {
            ui.label("calibrate the glove to start");
        }
        TrialPhase::Finished => {
            if let Some(r) = &trial.result {
                ui.separator();
                ui.strong(if r.reached_goal {
                    "finished"
                } else {
                    "time is up"
                });
                ui.label(format!("{:.1} s, {} collisions", r.time_s, r.collisions));
            }
            ui.label("Enter: again   Esc: launcher");
        }
        _ => {}
    }
}
