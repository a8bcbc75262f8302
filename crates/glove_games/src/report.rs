//! `glove-games report`: the paper's two tables (time and collisions per participant and condition, with
//! averages), plus standard deviations and each participant's keyboard-minus-glove difference, and a bar
//! chart (SVG).

use crate::evaluation::ResultRow;
use puppetry_core::tools::plot::{Anchor, Svg};
use std::collections::BTreeMap;
use std::fmt::Write;

/// Mean and sample standard deviation (0 for one value).
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Per participant and condition: the mean of a measure over that participant's timed trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// What is measured.
    pub measure: String,
    /// Conditions (columns), in order of first appearance.
    pub conditions: Vec<String>,
    /// Participants (rows), in order of first appearance, with a mean per condition (`None`: no trials).
    pub rows: Vec<(String, Vec<Option<f64>>)>,
}

impl Table {
    /// Build a table of `measure` over the timed trials in `rows`.
    pub fn build(rows: &[ResultRow], measure: &str, value: impl Fn(&ResultRow) -> f64) -> Table {
        let mut conditions: Vec<String> = Vec::new();
        let mut participants: Vec<String> = Vec::new();
        let mut cells: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
        for r in rows.iter().filter(|r| r.trial > 0) {
            if !conditions.contains(&r.condition) {
                conditions.push(r.condition.clone());
            }
            if !participants.contains(&r.participant) {
                participants.push(r.participant.clone());
            }
            cells
                .entry((r.participant.clone(), r.condition.clone()))
                .or_default()
                .push(value(r));
        }
        // Glove first, as in the paper.
        conditions.sort_by_key(|c| (c != "glove", c.clone()));
        let rows = participants
            .into_iter()
            .map(|p| {
                let means = conditions
                    .iter()
                    .map(|c| cells.get(&(p.clone(), c.clone())).map(|v| mean_sd(v).0))
                    .collect();
                (p, means)
            })
            .collect();
        Table {
            measure: measure.into(),
            conditions,
            rows,
        }
    }

    /// Column `c`'s values over participants that have one.
    pub fn column(&self, c: usize) -> Vec<f64> {
        self.rows.iter().filter_map(|(_, v)| v[c]).collect()
    }

    /// The per-participant differences `second - first` (keyboard minus glove).
    pub fn differences(&self) -> Vec<Option<f64>> {
        self.rows
            .iter()
            .map(
                |(_, v)| match (v.first().copied().flatten(), v.get(1).copied().flatten()) {
                    (Some(a), Some(b)) => Some(b - a),
                    _ => None,
                },
            )
            .collect()
    }

    /// The table as text.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}", self.measure);
        let two = self.conditions.len() == 2;
        let mut header = format!("{:<14}", "participant");
        for c in &self.conditions {
            let _ = write!(header, "{c:>12}");
        }
        if two {
            let _ = write!(
                header,
                "{:>20}",
                format!("{} - {}", self.conditions[1], self.conditions[0])
            );
        }
        let _ = writeln!(out, "{header}");
        let cell =
            |v: Option<f64>| v.map_or_else(|| format!("{:>12}", "-"), |v| format!("{v:>12.2}"));
        let diffs = self.differences();
        for ((p, vals), d) in self.rows.iter().zip(&diffs) {
            let mut line = format!("{p:<14}");
            for v in vals {
                line.push_str(&cell(*v));
            }
            if two {
                line.push_str(&d.map_or_else(|| format!("{:>20}", "-"), |d| format!("{d:>+20.2}")));
            }
            let _ = writeln!(out, "{line}");
        }
        let d: Vec<f64> = diffs.iter().flatten().copied().collect();
        for (name, pick) in [("average", 0usize), ("std. dev.", 1)] {
            let mut line = format!("{name:<14}");
            for c in 0..self.conditions.len() {
                let (m, s) = mean_sd(&self.column(c));
                line.push_str(&cell(Some(if pick == 0 { m } else { s })).replace("NaN", "-"));
            }
            if two {
                let (m, s) = mean_sd(&d);
                let v = if pick == 0 { m } else { s };
                if v.is_finite() {
                    line.push_str(&if pick == 0 {
                        format!("{v:>+20.2}")
                    } else {
                        format!("{v:>20.2}")
                    });
                }
            }
            let _ = writeln!(out, "{line}");
        }
        out
    }
}

