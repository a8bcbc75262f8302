//! The calibration stage's panel (feature `ui`): what to do, the countdown, recording progress, then the report
//! with plots of the main mapping functions and Accept / Retry buttons; or the failure message and Retry.
//! Add [`PuppetryUiPlugin`] after `PuppetryPlugin` (it adds `EguiPlugin` if missing).

use crate::components::{Stage, StageStep};
use crate::{Puppet, PuppetCommand, PuppetMode, PuppetrySettings};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};
use puppetry_core::calibration::{Calibration, Category, DofCal};
use puppetry_core::dofs::DofKind;

/// Shows the calibration stage of every puppet in it.
pub struct PuppetryUiPlugin;

impl Plugin for PuppetryUiPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<EguiPlugin>() {
            app.add_plugins(EguiPlugin::default());
        }
        app.add_systems(EguiPrimaryContextPass, stage_panel);
    }
}

fn stage_panel(
    mut contexts: EguiContexts,
    settings: Res<PuppetrySettings>,
    puppets: Query<(Entity, &Puppet, &PuppetMode)>,
    mut commands: MessageWriter<PuppetCommand>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    for (entity, puppet, mode) in &puppets {
        let PuppetMode::Calibrating(stage) = mode else {
            continue;
        };
        egui::Window::new(format!("Calibration: {}", puppet.clip.name))
            .id(egui::Id::new(("puppetry-stage", entity)))
            .default_pos(egui::pos2(16.0, 16.0))
            .default_width(460.0)
            .show(ctx, |ui| {
                stage_contents(ui, entity, stage, &settings, &mut commands)
            });
    }
    Ok(())
}

fn stage_contents(
    ui: &mut egui::Ui,
    entity: Entity,
    stage: &Stage,
    settings: &PuppetrySettings,
    commands: &mut MessageWriter<PuppetCommand>,
) {
    match &stage.step {
        StageStep::Countdown(left) => {
            ui.label("Watch the character and mimic it with the glove: walk the index and middle fingers like its legs (extend a finger as its leg swings forward), or move the hand up and down for a hop.");
            ui.heading(format!("Recording starts in {:.0}", left.max(0.0).ceil()));
        }
        StageStep::Recording(elapsed) => {
            let total = f64::from(settings.record_cycles) * stage.period();
            ui.label("Recording: keep mimicking the character.");
            ui.add(
                egui::ProgressBar::new((f64::from(*elapsed) / total).clamp(0.0, 1.0) as f32)
                    .text(format!("{elapsed:.1} / {total:.1} s")),
            );
            ui.label(format!("{} glove samples", stage.recording.len()));
        }
        StageStep::Failed(message) => {
            ui.colored_label(egui::Color32::LIGHT_RED, "Calibration failed");
            ui.label(message);
            if ui.button("Retry").clicked() {
                commands.write(PuppetCommand::Retry(entity));
            }
        }
        StageStep::Review(report) => {
            if let Some(cal) = stage.pending() {
                ui.label(format!(
                    "Quality: RMS {:.1} deg over the driven joints; speed error {:.1}%",
                    cal.quality.rms_degrees,
                    100.0 * cal.quality.speed_error
                ));
                ui.horizontal_wrapped(|ui| {
                    for dof in main_mappings(cal, 4) {
                        plot(ui, cal, dof);
                    }
                });
            }
            egui::ScrollArea::vertical()
                .max_height(220.0)
                .show(ui, |ui| {
                    ui.monospace(report);
                });
            ui.horizontal(|ui| {
                if ui.button("Accept").clicked() {
                    commands.write(PuppetCommand::Accept(entity));
                }
                if ui.button("Retry").clicked() {
                    commands.write(PuppetCommand::Retry(entity));
                }
            });
        }
    }
}

/// The driven rotation coordinates with the largest ranges.
fn main_mappings(cal: &Calibration, n: usize) -> Vec<&DofCal> {
    let mut v: Vec<&DofCal> = cal
        .dofs
        .iter()
        .filter(|d| {
            d.category != Category::Exceptional
                && d.inc.is_some()
                && matches!(d.kind, DofKind::Rotation { .. })
        })
        .collect();
    v.sort_by(|a, b| {
        (b.clip_range.1 - b.clip_range.0).total_cmp(&(a.clip_range.1 - a.clip_range.0))
    });
    v.truncate(n);
    v
}

fn plot(ui: &mut egui::Ui, cal: &Calibration, dof: &DofCal) {
    let (Some(inc), Some(dec)) = (&dof.inc, &dof.dec) else {
        return;
    };
    ui.vertical(|ui| {
        ui.small(dof.kind.name(&cal.skeleton));
        let (rect, _) = ui.allocate_exact_size(egui::vec2(200.0, 110.0), egui::Sense::hover());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, egui::Color32::from_gray(28));
        let (y0, y1) = (dof.limits.0, dof.limits.1);
        let to = |x: f64, y: f64| {
            egui::pos2(
                rect.left() + ((x - inc.lo) / (inc.hi - inc.lo)) as f32 * rect.width(),
                rect.bottom() - ((y - y0) / (y1 - y0)) as f32 * rect.height(),
            )
        };
        for (samples, colour) in [
            (&dof.samples_inc, egui::Color32::from_rgb(214, 39, 40)),
            (&dof.samples_dec, egui::Color32::from_rgb(31, 119, 180)),
        ] {
            for (x, y) in samples {
                painter.circle_filled(to(*x, *y), 1.2, colour.gamma_multiply(0.5));
            }
        }
        for (f, colour) in [
            (inc, egui::Color32::from_rgb(214, 39, 40)),
            (dec, egui::Color32::from_rgb(31, 119, 180)),
        ] {
            let pts: Vec<egui::Pos2> = (0..=40)
                .map(|i| {
                    let x = f.lo + (f.hi - f.lo) * f64::from(i) / 40.0;
                    to(x, f.eval(x))
                })
                .collect();
            painter.add(egui::Shape::line(pts, egui::Stroke::new(1.5, colour)));
        }
    });
}
