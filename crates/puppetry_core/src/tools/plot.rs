//! The project's one SVG writer ([`Svg`]), and the plots made with it: mapping functions (f_inc and f_dec over
//! the calibrated range, solid; their limited extrapolation, dashed; the calibration samples, dots) and lines
//! over time. The games' evaluation chart is drawn with [`Svg`] too.

use crate::calibration::{Calibration, Category, CoordinateMapping, Mapping};
use crate::coordinates::Coordinate;
use std::fmt::Write as _;

/// How text is anchored at its position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the position.
    Start,
    /// The text is centred on the position.
    Middle,
    /// The text ends at the position.
    End,
}

/// An SVG document being written: a white page, then shapes and text in page coordinates (pixels, y down).
/// Text is escaped; numbers are written with one decimal.
#[derive(Clone, Debug)]
pub struct Svg {
    body: String,
}

impl Svg {
    /// A `width` x `height` page, white, in a sans-serif font of `font_size` pixels.
    pub fn new(width: f64, height: f64, font_size: f64) -> Svg {
        let mut body = String::new();
        let _ = writeln!(
            body,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="{font_size}">"#
        );
        let _ = writeln!(
            body,
            r#"<rect width="{width}" height="{height}" fill="white"/>"#
        );
        Svg { body }
    }