/// The two tables of the paper.
pub fn tables(rows: &[ResultRow]) -> (Table, Table) {
    (
        Table::build(rows, "Table 1: time to goal (s), mean over trials", |r| {
            r.time_s
        }),
        Table::build(rows, "Table 2: collisions, mean over trials", |r| {
            f64::from(r.collisions)
        }),
    )
}

/// A number for a table: `-` when it is not finite (a report never prints `NaN`).
fn shown(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "-".into()
    }
}

/// A p value to three decimals, `<0.001` below that.
fn p_value(p: f64) -> String {
    if p.is_finite() && p < 0.001 {
        "<0.001".into()
    } else {
        shown(p, 3)
    }
}

/// Table 3: the paired comparison of each measure (the second condition minus the first, per participant's
/// mean): mean difference and 95% confidence interval, paired t-test, Wilcoxon signed-rank test, Cohen's d_z.
/// Empty unless there are two conditions.
pub fn comparison(tables: &[&Table]) -> String {
    let Some(first) = tables.first().filter(|t| t.conditions.len() == 2) else {
        return String::new();
    };
    let mut out = format!(
        "Table 3: paired comparison, {} - {}, per participant's mean\n",
        first.conditions[1], first.conditions[0]
    );
    let _ = writeln!(
        out,
        "{:<18}{:>4}{:>10}{:>22}{:>14}{:>9}{:>8}{:>10}{:>8}",
        "measure", "n", "mean", "95% CI", "t (df)", "p", "W+", "p (W)", "d_z"
    );
    for table in tables {
        let d: Vec<f64> = table.differences().into_iter().flatten().collect();
        let name = table
            .measure
            .split(':')
            .nth(1)
            .and_then(|m| m.trim().split(',').next())
            .unwrap_or(&table.measure)
            .trim()
            .to_owned();
        let Some(p) = crate::stats::paired(&d) else {
            let _ = writeln!(
                out,
                "{name:<12}{:>4}  (fewer than two participants with both)",
                d.len()
            );
            continue;
        };
        let _ = writeln!(
            out,
            "{name:<18}{:>4}{:>10}{:>22}{:>14}{:>9}{:>8}{:>10}{:>8}",
            p.n,
            shown(p.mean, 2),
            format!("{} .. {}", shown(p.ci95.0, 2), shown(p.ci95.1, 2)),
            format!("{} ({})", shown(p.t, 2), p.n - 1),
            p_value(p.p_t),
            shown(p.w_plus, 1),
            p_value(p.p_w),
            shown(p.dz, 2)
        );
    }
    out
}

/// Table 4: learning over trials: per condition and trial number, the mean time and collisions over the
/// participants who played that trial. Empty when no condition has more than one trial.
pub fn learning(rows: &[ResultRow]) -> String {
    let timed: Vec<&ResultRow> = rows.iter().filter(|r| r.trial > 0).collect();
    let last = timed.iter().map(|r| r.trial).max().unwrap_or(0);
    if last < 2 {
        return String::new();
    }
    let mut conditions: Vec<&str> = Vec::new();
    for r in &timed {
        if !conditions.contains(&r.condition.as_str()) {
            conditions.push(&r.condition);
        }
    }
    conditions.sort_by_key(|c| (*c != "glove", c.to_string()));
    let mut out = String::from("Table 4: learning over trials, mean over participants\n");
    let _ = write!(out, "{:<10}", "trial");
    for c in &conditions {
        let _ = write!(
            out,
            "{:>16}{:>16}",
            format!("{c} time"),
            format!("{c} coll.")
        );
    }
    out.push('\n');
    for trial in 1..=last {
        let _ = write!(out, "{trial:<10}");
        for c in &conditions {
            let these: Vec<&&ResultRow> = timed
                .iter()
                .filter(|r| r.trial == trial && r.condition == *c)
                .collect();
            if these.is_empty() {
                let _ = write!(out, "{:>16}{:>16}", "-", "-");
                continue;
            }
            let n = these.len() as f64;
            let time = these.iter().map(|r| r.time_s).sum::<f64>() / n;
            let coll = these.iter().map(|r| f64::from(r.collisions)).sum::<f64>() / n;
            let _ = write!(out, "{:>16}{:>16}", shown(time, 2), shown(coll, 2));
        }
        out.push('\n');
    }
    out
}

