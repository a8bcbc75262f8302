//! A top-down picture of one trial (SVG): the level's walls, boxes, start and goal, the character's path
//! (its colour goes from blue at the start to orange at the end, so a route that doubles back shows which
//! way it went), and each collision marked where it began, numbered in order. For `glove-games report`.

use crate::game::{CollisionMark, PathPoint};
use crate::level::Level;
use puppetry_core::tools::plot::{Anchor, Svg};

/// The picture's width and height in pixels (the plan fills the square below the title).
const SIDE: f64 = 460.0;
const TITLE: f64 = 44.0;
const FOOT: f64 = 36.0;
const MARGIN: f64 = 14.0;

/// Page coordinates of ground points: x to the right, z up.
struct Plan {
    min: (f32, f32),
    scale: f64,
}

impl Plan {
    fn new(level: Option<&Level>, path: &[PathPoint], marks: &[CollisionMark]) -> Plan {
        let (mut lo, mut hi) = match level {
            Some(l) => ((-l.ground.0, -l.ground.1), (l.ground.0, l.ground.1)),
            None => ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN)),
        };
        let points = path
            .iter()
            .map(|p| (p.x, p.z))
            .chain(marks.iter().map(|m| (m.x, m.z)));
        for (x, z) in points {
            lo = (lo.0.min(x), lo.1.min(z));
            hi = (hi.0.max(x), hi.1.max(z));
        }
        if lo.0 > hi.0 {
            (lo, hi) = ((-1.0, -1.0), (1.0, 1.0));
        }
        let span = f64::from((hi.0 - lo.0).max(hi.1 - lo.1)).max(1.0);
        Plan {
            min: lo,
            scale: (SIDE - 2.0 * MARGIN) / span,
        }
    }

    fn at(&self, x: f32, z: f32) -> (f64, f64) {
        (
            MARGIN + f64::from(x - self.min.0) * self.scale,
            TITLE + SIDE - MARGIN - f64::from(z - self.min.1) * self.scale,
        )
    }

    fn metres(&self, m: f32) -> f64 {
        f64::from(m) * self.scale
    }
}

/// The colour of the path at `fraction` (0 at the start, 1 at the end): blue to orange.
fn path_colour(fraction: f64) -> String {
    let f = fraction.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(51.0, 217.0),
        mix(119.0, 115.0),
        mix(187.0, 26.0)
    )
}

/// The picture of a trial: `level` (when known; without it only the path and the collisions are drawn),
/// the character's `path` and its collision `marks`, under `title` with `caption` below.
pub fn trial_svg(
    level: Option<&Level>,
    path: &[PathPoint],
    marks: &[CollisionMark],
    title: &str,
    caption: &str,
) -> String {
    let plan = Plan::new(level, path, marks);
    let mut svg = Svg::new(SIDE, TITLE + SIDE + FOOT, 12.0);
    svg.text(
        (SIDE / 2.0, 26.0),
        title,
        Anchor::Middle,
        Some(15.0),
        "black",
    );
    if let Some(level) = level {
        draw_level(&mut svg, &plan, level);
    }
    // The path, in pieces whose colour follows the time.
    let pieces = 24usize;
    let step = path.len().div_ceil(pieces).max(1);
    for (k, chunk_start) in (0..path.len()).step_by(step).enumerate() {
        let end = (chunk_start + step + 1).min(path.len());
        let points: Vec<(f64, f64)> = path[chunk_start..end]
            .iter()
            .map(|p| plan.at(p.x, p.z))
            .collect();
        if points.len() > 1 {
            let colour = path_colour(k as f64 / (pieces - 1) as f64);
            svg.polyline(&points, &colour, 2.5, "");
        }
    }
    if let (Some(first), Some(last)) = (path.first(), path.last()) {
        svg.circle(plan.at(first.x, first.z), 5.0, "#3377bb", 1.0);
        svg.circle(plan.at(last.x, last.z), 5.0, "#d9731a", 1.0);
    }
    for (i, m) in marks.iter().enumerate() {
        let at = plan.at(m.x, m.z);
        svg.circle(at, 8.0, "#cc2222", 0.85);
        svg.text(
            (at.0, at.1 + 4.0),
            &(i + 1).to_string(),
            Anchor::Middle,
            Some(10.0),
            "white",
        );
    }
    svg.text(
        (MARGIN, TITLE + SIDE + 16.0),
        caption,
        Anchor::Start,
        Some(11.0),
        "#333",
    );
    svg.text(
        (MARGIN, TITLE + SIDE + 30.0),
        "path: blue at the start to orange at the end; red: a collision, numbered in order",
        Anchor::Start,
        Some(10.0),
        "#666",
    );
    svg.finish()
}

