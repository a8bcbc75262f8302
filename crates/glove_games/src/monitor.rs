//! The glove monitor: each glove's bends, wrist pose and buttons live, with a plot of the last seconds of each
//! finger. Works with any source: the P5, the virtual glove, a replay file, the network.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};
use glove_device::{FINGER_COUNT, Finger};
use glove_input::prelude::*;
use std::collections::{HashMap, VecDeque};

/// Seconds of history plotted.
pub const HISTORY_SECONDS: f64 = 5.0;

/// Recent bends of each glove.
#[derive(Resource, Default)]
pub struct MonitorHistory {
    traces: HashMap<Entity, VecDeque<(f64, [f32; FINGER_COUNT])>>,
    rates: HashMap<Entity, VecDeque<f64>>,
}

impl MonitorHistory {
    /// Samples kept for a glove.
    pub fn len(&self, glove: Entity) -> usize {
        self.traces.get(&glove).map_or(0, VecDeque::len)
    }

    /// Whether nothing has been recorded.
    pub fn is_empty(&self) -> bool {
        self.traces.is_empty()
    }
}

/// The monitor window (needs a window, a camera and `GloveInputPlugin`).
pub struct GloveMonitorPlugin;

impl Plugin for GloveMonitorPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<EguiPlugin>() {
            app.add_plugins(EguiPlugin::default());
        }
        app.init_resource::<MonitorHistory>()
            .add_systems(Startup, spawn_camera)
            .add_systems(Update, record_history)
            .add_systems(EguiPrimaryContextPass, draw_monitor);
    }
}

fn spawn_camera(mut commands: Commands) {
    commands.spawn(Camera2d);
}

fn record_history(
    time: Res<Time>,
    mut history: ResMut<MonitorHistory>,
    mut samples: MessageReader<GloveSampleEvent>,
) {
    let now = time.elapsed_secs_f64();
    for s in samples.read() {
        // Plot on the glove's own clock, so samples that arrive together in one frame keep their spacing.
        let trace = history.traces.entry(s.entity).or_default();
        if trace.back().is_some_and(|(t, _)| s.sample.time < *t) {
            trace.clear(); // the source's clock restarted (a replay looped, a glove reconnected)
        }
        trace.push_back((s.sample.time, s.sample.bends));
        let latest = s.sample.time;
        while trace
            .front()
            .is_some_and(|(t, _)| latest - t > HISTORY_SECONDS)
        {
            trace.pop_front();
        }
        let rate = history.rates.entry(s.entity).or_default();
        rate.push_back(now);
        while rate.front().is_some_and(|t| now - t > 1.0) {
            rate.pop_front();
        }
    }
}

const COLORS: [egui::Color32; FINGER_COUNT] = [
    egui::Color32::from_rgb(230, 159, 0),
    egui::Color32::from_rgb(86, 180, 233),
    egui::Color32::from_rgb(0, 158, 115),
    egui::Color32::from_rgb(204, 121, 167),
    egui::Color32::from_rgb(213, 94, 0),
];