/// Tables 5 and 6: per participant and condition, the SUS score and the raw TLX (`None` without answers).
pub fn questionnaire_tables(answers: &[crate::questionnaire::Answers]) -> Option<(Table, Table)> {
    if answers.is_empty() {
        return None;
    }
    let mut conditions: Vec<String> = Vec::new();
    let mut participants: Vec<String> = Vec::new();
    for a in answers {
        if !conditions.contains(&a.condition) {
            conditions.push(a.condition.clone());
        }
        if !participants.contains(&a.participant) {
            participants.push(a.participant.clone());
        }
    }
    conditions.sort_by_key(|c| (c != "glove", c.clone()));
    let table = |measure: &str, score: fn(&crate::questionnaire::Answers) -> Option<f64>| Table {
        measure: measure.into(),
        conditions: conditions.clone(),
        rows: participants
            .iter()
            .map(|p| {
                let cells = conditions
                    .iter()
                    .map(|c| {
                        answers
                            .iter()
                            .find(|a| &a.participant == p && &a.condition == c)
                            .and_then(score)
                    })
                    .collect();
                (p.clone(), cells)
            })
            .collect(),
    };
    Some((
        table(
            "Table 5: SUS score (0-100, higher is more usable), per participant",
            crate::questionnaire::Answers::sus_score,
        ),
        table(
            "Table 6: raw NASA-TLX (0-100, higher is more workload), per participant",
            crate::questionnaire::Answers::tlx_raw,
        ),
    ))
}

/// The paper's averages over its four users (Komura & Lam, Tables 1 and 2): (glove, keyboard).
pub const PAPER_TIME_S: (f64, f64) = (27.25, 25.0);
/// The paper's mean collisions: (glove, keyboard).
pub const PAPER_COLLISIONS: (f64, f64) = (7.0, 15.25);

/// How this session's averages compare with the paper's Tables 1 and 2 (keyboard minus glove, and whether the
/// direction is the same); empty unless the conditions are the glove and the keyboard.
pub fn paper_comparison(time: &Table, collisions: &Table) -> String {
    if time.conditions != ["glove", "keyboard"] {
        return String::new();
    }
    let mut out = String::from(
        "Compared with the paper (Komura & Lam, Tables 1 and 2: four novices, after 30 minutes' practice, its own maze)\n",
    );
    let _ = writeln!(
        out,
        "{:<14}{:>16}{:>16}{:>16}{:>16}{:>16}{:>12}",
        "measure",
        "paper glove",
        "paper keyb.",
        "here glove",
        "here keyb.",
        "here k - g",
        "direction"
    );
    for (table, paper, name) in [
        (time, PAPER_TIME_S, "time (s)"),
        (collisions, PAPER_COLLISIONS, "collisions"),
    ] {
        let (g, k) = (mean_sd(&table.column(0)).0, mean_sd(&table.column(1)).0);
        let direction = if !(g.is_finite() && k.is_finite()) {
            "-"
        } else if (k - g).signum() == (paper.1 - paper.0).signum() && k != g {
            "the same"
        } else {
            "not the same"
        };
        let _ = writeln!(
            out,
            "{name:<14}{:>16}{:>16}{:>16}{:>16}{:>16}{direction:>12}",
            shown(paper.0, 2),
            shown(paper.1, 2),
            shown(g, 2),
            shown(k, 2),
            shown(k - g, 2)
        );
    }
    out
}

/// The whole printed report.
pub fn render(rows: &[ResultRow]) -> String {
    render_with(rows, &[])
}

/// The whole printed report, with the questionnaires' tables (5 and 6, and their rows of Table 3) when there
/// are answers.
pub fn render_with(rows: &[ResultRow], answers: &[crate::questionnaire::Answers]) -> String {
    let timed = rows.iter().filter(|r| r.trial > 0).count();
    let unfinished = rows
        .iter()
        .filter(|r| r.trial > 0 && !r.reached_goal)
        .count();
    let (t, c) = tables(rows);
    let mut out = format!("{timed} timed trials");
    if unfinished > 0 {
        let _ = write!(
            out,
            " ({unfinished} did not reach the goal; their time is the time limit)"
        );
    }
    out.push_str("\n\n");
    out.push_str(&t.render());
    out.push('\n');
    out.push_str(&c.render());
    let questionnaires = questionnaire_tables(answers);
    let mut compared = vec![&t, &c];
    if let Some((sus, tlx)) = &questionnaires {
        for q in [sus, tlx] {
            out.push('\n');
            out.push_str(&q.render());
            compared.push(q);
        }
    }
    for more in [
        comparison(&compared),
        learning(rows),
        paper_comparison(&t, &c),
    ] {
        if !more.is_empty() {
            out.push('\n');
            out.push_str(&more);
        }
    }
    out
}

