//! The questionnaire's window panel (in [`crate::session::Screen::Questionnaire`]): the SUS's ten statements
//! with five choices each and the raw TLX's six subscales as sliders, answered with the mouse; the keyboard
//! works too (the flow's keys: Up/Down pick an item, Left/Right or 1-5 answer it, Enter confirms). Every
//! answer is saved as it is given ([`crate::session::QuestionnaireRun`]).

use crate::questionnaire::{SUS_ITEMS, TLX_SCALES};
use crate::session::QuestionnaireRun;
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

/// Draw the questionnaire and take the mouse's answers.
pub(crate) fn questionnaire_ui(
    mut contexts: EguiContexts,
    run: Option<ResMut<QuestionnaireRun>>,
    mut shown_cursor: Local<Option<usize>>,
) -> Result {
    let Some(mut run) = run else {
        return Ok(());
    };
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("Questionnaire")
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            let a = &run.answers;
            ui.strong(format!(
                "{}, after the {} condition",
                a.participant, a.condition
            ));
            ui.label(
                "Answers are saved as you give them. Up/Down: item, Left/Right or 1-5: answer.",
            );
            ui.separator();
            ui.label("1 strongly disagree .. 5 strongly agree");
            let cursor = run.cursor;
            // The keys moved the cursor: bring its item into view (the mouse scrolls freely otherwise).
            let follow = *shown_cursor != Some(cursor);
            *shown_cursor = Some(cursor);
            let mut changed: Vec<(usize, i32)> = Vec::new();
            egui::ScrollArea::vertical()
                .max_height(520.0)
                .show(ui, |ui| {
                    for (i, text) in SUS_ITEMS.iter().enumerate() {
                        let mark = if i == cursor { "▶ " } else { "" };
                        let label = ui.label(format!("{mark}{}. {text}", i + 1));
                        if follow && i == cursor {
                            label.scroll_to_me(Some(egui::Align::Center));
                        }
                        ui.horizontal(|ui| {
                            for v in 1..=5u8 {
                                let on = run.answers.sus[i] == Some(v);
                                if ui.radio(on, v.to_string()).clicked() {
                                    changed.push((i, i32::from(v)));
                                }
                            }
                        });
                    }
                    ui.separator();
                    ui.label("Workload: 0 very low .. 100 very high");
                    for (k, (name, question)) in TLX_SCALES.iter().enumerate() {
                        let i = 10 + k;
                        let mark = if i == cursor { "▶ " } else { "" };
                        let label = ui.label(format!("{mark}{name}: {question}"));
                        if follow && i == cursor {
                            label.scroll_to_me(Some(egui::Align::Center));
                        }
                        let mut value = i32::from(run.answers.tlx[k].unwrap_or(50));
                        ui.horizontal(|ui| {
                            let slider =
                                ui.add(egui::Slider::new(&mut value, 0..=100).step_by(5.0));
                            if slider.changed() {
                                changed.push((i, value));
                            }
                            if run.answers.tlx[k].is_none() {
                                ui.label("(not answered)");
                            }
                        });
                    }
                });
            for (i, v) in changed {
                run.answers.set(i, v);
                run.cursor = i;
                run.dirty = true;
            }
            ui.separator();
            let left = (0..crate::questionnaire::ITEMS)
                .filter(|&i| run.answers.get(i).is_none())
                .count();
            if left > 0 {
                ui.label(format!("{left} left to answer"));
            } else if ui.button("Done (Enter)").clicked() {
                run.submit = true;
            }
            if let Some(e) = &run.error {
                ui.colored_label(egui::Color32::RED, e);
            }
        });
    Ok(())
}
