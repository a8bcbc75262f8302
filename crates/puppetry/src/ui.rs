//! The calibration stage's panel (feature `ui`): what to do, the countdown, recording progress, then the report
//! with plots of the main mapping functions and Accept / Retry buttons; or the failure message and Retry.
//! Add [`PuppetryUiPlugin`] after `PuppetryPlugin` (it adds `EguiPlugin` if missing).

use crate::components::{Stage, StageStep};
use crate::{Puppet, PuppetCommand, PuppetMode, PuppetrySettings};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};
use egui_plot::{Line, Plot, PlotPoints, Points, VLine};
use puppetry_core::calibration::{Calibration, Category, CoordinateMapping, Mapping};
use puppetry_core::controller::phase_mapping_by_bend;
use puppetry_core::coordinates::Coordinate;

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
        let at = puppet.clip_at(stage.clip_index);
        let clip = at.map_or(puppet.clip.name.as_str(), |(c, _)| c.name.as_str());
        let hop = at.is_some_and(|(_, role)| role == crate::BlendRole::Hop);
        let title = if puppet.clip_count() > 1 {
            format!(
                "Calibration: {clip} ({} of {})",
                stage.clip_index + 1,
                puppet.clip_count()
            )
        } else {
            format!("Calibration: {clip}")
        };
        egui::Window::new(title)
            .id(egui::Id::new(("puppetry-stage", entity)))
            .default_pos(egui::pos2(16.0, 16.0))
            .default_width(460.0)
            .show(ctx, |ui| {
                stage_contents(ui, entity, stage, hop, &settings, &mut commands)
            });
    }
    Ok(())
}

