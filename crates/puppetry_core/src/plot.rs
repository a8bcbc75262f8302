//! SVG plots of mapping functions: f_inc and f_dec over the calibrated range (solid), their limited
//! extrapolation (dashed), and the calibration samples (dots).

use crate::calibration::{Calibration, Category, DofCal};
use crate::dofs::DofKind;
use std::fmt::Write as _;

const W: f64 = 480.0;
const H: f64 = 320.0;
const M: f64 = 48.0;

/// One coordinate's mapping functions as an SVG document; `None` for an undriven coordinate.
pub fn mapping_svg(cal: &Calibration, dof: &DofCal) -> Option<String> {
    let (inc, dec) = (dof.inc.as_ref()?, dof.dec.as_ref()?);
    let ch = &cal.channels[dof.channel?];
    let driver = &cal.drivers[ch.driver];
    let scale = if matches!(dof.kind, DofKind::Rotation { .. }) {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let ext = cal.settings.extrapolation;
    let width = inc.hi - inc.lo;
    let (x0, x1) = (inc.lo - 1.3 * ext * width, inc.hi + 1.3 * ext * width);
    let curve = |f: &crate::spline::BSpline1, a: f64, b: f64| -> Vec<(f64, f64)> {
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
    let mut ys: Vec<f64> = parts.iter().flat_map(|p| p.0.iter().map(|q| q.1)).collect();
    ys.extend(
        dof.samples_inc
            .iter()
            .chain(&dof.samples_dec)
            .map(|s| s.1 * scale),
    );
    let y_range = (
        ys.iter().cloned().fold(f64::MAX, f64::min),
        ys.iter().cloned().fold(f64::MIN, f64::max),
    );
    let c = Canvas::new(W, H, (x0, x1), y_range);
    let title = format!(
        "{} ({}) from {}{}",
        dof.kind.name(&cal.skeleton),
        match dof.category {
            Category::Full => "full cycle",
            Category::Half => "half cycle",
            Category::Exceptional => "exceptional",
        },
        driver.signal.describe(),
        if ch.delay > 0.0 {
            format!(", phase shift {:.2} s", ch.delay)
        } else {
            String::new()
        }
    );
    let mut s = c.open(&title);
    for x in [inc.lo, inc.hi] {
        let _ = writeln!(
            s,
            r##"<line x1="{0}" x2="{0}" y1="{1}" y2="{2}" stroke="#bbb" stroke-dasharray="2 2"/>"##,
            c.sx(x),
            c.sy(c.y.1),
            c.sy(c.y.0)
        );
    }
    for (px, py, colour) in dof
        .samples_inc
        .iter()
        .map(|p| (p.0, p.1, "#d62728"))
        .chain(dof.samples_dec.iter().map(|p| (p.0, p.1, "#1f77b4")))
    {
        let _ = writeln!(
            s,
            r#"<circle cx="{:.1}" cy="{:.1}" r="1.6" fill="{colour}" fill-opacity="0.45"/>"#,
            c.sx(px),
            c.sy(py * scale)
        );
    }
    for (pts, colour, dash) in &parts {
        c.line(&mut s, pts, colour, 2.0, dash);
    }
    let _ = writeln!(
        s,
        r##"<text x="{M}" y="36" fill="#d62728">f_inc (finger bending)</text><text x="{}" y="36" fill="#1f77b4">f_dec (finger extending)</text>"##,
        M + 160.0
    );
    let unit = if scale > 1.0 { "deg" } else { "units" };
    let x_label = format!(
        "{} ({:.2} .. {:.2}, dashed: extrapolation)",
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
        let _ = writeln!(
            s,
            r#"<text x="{}" y="36" fill="{}">{}</text>"#,
            M + 190.0 * i as f64,
            line.colour,
            xml(line.label)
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
    fn open(&self, title: &str) -> String {
        let (w, h) = (self.w, self.h);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#888"/>"##,
            self.sx(self.x.0),
            self.sy(self.y.1),
            self.sx(self.x.1) - self.sx(self.x.0),
            self.sy(self.y.0) - self.sy(self.y.1)
        );
        let _ = writeln!(
            s,
            r#"<text x="{M}" y="20" font-size="13">{}</text>"#,
            xml(title)
        );
        s
    }

    /// A polyline through data points.
    fn line(&self, s: &mut String, points: &[(f64, f64)], colour: &str, width: f64, dash: &str) {
        let d: Vec<String> = points
            .iter()
            .map(|(x, y)| format!("{:.1},{:.1}", self.sx(*x), self.sy(*y)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#,
            d.join(" ")
        );
    }

    /// The axis labels and the y range's ends, and the document's end.
    fn close(&self, mut s: String, x_label: &str, y_label: &str) -> String {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (self.sx(self.x.0) + self.sx(self.x.1)) / 2.0,
            self.h - 12.0,
            xml(x_label)
        );
        let mid = (self.sy(self.y.0) + self.sy(self.y.1)) / 2.0;
        let _ = writeln!(
            s,
            r#"<text x="12" y="{mid}" transform="rotate(-90 12 {mid})" text-anchor="middle">{}</text>"#,
            xml(y_label)
        );
        for v in [self.y.0, self.y.1] {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{:.1}" text-anchor="end">{:.1}</text>"#,
                M - 4.0,
                self.sy(v) + 4.0,
                v
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