fn draw_level(svg: &mut Svg, plan: &Plan, level: &Level) {
    let (lo, hi) = (
        plan.at(-level.ground.0, level.ground.1),
        plan.at(level.ground.0, -level.ground.1),
    );
    svg.rect(
        lo.0,
        lo.1,
        hi.0 - lo.0,
        hi.1 - lo.1,
        "#f3f1ea",
        Some("#ccc"),
    );
    if let Some(goal) = level.goal {
        svg.circle(
            plan.at(goal.position.0, goal.position.1),
            plan.metres(goal.radius),
            "#55aa55",
            0.3,
        );
    }
    if let Some(zone) = level.fire_zone {
        svg.circle(
            plan.at(zone.position.0, zone.position.1),
            plan.metres(zone.radius),
            "#aa4488",
            0.2,
        );
    }
    if let Some(target) = level.target {
        svg.circle(
            plan.at(target.position.0, target.position.1),
            plan.metres(target.radius),
            "#aa4488",
            0.8,
        );
    }
    for wall in &level.walls {
        svg.polyline(
            &[
                plan.at(wall.from.0, wall.from.1),
                plan.at(wall.to.0, wall.to.1),
            ],
            "#555",
            plan.metres(wall.thickness).max(1.0),
            "",
        );
    }
    for b in &level.boxes {
        let corner = plan.at(b.center.0 - b.size.0 / 2.0, b.center.1 + b.size.1 / 2.0);
        svg.rect(
            corner.0,
            corner.1,
            plan.metres(b.size.0),
            plan.metres(b.size.1),
            "#8a6d3b",
            None,
        );
    }
    for bar in &level.bars {
        let at = plan.at(bar.position.0, bar.position.1);
        let half = plan.metres(bar.width / 2.0);
        svg.polyline(
            &[(at.0 - half, at.1), (at.0 + half, at.1)],
            "#777",
            4.0,
            "3 2",
        );
    }
    for b in &level.bouncers {
        let at = plan.at(b.position.0, b.position.1);
        let s = plan.metres(b.size);
        svg.rect(at.0 - s / 2.0, at.1 - s / 2.0, s, s, "#999", None);
    }
    let start = plan.at(level.start.position.0, level.start.position.1);
    svg.text(
        (start.0, start.1 + 18.0),
        "start",
        Anchor::Middle,
        Some(10.0),
        "#333",
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(time: f32, x: f32, z: f32) -> PathPoint {
        PathPoint {
            time,
            x,
            lift: 0.0,
            z,
            heading: 0.0,
            speed: 1.0,
        }
    }

    #[test]
    fn the_picture_holds_the_level_the_path_and_each_collision() {
        let level = Level::load(crate::level::assets_dir().join("levels/maze.ron")).unwrap();
        let path: Vec<PathPoint> = (0..100)
            .map(|i| point(i as f32 * 0.1, -6.25, -6.25 + i as f32 * 0.12))
            .collect();
        let marks = vec![
            CollisionMark {
                time: 2.0,
                x: -6.25,
                z: -4.0,
                obstacle: "wall".into(),
            },
            CollisionMark {
                time: 5.0,
                x: -6.25,
                z: 5.0,
                obstacle: "box".into(),
            },
        ];
        let svg = trial_svg(
            Some(&level),
            &path,
            &marks,
            "P01 <glove> 1",
            "41.2 s, 2 collisions",
        );
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        // Escaped title; one wall line per wall (and path pieces), one box rectangle per box.
        assert!(svg.contains("P01 &lt;glove&gt; 1"));
        assert_eq!(svg.matches(r##"stroke="#555""##).count(), level.walls.len());
        assert_eq!(
            svg.matches(r##"fill="#8a6d3b""##).count(),
            level.boxes.len()
        );
        assert_eq!(svg.matches(r##"fill="#cc2222""##).count(), 2);
        assert!(svg.contains(">1</text>") && svg.contains(">2</text>"));
        assert!(!svg.contains("NaN"));
        // The start at the bottom left: x small, y large (z up).
        let plan = Plan::new(Some(&level), &path, &marks);
        let (x, y) = plan.at(-6.25, -6.25);
        assert!(x < SIDE * 0.2 && y > TITLE + SIDE * 0.8, "{x} {y}");
    }

    #[test]
    fn a_trial_without_its_level_or_path_still_draws() {
        let svg = trial_svg(None, &[], &[], "empty", "");
        assert!(svg.contains("empty") && !svg.contains("NaN"));
        let svg = trial_svg(None, &[point(0.0, 3.0, 3.0)], &[], "one point", "");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }
}