    /// A rectangle; `fill` "none" for an outline (then `stroke` is used).
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str, stroke: Option<&str>) {
        let stroke = stroke.map_or(String::new(), |c| format!(r#" stroke="{c}""#));
        let _ = writeln!(
            self.body,
            r#"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{fill}"{stroke}/>"#
        );
    }

    /// A straight line; `dash` "" for solid, else an SVG dash pattern ("4 3").
    pub fn line(&mut self, from: (f64, f64), to: (f64, f64), stroke: &str, dash: &str) {
        let dash = if dash.is_empty() {
            String::new()
        } else {
            format!(r#" stroke-dasharray="{dash}""#)
        };
        let _ = writeln!(
            self.body,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{stroke}"{dash}/>"#,
            from.0, from.1, to.0, to.1
        );
    }

    /// A polyline through page points.
    pub fn polyline(&mut self, points: &[(f64, f64)], stroke: &str, width: f64, dash: &str) {
        let d: Vec<String> = points
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        let _ = writeln!(
            self.body,
            r#"<polyline points="{}" fill="none" stroke="{stroke}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#,
            d.join(" ")
        );
    }

    /// A dot.
    pub fn circle(&mut self, centre: (f64, f64), r: f64, fill: &str, opacity: f64) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{r}" fill="{fill}" fill-opacity="{opacity}"/>"#,
            centre.0, centre.1
        );
    }

    /// Text at a page position (escaped), in the document's font size unless `size` is given.
    pub fn text(
        &mut self,
        at: (f64, f64),
        text: &str,
        anchor: Anchor,
        size: Option<f64>,
        fill: &str,
    ) {
        self.text_rotated(at, text, anchor, size, fill, 0.0);
    }

    /// [`Self::text`], rotated by `degrees` about its position (-90 for a y-axis label).
    pub fn text_rotated(
        &mut self,
        at: (f64, f64),
        text: &str,
        anchor: Anchor,
        size: Option<f64>,
        fill: &str,
        degrees: f64,
    ) {
        let anchor = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let size = size.map_or(String::new(), |s| format!(r#" font-size="{s}""#));
        let rotate = if degrees == 0.0 {
            String::new()
        } else {
            format!(r#" transform="rotate({degrees} {:.1} {:.1})""#, at.0, at.1)
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="{anchor}" fill="{fill}"{size}{rotate}>{}</text>"#,
            at.0,
            at.1,
            xml(text)
        );
    }

    /// The finished document.
    pub fn finish(mut self) -> String {
        self.body.push_str("</svg>\n");
        self.body
    }
}

const W: f64 = 480.0;
const H: f64 = 320.0;
const M: f64 = 48.0;

/// One coordinate's mapping functions as an SVG document; `None` for an undriven coordinate. The paper's f_inc
/// and f_dec and, where the phase mapping has its tables, what it gives a steady finger against the bend;
/// the mapping the controller uses is drawn solid, the other thin and dashed.
pub fn mapping_svg(cal: &Calibration, mapping: &CoordinateMapping) -> Option<String> {
    let (inc, dec) = (mapping.inc.as_ref()?, mapping.dec.as_ref()?);
    let ch = &cal.delayed_drivers[mapping.delayed_driver?];
    let driver = &cal.drivers[ch.driver];
    let scale = if matches!(mapping.kind, Coordinate::Rotation { .. }) {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let ext = cal.settings.extrapolation;
    let width = inc.hi - inc.lo;
    let (x0, x1) = (inc.lo - 1.3 * ext * width, inc.hi + 1.3 * ext * width);
    let curve = |f: &crate::spline::CubicBSpline, a: f64, b: f64| -> Vec<(f64, f64)> {
        (0..=80)
            .map(|i| {
                let x = a + (b - a) * f64::from(i) / 80.0;
                (x, f.eval_extrapolated(x, ext) * scale)
            })
            .collect()
    };
    let parts = [
        (curve(inc, inc.lo, inc.hi), "#d62728", ""),
        (curve(dec, dec.lo, dec.hi), "#1f77b4", ""),
        (curve(inc, x0, inc.lo), "#d62728", "4 3"),
        (curve(inc, inc.hi, x1), "#d62728", "4 3"),
        (curve(dec, x0, dec.lo), "#1f77b4", "4 3"),
        (curve(dec, dec.hi, x1), "#1f77b4", "4 3"),
    ];
    // The phase mapping, drawn against the bend for a steady finger (where the controller uses it, solid).
    let index = cal
        .coordinates
        .iter()
        .position(|d| std::ptr::eq(d, mapping))
        .or_else(|| cal.coordinates.iter().position(|d| d.kind == mapping.kind));
    let by_phase = index
        .and_then(|k| crate::controller::phase_mapping_by_bend(cal, k))
        .map(|[r, f]| {
            let scaled = |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
                v.into_iter().map(|(x, y)| (x, y * scale)).collect()
            };
            [scaled(r), scaled(f)]
        });
    let mut ys: Vec<f64> = parts.iter().flat_map(|p| p.0.iter().map(|q| q.1)).collect();
    if let Some(curves) = &by_phase {
        ys.extend(curves.iter().flatten().map(|p| p.1));
    }
    ys.extend(
        mapping
            .samples_inc
            .iter()
            .chain(&mapping.samples_dec)
            .map(|s| s.1 * scale),
    );
    let y_range = (
        ys.iter().cloned().fold(f64::MAX, f64::min),
        ys.iter().cloned().fold(f64::MIN, f64::max),
    );
    let c = Canvas::new(W, H, (x0, x1), y_range);
    let title = format!(
        "{} ({}) from {}{}{}",
        mapping.kind.name(&cal.skeleton),
        match mapping.category {
            Category::Full => "full cycle",
            Category::Half => "half cycle",
            Category::Exceptional => "exceptional",
        },
        driver.signal.describe(),
        if ch.delay > 0.0 {
            format!(", phase shift {:.2} s", ch.delay)
        } else {
            String::new()
        },
        if mapping.mapping == Mapping::Phase {
            ", by phase"
        } else {
            ""
        }
    );
    let mut s = c.open(&title);
    for x in [inc.lo, inc.hi] {
        s.line(
            (c.sx(x), c.sy(c.y.1)),
            (c.sx(x), c.sy(c.y.0)),
            "#bbb",
            "2 2",
        );
    }
    for (px, py, colour) in mapping
        .samples_inc
        .iter()
        .map(|p| (p.0, p.1, "#d62728"))
        .chain(mapping.samples_dec.iter().map(|p| (p.0, p.1, "#1f77b4")))
    {
        s.circle((c.sx(px), c.sy(py * scale)), 1.6, colour, 0.45);
    }
    // The mapping the controller does not use is drawn thin and dashed.
    let phase = mapping.mapping == Mapping::Phase && by_phase.is_some();
    for (pts, colour, dash) in &parts {
        let (width, dash) = if phase { (1.0, "2 3") } else { (2.0, *dash) };
        c.line(&mut s, pts, colour, width, dash);
    }
    if let Some([rising, falling]) = &by_phase {
        let (width, dash) = if phase { (2.0, "") } else { (1.0, "2 3") };
        c.line(&mut s, rising, "#2ca02c", width, dash);
        c.line(&mut s, falling, "#9467bd", width, dash);
        s.text(
            (M + 330.0, 36.0),
            "by phase",
            Anchor::Start,
            None,
            "#2ca02c",
        );
    }
    s.text(
        (M, 36.0),
        "f_inc (finger bending)",
        Anchor::Start,
        None,
        "#d62728",
    );
    s.text(
        (M + 160.0, 36.0),
        "f_dec (finger extending)",
        Anchor::Start,
        None,
        "#1f77b4",
    );
    let unit = if scale > 1.0 { "deg" } else { "units" };
    // The held-out errors are saved in degrees (clip units for a translation) already.
    let held_out = mapping.held_out.map_or(String::new(), |(b, p)| {
        format!("; held out: per bend {b:.1}, by phase {p:.1} {unit}")
    });
    let x_label = format!(
        "{} ({:.2} .. {:.2}){held_out}",
        driver.signal.describe(),
        x0,
        x1
    );
    Some(c.close(s, &x_label, unit))
}

/// One line of a [`time_series_svg`].
pub struct Series<'a> {
    /// Legend.
    pub label: &'a str,
    /// Stroke colour.
    pub colour: &'a str,
    /// Dash pattern ("" for solid).
    pub dash: &'a str,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// Lines over time as an SVG document (the eval command's clip and generated angles).
pub fn time_series_svg(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let all = || series.iter().flat_map(|s| s.points.iter());
    let x = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let y = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let x = if x.1 > x.0 { x } else { (0.0, 1.0) };
    let c = Canvas::new(2.0 * W, H, x, y);
    let mut s = c.open(title);
    for (i, line) in series.iter().enumerate() {
        c.line(&mut s, &line.points, line.colour, 1.5, line.dash);
        s.text(
            (M + 190.0 * i as f64, 36.0),
            line.label,
            Anchor::Start,
            None,
            line.colour,
        );
    }
    let x_label = format!("{x_label} ({:.1} .. {:.1})", c.x.0, c.x.1);
    c.close(s, &x_label, y_label)
}

/// A plot's frame: the document size, the data ranges, and the mapping of data to the page.
struct Canvas {
    w: f64,
    h: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl Canvas {
    /// A canvas over `x` and `y` (the y range padded by 6%, a flat one widened to +-1).
    fn new(w: f64, h: f64, x: (f64, f64), y: (f64, f64)) -> Canvas {
        let (mut y0, mut y1) = y;
        if y1 - y0 <= 1e-9 || !(y1 - y0).is_finite() {
            (y0, y1) = if y0.is_finite() {
                (y0 - 1.0, y0 + 1.0)
            } else {
                (-1.0, 1.0)
            };
        }
        let pad = 0.06 * (y1 - y0);
        let x = if x.1 > x.0 { x } else { (x.0, x.0 + 1.0) };
        Canvas {
            w,
            h,
            x,
            y: (y0 - pad, y1 + pad),
        }
    }

    fn sx(&self, x: f64) -> f64 {
        M + (x - self.x.0) / (self.x.1 - self.x.0) * (self.w - 1.5 * M)
    }

    fn sy(&self, y: f64) -> f64 {
        self.h - M - (y - self.y.0) / (self.y.1 - self.y.0) * (self.h - 1.8 * M)
    }

    /// The document's start: white page, plot frame, title.
    fn open(&self, title: &str) -> Svg {
        let mut s = Svg::new(self.w, self.h, 11.0);
        s.rect(
            self.sx(self.x.0),
            self.sy(self.y.1),
            self.sx(self.x.1) - self.sx(self.x.0),
            self.sy(self.y.0) - self.sy(self.y.1),
            "none",
            Some("#888"),
        );
        s.text((M, 20.0), title, Anchor::Start, Some(13.0), "black");
        s
    }

    /// A polyline through data points.
    fn line(&self, s: &mut Svg, points: &[(f64, f64)], colour: &str, width: f64, dash: &str) {
        let page: Vec<(f64, f64)> = points
            .iter()
            .map(|(x, y)| (self.sx(*x), self.sy(*y)))
            .collect();
        s.polyline(&page, colour, width, dash);
    }

    /// The axis labels and the y range's ends, and the document's end.
    fn close(&self, mut s: Svg, x_label: &str, y_label: &str) -> String {
        let centre = (self.sx(self.x.0) + self.sx(self.x.1)) / 2.0;
        s.text(
            (centre, self.h - 12.0),
            x_label,
            Anchor::Middle,
            None,
            "black",
        );
        let mid = (self.sy(self.y.0) + self.sy(self.y.1)) / 2.0;
        s.text_rotated((12.0, mid), y_label, Anchor::Middle, None, "black", -90.0);
        for v in [self.y.0, self.y.1] {
            s.text(
                (M - 4.0, self.sy(v) + 4.0),
                &format!("{v:.1}"),
                Anchor::End,
                None,
                "black",
            );
        }
        s.finish()
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
