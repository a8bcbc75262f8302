//! `glove-games report --html`: one self-contained HTML page with the report's tables, its chart, and a
//! top-down picture of every timed trial whose path was saved ([`crate::trial_picture`]), all inline, so the
//! page can be mailed or archived as one file.

use crate::evaluation::{ResultRow, trials_dir};
use crate::level::Level;
use std::fmt::Write as _;
use std::path::Path;

/// One trial's picture.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialPicture {
    /// The trial's file stem (`P01_glove_1`), also the picture's file name.
    pub stem: String,
    /// The SVG document.
    pub svg: String,
}

/// The level a trial was played on: `chosen` when given, else the bundled level of that name.
fn level_named<'a>(
    name: &str,
    chosen: Option<&'a Level>,
    bundled: &'a [Level],
) -> Option<&'a Level> {
    chosen.or_else(|| bundled.iter().find(|l| l.name == name))
}

/// The pictures of the timed trials in `rows` whose path was saved in the results' trials folder
/// (`RESULTS.trials/STEM.path.csv`, with its `STEM.collisions.csv`), drawn on `level` (or the bundled level
/// of the row's level name). Returns them with a note for each trial that could not be drawn and why.
pub fn trial_pictures(
    results: &Path,
    rows: &[ResultRow],
    level: Option<&Level>,
) -> (Vec<TrialPicture>, Vec<String>) {
    let dir = trials_dir(results);
    let bundled: Vec<Level> = Level::list(&crate::level::assets_dir().join("levels"))
        .into_iter()
        .filter_map(|(_, l)| l.ok())
        .collect();
    let mut pictures = Vec::new();
    let mut notes = Vec::new();
    for r in rows.iter().filter(|r| r.trial > 0) {
        let stem = format!("{}_{}_{}", r.participant, r.condition, r.trial);
        let path_file = dir.join(format!("{stem}.path.csv"));
        if !path_file.exists() {
            notes.push(format!("{stem}: no saved path ({})", path_file.display()));
            continue;
        }
        let path = match crate::trial_files::read_path(&path_file) {
            Ok(p) => p,
            Err(e) => {
                notes.push(e);
                continue;
            }
        };
        // Trials saved before collisions were kept have no collision file: drawn without marks, said so.
        let marks_file = dir.join(format!("{stem}.collisions.csv"));
        let marks = if marks_file.exists() {
            match crate::trial_files::read_collisions(&marks_file) {
                Ok(m) => m,
                Err(e) => {
                    notes.push(e);
                    Vec::new()
                }
            }
        } else {
            notes.push(format!(
                "{stem}: no collision file (saved by an older version): collisions not marked"
            ));
            Vec::new()
        };
        let on = level_named(&r.level, level, &bundled);
        if on.is_none() {
            notes.push(format!(
                "{stem}: level {:?} is not bundled: drawn without its walls (give it with --level)",
                r.level
            ));
        }
        let title = format!(
            "{} · {} · trial {} · {}",
            r.participant, r.condition, r.trial, r.input
        );
        let caption = format!(
            "{}: {:.2} s, {} collision{}{}",
            r.level,
            r.time_s,
            r.collisions,
            if r.collisions == 1 { "" } else { "s" },
            if r.reached_goal {
                ""
            } else {
                ", goal not reached"
            }
        );
        pictures.push(TrialPicture {
            svg: crate::trial_picture::trial_svg(on, &path, &marks, &title, &caption),
            stem,
        });
    }
    (pictures, notes)
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page: `title`, the printed report (`report_text`: its tables), the chart, the notes, then the pictures.
pub fn html_page(
    title: &str,
    report_text: &str,
    chart_svg: &str,
    pictures: &[TrialPicture],
    notes: &[String],
) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em;max-width:1100px}}pre{{background:#f6f6f6;\
         padding:1em;overflow-x:auto}}.trials{{display:flex;flex-wrap:wrap;gap:12px}}\
         .trials figure{{margin:0}}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape(title),
        escape(title)
    );
    let _ = write!(
        out,
        "<h2>Tables</h2>\n<pre>{}</pre>\n<h2>Chart</h2>\n{}\n",
        escape(report_text),
        chart_svg
    );
    if !notes.is_empty() {
        out.push_str("<h2>Notes</h2>\n<ul>\n");
        for n in notes {
            let _ = writeln!(out, "<li>{}</li>", escape(n));
        }
        out.push_str("</ul>\n");
    }
    let _ = writeln!(
        out,
        "<h2>Trials ({} with a saved path)</h2>\n<div class=\"trials\">",
        pictures.len()
    );
    for p in pictures {
        let _ = writeln!(
            out,
            "<figure id=\"{}\">\n{}</figure>",
            escape(&p.stem),
            p.svg
        );
    }
    out.push_str("</div>\n</body>\n</html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_escapes_text_and_holds_every_picture() {
        let pictures = vec![
            TrialPicture {
                stem: "P01_glove_1".into(),
                svg: "<svg>a</svg>\n".into(),
            },
            TrialPicture {
                stem: "P01_keyboard_1".into(),
                svg: "<svg>b</svg>\n".into(),
            },
        ];
        let page = html_page(
            "Maze, \"hard\" <one>",
            "t < 3 & more",
            "<svg>chart</svg>",
            &pictures,
            &["P02_glove_1: no saved path".into()],
        );
        assert!(page.contains("<title>Maze, &quot;hard&quot; &lt;one&gt;</title>"));
        assert!(page.contains("t &lt; 3 &amp; more"));
        assert!(page.contains("<svg>chart</svg>"));
        assert!(page.contains("<svg>a</svg>") && page.contains("<svg>b</svg>"));
        assert!(page.contains("Trials (2 with a saved path)"));
        assert!(page.contains("<li>P02_glove_1: no saved path</li>"));
        assert!(page.ends_with("</html>\n"));
    }
}