fn draw_monitor(
    mut contexts: EguiContexts,
    time: Res<Time>,
    history: Res<MonitorHistory>,
    gloves: Query<(Entity, &Glove, &GloveState)>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let now = time.elapsed_secs_f64();
    let mut viewport = egui::Ui::new(
        ctx.clone(),
        "glove-monitor".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    egui::CentralPanel::default().show(&mut viewport, |ui| {
        ui.heading("Glove monitor");
        if gloves.is_empty() {
            ui.label("No glove connected. Plug in a P5 (see docs/p5-linux.md), or start with --source virtual, synth, udp or replay:FILE.csv.");
        }
        let mut sorted: Vec<_> = gloves.iter().collect();
        sorted.sort_by_key(|(_, g, _)| g.id);
        for (entity, glove, state) in sorted {
            ui.separator();
            let rate = history.rates.get(&entity).map_or(0, VecDeque::len);
            ui.label(
                egui::RichText::new(format!(
                    "{glove}: {} | {rate} samples/s | {} samples | {} bad reports",
                    if state.connected { "connected" } else { "disconnected" },
                    state.samples,
                    state.bad_reports
                ))
                .strong(),
            );
            if let Some(reason) = state.last_disconnect.as_ref().filter(|_| !state.connected) {
                ui.colored_label(egui::Color32::LIGHT_RED, format!("last disconnect: {reason}"));
            }
            ui.horizontal(|ui| {
                for f in Finger::ALL {
                    ui.vertical(|ui| {
                        ui.colored_label(COLORS[f.index()], format!("{f} {:2}", state.raw.raw_bends[f.index()]));
                        ui.add(egui::ProgressBar::new(state.sample.bend(f)).desired_width(90.0));
                    });
                }
            });
            let s = &state.sample;
            match s.wrist {
                Some(w) => {
                    let mut text = format!(
                        "wrist x {:+.3} y {:+.3} z {:+.3} m",
                        w.position[0], w.position[1], w.position[2]
                    );
                    if let Some(o) = w.orientation {
                        text.push_str(&format!("   yaw {:+.1}  pitch {:+.1}  roll {:+.1} deg", o.yaw, o.pitch, o.roll));
                    }
                    ui.label(text);
                }
                None => {
                    ui.label("wrist not tracked");
                }
            }
            if let Some([x, y]) = s.joystick {
                ui.label(format!("joystick x {x:+.2} y {y:+.2}"));
            }
            ui.label(format!(
                "buttons: A {} B {} C {} D {}{}",
                u8::from(s.buttons.pressed(Buttons::A)),
                u8::from(s.buttons.pressed(Buttons::B)),
                u8::from(s.buttons.pressed(Buttons::C)),
                u8::from(s.buttons.pressed(Buttons::D)),
                // A serial glove's gestures and menu buttons, above the P5's four.
                if s.buttons.0 >> 4 == 0 {
                    String::new()
                } else {
                    format!("  more {:04b}", s.buttons.0 >> 4)
                }
            ));
            let trace = history.traces.get(&entity);
            plot(ui, trace, trace.and_then(|t| t.back()).map_or(now, |b| b.0));
        }
    });
    Ok(())
}

fn plot(ui: &mut egui::Ui, trace: Option<&VecDeque<(f64, [f32; FINGER_COUNT])>>, now: f64) {
    let size = egui::vec2(ui.available_width().min(900.0), 160.0);
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(24));
    for k in 1..4 {
        let y = rect.top() + rect.height() * k as f32 / 4.0;
        painter.line_segment(
            [egui::pos2(rect.left(), y), egui::pos2(rect.right(), y)],
            egui::Stroke::new(1.0, egui::Color32::from_gray(50)),
        );
    }
    let Some(trace) = trace else { return };
    let to_screen = |t: f64, v: f32| {
        let x = rect.right() - ((now - t) / HISTORY_SECONDS) as f32 * rect.width();
        let y = rect.bottom() - v.clamp(0.0, 1.0) * rect.height();
        egui::pos2(x, y)
    };
    for f in Finger::ALL {
        let points: Vec<egui::Pos2> = trace
            .iter()
            .map(|(t, b)| to_screen(*t, b[f.index()]))
            .collect();
        if points.len() >= 2 {
            painter.add(egui::Shape::line(
                points,
                egui::Stroke::new(1.5, COLORS[f.index()]),
            ));
        }
    }
}

/// A ready-to-run monitor app: a 1280x720 window, the given glove source, and optionally a screenshot.
///
/// # Errors
/// For a source the monitor cannot show (the bot, which needs a character's clip).
pub fn monitor_app(
    source: &glove_device::GloveSourceSpec,
    screenshot: Option<crate::screenshot::ScreenshotRequest>,
) -> Result<App, String> {
    let gloves = crate::source_args::glove_plugin(source)?;
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(crate::window_plugin("glove-puppetry: glove monitor")))
        .add_plugins(gloves)
        .add_plugins(GloveMonitorPlugin);
    if let Some(request) = screenshot {
        app.add_plugins(crate::screenshot::ScreenshotPlugin(request));
    }
    Ok(app)
}
