//! The level's obstacles as seen from above, for what a simulated participant sees: how far it is to the
//! nearest wall or box along a direction, and how wide the way is. Walls and boxes only (what stands for the
//! whole trial); computed from the level file, so it needs no physics and gives the same answer every run.

use crate::level::Level;
use bevy::math::Vec2;

/// An obstacle's footprint: a rectangle with its centre, its unit axis along its length, and half its length
/// and width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Centre.
    pub centre: Vec2,
    /// Unit vector along the length.
    pub axis: Vec2,
    /// Half the length (along `axis`) and half the width.
    pub half: Vec2,
}

impl Footprint {
    /// Distance along the unit ray `dir` from `origin` to this rectangle (0 from inside), if it is hit.
    pub fn ray(&self, origin: Vec2, dir: Vec2) -> Option<f32> {
        let across = self.axis.perp();
        let rel = origin - self.centre;
        // The slab method in the rectangle's own frame.
        let (o, d) = (
            Vec2::new(rel.dot(self.axis), rel.dot(across)),
            Vec2::new(dir.dot(self.axis), dir.dot(across)),
        );
        let (mut near, mut far) = (f32::NEG_INFINITY, f32::INFINITY);
        for k in 0..2 {
            let (ok, dk, hk) = (o[k], d[k], self.half[k]);
            if dk.abs() < 1e-9 {
                if ok.abs() > hk {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-hk - ok) / dk, (hk - ok) / dk);
            near = near.max(a.min(b));
            far = far.min(a.max(b));
        }
        (near <= far && far >= 0.0).then_some(near.max(0.0))
    }
}

/// The standing obstacles of a level, from above.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layout {
    /// Walls and boxes.
    pub footprints: Vec<Footprint>,
}

impl Layout {
    /// The walls (their ends extended by half their thickness, as they stand) and boxes of `level`.
    pub fn of(level: &Level) -> Layout {
        let mut footprints = Vec::new();
        for w in &level.walls {
            let (a, b) = (Vec2::new(w.from.0, w.from.1), Vec2::new(w.to.0, w.to.1));
            let length = a.distance(b);
            if length <= 0.0 {
                continue;
            }
            footprints.push(Footprint {
                centre: (a + b) / 2.0,
                axis: (b - a) / length,
                half: Vec2::new(length / 2.0 + w.thickness / 2.0, w.thickness / 2.0),
            });
        }
        for b in &level.boxes {
            footprints.push(Footprint {
                centre: Vec2::new(b.center.0, b.center.1),
                axis: Vec2::X,
                half: Vec2::new(b.size.0 / 2.0, b.size.1 / 2.0),
            });
        }
        Layout { footprints }
    }

    /// How far `origin` can see along `dir` (a unit vector) before an obstacle, at most `max`.
    pub fn free_distance(&self, origin: Vec2, dir: Vec2, max: f32) -> f32 {
        self.footprints
            .iter()
            .filter_map(|f| f.ray(origin, dir))
            .fold(max, f32::min)
    }

    /// How wide the way is at `at` across the direction `dir`: the free distance to the left plus to the
    /// right, each at most `max`.
    pub fn width(&self, at: Vec2, dir: Vec2, max: f32) -> f32 {
        let across = dir.perp();
        self.free_distance(at, across, max) + self.free_distance(at, -across, max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maze() -> Layout {
        Layout::of(&Level::load(crate::level::assets_dir().join("levels/maze.ron")).unwrap())
    }

    #[test]
    fn rays_stop_at_walls_and_boxes() {
        let m = maze();
        // From the start, facing +x: the first divider at x = -5, its face at -5.15.
        let d = m.free_distance(Vec2::new(-6.25, -6.25), Vec2::X, 20.0);
        assert!((d - 1.1).abs() < 1e-4, "{d}");
        // Facing -x: the outer wall's face at -7.35.
        let d = m.free_distance(Vec2::new(-6.25, -6.25), -Vec2::X, 20.0);
        assert!((d - 1.1).abs() < 1e-4, "{d}");
        // Up the third corridor towards its box at (-2, 0), 0.8 deep: its face at z = -0.4.
        let d = m.free_distance(Vec2::new(-2.0, -3.0), Vec2::Y, 20.0);
        assert!((d - 2.6).abs() < 1e-4, "{d}");
        // A diagonal ray is stopped too, and nothing is seen past `max`.
        assert!(m.free_distance(Vec2::new(-6.25, -6.25), Vec2::ONE.normalize(), 20.0) < 2.0);
        assert_eq!(m.free_distance(Vec2::new(-6.25, -6.25), Vec2::Y, 3.0), 3.0);
    }

    #[test]
    fn the_corridors_are_as_wide_as_the_level_says() {
        let m = maze();
        // 2.5 m between the dividers' centres, less a wall's thickness.
        let w = m.width(Vec2::new(-6.25, -3.0), Vec2::Y, 10.0);
        assert!((w - 2.2).abs() < 1e-4, "{w}");
        // Beside the box in the third corridor the way narrows to the gap left of it.
        let w = m.width(Vec2::new(-1.0, 0.0), Vec2::Y, 10.0);
        assert!((w - 1.5).abs() < 1e-4, "{w}");
        // From inside an obstacle nothing is free.
        assert_eq!(m.free_distance(Vec2::new(-5.0, 0.0), Vec2::X, 5.0), 0.0);
    }
}