/// A group of bars: its label, a value per condition and an error bar per condition.
type BarGroup = (String, Vec<Option<f64>>, Vec<Option<f64>>);

/// A grouped bar chart of both tables (participants along x, one bar per condition, error bars on the
/// average group), as SVG.
pub fn chart_svg(rows: &[ResultRow]) -> String {
    let (t, c) = tables(rows);
    let (w, h) = (900.0f64, 420.0f64);
    let mut svg = Svg::new(w, h, 12.0);
    let colours = ["#d9731a", "#3377bb", "#55aa55", "#aa4488"];
    for (panel, table) in [&t, &c].iter().enumerate() {
        let x0 = 60.0 + panel as f64 * (w / 2.0);
        let (pw, ph, y0) = (w / 2.0 - 90.0, h - 120.0, 50.0);
        let mut groups: Vec<BarGroup> = table
            .rows
            .iter()
            .map(|(p, v)| (p.clone(), v.clone(), vec![None; v.len()]))
            .collect();
        let avg: Vec<Option<f64>> = (0..table.conditions.len())
            .map(|k| Some(mean_sd(&table.column(k)).0).filter(|v| v.is_finite()))
            .collect();
        let sd: Vec<Option<f64>> = (0..table.conditions.len())
            .map(|k| Some(mean_sd(&table.column(k)).1).filter(|v| v.is_finite()))
            .collect();
        groups.push(("average".into(), avg, sd));
        let max = groups
            .iter()
            .flat_map(|(_, v, s)| {
                v.iter()
                    .zip(s)
                    .map(|(v, s)| v.unwrap_or(0.0) + s.unwrap_or(0.0))
            })
            .fold(0.0f64, f64::max)
            .max(1.0)
            * 1.1;
        let title = table.measure.split(':').next_back().unwrap_or("").trim();
        svg.text(
            (x0 + pw / 2.0, 30.0),
            title,
            Anchor::Middle,
            Some(15.0),
            "black",
        );
        svg.line((x0, y0), (x0, y0 + ph), "black", "");
        svg.line((x0, y0 + ph), (x0 + pw, y0 + ph), "black", "");
        for k in 0..=4 {
            let v = max * f64::from(k) / 4.0;
            let y = y0 + ph - ph * f64::from(k) / 4.0;
            svg.text(
                (x0 - 5.0, y + 4.0),
                &format!("{v:.1}"),
                Anchor::End,
                None,
                "black",
            );
            svg.line((x0, y), (x0 + pw, y), "#ddd", "");
        }
        let gw = pw / groups.len() as f64;
        let nc = table.conditions.len().max(1) as f64;
        let bw = gw * 0.8 / nc;
        for (g, (name, vals, sds)) in groups.iter().enumerate() {
            let gx = x0 + g as f64 * gw + gw * 0.1;
            for (k, v) in vals.iter().enumerate() {
                let Some(v) = v else { continue };
                let bh = ph * v / max;
                let x = gx + k as f64 * bw;
                svg.rect(
                    x,
                    y0 + ph - bh,
                    bw - 2.0,
                    bh,
                    colours[k % colours.len()],
                    None,
                );
                if let Some(s) = sds[k] {
                    let cx = x + bw / 2.0 - 1.0;
                    let (ya, yb) = (
                        y0 + ph - ph * (v + s) / max,
                        y0 + ph - ph * (v - s).max(0.0) / max,
                    );
                    svg.line((cx, ya), (cx, yb), "black", "");
                }
            }
            svg.text(
                (gx + gw * 0.4, y0 + ph + 18.0),
                name,
                Anchor::Middle,
                None,
                "black",
            );
        }
    }
    for (k, name) in t.conditions.iter().enumerate() {
        let x = 60.0 + k as f64 * 130.0;
        svg.rect(x, h - 35.0, 14.0, 14.0, colours[k % colours.len()], None);
        svg.text((x + 20.0, h - 23.0), name, Anchor::Start, None, "black");
    }
    svg.text(
        (320.0, h - 23.0),
        "bars: mean per participant; average: mean over participants, with one standard deviation",
        Anchor::Start,
        Some(11.0),
        "#555",
    );
    svg.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(p: &str, c: &str, trial: u32, time: f64, coll: u32) -> ResultRow {
        ResultRow {
            input: c.into(),
            seed: 0,
            time_s: time,
            collisions: coll,
            frames: 0,
            ..crate::results::example_row(p, c, trial)
        }
    }

    #[test]
    fn tables_average_trials_and_participants() {
        let rows = vec![
            row("A", "keyboard", 1, 30.0, 4),
            row("A", "glove", 1, 40.0, 1),
            row("A", "glove", 2, 20.0, 3),
            row("B", "glove", 1, 50.0, 0),
            row("B", "keyboard", 1, 45.0, 2),
            row("B", "keyboard", 0, 99.0, 9), // practice is not counted
        ];
        let (t, c) = tables(&rows);
        assert_eq!(t.conditions, vec!["glove", "keyboard"]);
        assert_eq!(t.rows[0], ("A".into(), vec![Some(30.0), Some(30.0)]));
        assert_eq!(t.rows[1], ("B".into(), vec![Some(50.0), Some(45.0)]));
        assert_eq!(t.differences(), vec![Some(0.0), Some(-5.0)]);
        let (m, s) = mean_sd(&t.column(0));
        assert_eq!(m, 40.0);
        assert!((s - 200f64.sqrt()).abs() < 1e-12);
        assert_eq!(c.rows[0].1, vec![Some(2.0), Some(4.0)]);
        let text = render(&rows);
        assert!(
            text.contains("Table 1") && text.contains("Table 2"),
            "{text}"
        );
        assert!(text.contains("average") && text.contains("std. dev."));
        assert!(text.contains("keyboard - glove"));
        let svg = chart_svg(&rows);
        assert!(svg.starts_with("<svg") && svg.contains("average") && svg.contains("<rect"));
    }

    #[test]
    fn the_report_compares_the_conditions_per_participant() {
        let rows = vec![
            row("A", "glove", 1, 40.0, 1),
            row("A", "keyboard", 1, 30.0, 4),
            row("B", "glove", 1, 50.0, 0),
            row("B", "keyboard", 1, 45.0, 2),
            row("C", "glove", 1, 35.0, 2),
            row("C", "keyboard", 1, 33.0, 2),
        ];
        let text = render(&rows);
        assert!(
            text.contains("Table 3: paired comparison, keyboard - glove"),
            "{text}"
        );
        // Time: differences -10, -5, -2: mean -5.67.
        let time = text
            .lines()
            .find(|l| l.starts_with("time to goal"))
            .unwrap();
        assert!(time.contains("-5.67") && time.contains("(2)"), "{time}");
        assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
        assert!(
            !text.contains("Table 4"),
            "one trial each: no learning table"
        );
        // Beside the paper: time 41.67 vs 36.00 (keyboard faster, as the paper), collisions 1.00 vs 2.67
        // (fewer with the glove, as the paper).
        let paper: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("Compared with the paper"))
            .collect();
        assert!(
            paper[2].contains("27.25") && paper[2].contains("-5.67"),
            "{}",
            paper[2]
        );
        assert!(
            paper[2].ends_with("the same") && paper[3].ends_with("the same"),
            "{paper:?}"
        );
        let mut reversed = rows.clone();
        reversed[1].time_s = 60.0;
        let text = render(&reversed);
        let line = text.lines().find(|l| l.starts_with("time (s)")).unwrap();
        assert!(line.ends_with("not the same"), "{line}");
        let mut more = rows.clone();
        more.push(row("A", "glove", 2, 30.0, 0));
        more.push(row("B", "glove", 2, 40.0, 1));
        let text = render(&more);
        let second = text
            .lines()
            .skip_while(|l| !l.starts_with("Table 4"))
            .find(|l| l.starts_with('2'))
            .unwrap();
        // Trial 2: glove 35.00 s, 0.50 collisions; no keyboard trial 2.
        assert!(
            second.contains("35.00") && second.contains("0.50") && second.contains('-'),
            "{second}"
        );
        // One participant: no test, said so.
        let text = render(&rows[..2]);
        assert!(text.contains("fewer than two participants"), "{text}");
        assert!(!text.contains("NaN"), "{text}");
    }
}
