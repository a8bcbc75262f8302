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
            finger_trace(ui, stage);
        }
        StageStep::Recording(elapsed) => {
            let total = f64::from(settings.record_cycles) * stage.period();
            ui.label("Recording: keep mimicking the character.");
            ui.add(
                egui::ProgressBar::new((f64::from(*elapsed) / total).clamp(0.0, 1.0) as f32)
                    .text(format!("{elapsed:.1} / {total:.1} s")),
            );
            ui.label(format!("{} glove samples", stage.recording.len()));
            finger_trace(ui, stage);
        }
        StageStep::Failed(message) => {
            ui.colored_label(egui::Color32::LIGHT_RED, "Calibration failed");
            ui.label(message);
            finger_trace(ui, stage);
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

/// What a trace line plots of a point (`None`: no point there).
type TraceValue<'a> = dyn Fn(&crate::TracePoint) -> Option<f32> + 'a;

const INDEX: egui::Color32 = egui::Color32::from_rgb(255, 127, 14);
const MIDDLE: egui::Color32 = egui::Color32::from_rgb(44, 160, 44);
const WRIST: egui::Color32 = egui::Color32::from_gray(170);

/// The glove's last seconds beside the clip's cycles: index and middle bends (0 straight at the bottom, 1 bent
/// at the top), the wrist height scaled to the panel, and a tick where each of the clip's gait cycles begins.
fn finger_trace(ui: &mut egui::Ui, stage: &Stage) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(420.0, 90.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(28));
    let (now, window, period) = (stage.clip_time, stage.trace.window(), stage.period());
    let x = |t: f64| rect.right() - ((now - t) / window) as f32 * rect.width();
    let y = |v: f32| rect.bottom() - v.clamp(0.0, 1.0) * rect.height();
    if period > 0.0 {
        let mut k = ((now - window) / period).ceil().max(0.0);
        while k * period <= now {
            let tx = x(k * period);
            painter.line_segment(
                [egui::pos2(tx, rect.top()), egui::pos2(tx, rect.bottom())],
                egui::Stroke::new(1.0, egui::Color32::from_gray(70)),
            );
            k += 1.0;
        }
    }
    let heights = stage.trace.points().filter_map(|p| p.wrist_height);
    let (lo, hi) = heights.fold((f32::MAX, f32::MIN), |(lo, hi), h| (lo.min(h), hi.max(h)));
    let span = (hi - lo).max(0.02);
    let series: [(egui::Color32, &TraceValue); 3] = [
        (WRIST, &|p| p.wrist_height.map(|h| (h - lo) / span)),
        (INDEX, &|p| Some(p.index)),
        (MIDDLE, &|p| Some(p.middle)),
    ];
    for (colour, value) in series {
        let pts: Vec<egui::Pos2> = stage
            .trace
            .points()
            .filter_map(|p| value(p).map(|v| egui::pos2(x(p.time), y(v))))
            .collect();
        if pts.len() > 1 {
            painter.add(egui::Shape::line(pts, egui::Stroke::new(1.5, colour)));
        }
    }
    ui.horizontal(|ui| {
        ui.colored_label(INDEX, "index");
        ui.colored_label(MIDDLE, "middle");
        ui.colored_label(WRIST, "wrist height");
        ui.weak(format!("ticks: the clip's {period:.2} s cycles"));
    });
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