fn stage_contents(
    ui: &mut egui::Ui,
    entity: Entity,
    stage: &Stage,
    hop: bool,
    settings: &PuppetrySettings,
    commands: &mut MessageWriter<PuppetCommand>,
) {
    match &stage.step {
        StageStep::OpenHand(left) => {
            ui.label("First, your hand's range on this glove.");
            ui.heading(format!(
                "Open your hand: fingers straight ({:.0})",
                left.max(0.0).ceil()
            ));
        }
        StageStep::Fist(left) => {
            ui.label("First, your hand's range on this glove.");
            ui.heading(format!("Make a fist ({:.0})", left.max(0.0).ceil()));
        }
        StageStep::Countdown(left) => {
            // A gait is mimicked with the fingers alone (a glove without a tracked wrist calibrates it too); only
            // a hop clip asks for the wrist.
            ui.label(if hop {
                "Watch the character and mimic its hop with the glove: move the hand up and down with it."
            } else {
                "Watch the character and mimic it with the glove: walk the index and middle fingers like its legs (extend a finger as its leg swings forward)."
            });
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
        StageStep::Fitting => {
            ui.label("Fitting the mapping functions to your recording…");
            ui.spinner();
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
                    "Quality: RMS {:.1} deg over the driven joints{}; speed error {:.1}%",
                    cal.quality.rms_degrees,
                    cal.held_out_degrees().map_or(String::new(), |h| format!(
                        " ({h:.1} deg on cycles each half's fit never saw)"
                    )),
                    100.0 * cal.quality.speed_error
                ));
                ui.horizontal_wrapped(|ui| {
                    for mapping in main_mappings(cal, 4) {
                        plot(ui, cal, mapping);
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

/// A small fixed plot: no dragging, zooming or scrolling (the stage is watched, not explored), no legend.
fn fixed_plot(id: &str, width: f32, height: f32) -> Plot<'static> {
    Plot::new(id.to_owned())
        .width(width)
        .height(height)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .show_x(false)
        .show_y(false)
}

/// The glove's last seconds beside the clip's cycles: index and middle bends (0 straight at the bottom, 1 bent
/// at the top), the wrist height scaled to the panel, and a line where each of the clip's gait cycles begins.
fn finger_trace(ui: &mut egui::Ui, stage: &Stage) {
    let (now, window, period) = (stage.clip_time, stage.trace.window(), stage.period());
    let heights = stage.trace.points().filter_map(|p| p.wrist_height);
    let (lo, hi) = heights.fold((f32::MAX, f32::MIN), |(lo, hi), h| (lo.min(h), hi.max(h)));
    let span = (hi - lo).max(0.02);
    let series: [(&str, egui::Color32, &TraceValue); 3] = [
        ("wrist height", WRIST, &|p| {
            p.wrist_height.map(|h| (h - lo) / span)
        }),
        ("index", INDEX, &|p| Some(p.index)),
        ("middle", MIDDLE, &|p| Some(p.middle)),
    ];
    fixed_plot("finger trace", 420.0, 90.0)
        .include_x(now - window)
        .include_x(now)
        .include_y(0.0)
        .include_y(1.0)
        .show_axes([false, false])
        .show(ui, |plot| {
            if period > 0.0 {
                let mut k = ((now - window) / period).ceil().max(0.0);
                while k * period <= now {
                    plot.vline(
                        VLine::new("cycle", k * period)
                            .color(egui::Color32::from_gray(90))
                            .width(1.0),
                    );
                    k += 1.0;
                }
            }
            for (name, colour, value) in series {
                let pts: Vec<[f64; 2]> = stage
                    .trace
                    .points()
                    .filter_map(|p| value(p).map(|v| [p.time, f64::from(v.clamp(0.0, 1.0))]))
                    .collect();
                if pts.len() > 1 {
                    plot.line(
                        Line::new(name, PlotPoints::from(pts))
                            .color(colour)
                            .width(1.5),
                    );
                }
            }
        });
    ui.horizontal(|ui| {
        ui.colored_label(INDEX, "index");
        ui.colored_label(MIDDLE, "middle");
        ui.colored_label(WRIST, "wrist height");
        ui.weak(format!("lines: the clip's {period:.2} s cycles"));
    });
}

/// The driven rotation coordinates with the largest ranges.
fn main_mappings(cal: &Calibration, n: usize) -> Vec<&CoordinateMapping> {
    let mut v: Vec<&CoordinateMapping> = cal
        .coordinates
        .iter()
        .filter(|d| {
            d.category != Category::Exceptional
                && d.inc.is_some()
                && matches!(d.kind, Coordinate::Rotation { .. })
        })
        .collect();
    v.sort_by(|a, b| {
        (b.clip_range.1 - b.clip_range.0).total_cmp(&(a.clip_range.1 - a.clip_range.0))
    });
    v.truncate(n);
    v
}

/// One coordinate's mapping functions (f_inc red, f_dec blue) over the calibrated range, with the calibration
/// samples as dots, between the joint limits.
fn plot(ui: &mut egui::Ui, cal: &Calibration, mapping: &CoordinateMapping) {
    let (Some(inc), Some(dec)) = (&mapping.inc, &mapping.dec) else {
        return;
    };
    const RED: egui::Color32 = egui::Color32::from_rgb(214, 39, 40);
    const BLUE: egui::Color32 = egui::Color32::from_rgb(31, 119, 180);
    let name = mapping.kind.name(&cal.skeleton);
    ui.vertical(|ui| {
        ui.small(&name);
        fixed_plot(&format!("mapping {name}"), 200.0, 110.0)
            .include_x(inc.lo)
            .include_x(inc.hi)
            .include_y(mapping.limits.0)
            .include_y(mapping.limits.1)
            .show_axes([false, false])
            .show(ui, |plot| {
                for (label, samples, colour) in [
                    ("samples rising", &mapping.samples_inc, RED),
                    ("samples falling", &mapping.samples_dec, BLUE),
                ] {
                    let pts: Vec<[f64; 2]> = samples.iter().map(|(x, y)| [*x, *y]).collect();
                    plot.points(
                        Points::new(label, PlotPoints::from(pts))
                            .radius(1.2)
                            .color(colour.gamma_multiply(0.5)),
                    );
                }
                // The mapping the controller uses is drawn bold: the paper's per bend, or the clip's own curve
                // by phase (what it gives a steady finger against the bend).
                let by_phase = mapping.mapping == Mapping::Phase;
                for (label, f, colour) in [("f_inc", inc, RED), ("f_dec", dec, BLUE)] {
                    let pts: Vec<[f64; 2]> = (0..=40)
                        .map(|i| {
                            let x = f.lo + (f.hi - f.lo) * f64::from(i) / 40.0;
                            [x, f.eval(x)]
                        })
                        .collect();
                    plot.line(
                        Line::new(label, PlotPoints::from(pts))
                            .color(if by_phase {
                                colour.gamma_multiply(0.4)
                            } else {
                                colour
                            })
                            .width(if by_phase { 0.8 } else { 1.5 }),
                    );
                }
                let index = cal.coordinates.iter().position(|d| d.kind == mapping.kind);
                if by_phase
                    && let Some([rising, falling]) =
                        index.and_then(|k| phase_mapping_by_bend(cal, k))
                {
                    for (label, pts, colour) in [
                        ("by phase, rising", rising, RED),
                        ("by phase, falling", falling, BLUE),
                    ] {
                        let pts: Vec<[f64; 2]> = pts.into_iter().map(|(x, y)| [x, y]).collect();
                        plot.line(
                            Line::new(label, PlotPoints::from(pts))
                                .color(colour)
                                .width(1.5),
                        );
                    }
                }
            });
    });
}
