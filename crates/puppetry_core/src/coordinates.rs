//! Generalized coordinates: the translations that move in the clip, and for each joint the three components
//! of the rotation vector of its rotation relative to its mean rotation in the clip (`q = mean * exp(v)`).
//! Reconstruction is exact, the coordinates are continuous (no Euler wrap or gimbal lock), and zero rotation is
//! the mean pose.
//!
//! Translations: every local translation component that moves in the clip is a coordinate (its value, in clip
//! units), a foot animated by translation as much as the pelvis's bob. The horizontal translation of the joints
//! from the file's root down to the pelvis ([`crate::body::Body::chain`]) is travel, not a coordinate: the
//! controller's locomotion moves the character, and the pose holds those components at their mean.

use crate::body::Body;
use crate::rotation::RotationExt;
use crate::skeleton::{Clip, Pose, Skeleton};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// One generalized coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Coordinate {
    /// Height of the root joint (clip units): the same as `Translation { joint: 0, axis: 1 }`, kept so that
    /// calibrations written before translations became coordinates still load.
    RootHeight,
    /// Component `axis` of a joint's local translation (clip units).
    Translation {
        /// The joint.
        joint: usize,
        /// The component.
        axis: usize,
    },
    /// Component `axis` (0 = x, 1 = y, 2 = z) of a joint's rotation vector relative to its mean, radians.
    Rotation {
        /// The joint.
        joint: usize,
        /// The component.
        axis: usize,
    },
}

impl Coordinate {
    /// A readable name, e.g. `LeftLeg.rx`.
    pub fn name(&self, skeleton: &Skeleton) -> String {
        match self {
            Coordinate::RootHeight => format!(
                "{}.height",
                skeleton.joints.first().map_or("root", |j| j.name.as_str())
            ),
            Coordinate::Translation { joint, axis } => {
                format!(
                    "{}.t{}",
                    skeleton.joints[*joint].name,
                    ["x", "y", "z"][*axis]
                )
            }
            Coordinate::Rotation { joint, axis } => {
                format!(
                    "{}.r{}",
                    skeleton.joints[*joint].name,
                    ["x", "y", "z"][*axis]
                )
            }
        }
    }

    /// The joint this coordinate belongs to (the root for the height).
    pub fn joint(&self) -> usize {
        match self {
            Coordinate::RootHeight => 0,
            Coordinate::Translation { joint, .. } | Coordinate::Rotation { joint, .. } => *joint,
        }
    }

    /// The joint and component of a translation coordinate.
    pub fn translation(&self) -> Option<(usize, usize)> {
        match self {
            Coordinate::RootHeight => Some((0, 1)),
            Coordinate::Translation { joint, axis } => Some((*joint, *axis)),
            Coordinate::Rotation { .. } => None,
        }
    }

    /// Whether this is a rotation coordinate (radians).
    pub fn is_rotation(&self) -> bool {
        matches!(self, Coordinate::Rotation { .. })
    }
}

/// The rest frame of the generalized coordinates of a clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoordinateBasis {
    /// Every coordinate: the moving translations first, then three rotation components per joint (`dofs` in
    /// older files; still read).
    #[serde(alias = "dofs")]
    pub coordinates: Vec<Coordinate>,
    /// Mean rotation of each joint over the clip.
    #[serde(with = "crate::rotation::stored_quats")]
    pub mean_rotations: Vec<DQuat>,
    /// Mean local translation of each joint over the clip.
    pub mean_translations: Vec<[f64; 3]>,
}

impl CoordinateBasis {
    /// Check a basis read from a file against a `joints`-joint skeleton: a unit mean rotation and a plausible
    /// mean translation per joint, every coordinate naming a joint and axis that exist.
    ///
    /// # Errors
    /// The field that is wrong (`mean_rotations[4]`).
    pub fn validate(&self, joints: usize) -> Result<(), String> {
        use crate::checks::within;
        if self.mean_rotations.len() != joints || self.mean_translations.len() != joints {
            return Err(format!(
                "mean_rotations and mean_translations hold {} and {} for {joints} joints",
                self.mean_rotations.len(),
                self.mean_translations.len()
            ));
        }
        for (i, q) in self.mean_rotations.iter().enumerate() {
            let n = q.dot(*q).sqrt();
            if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
                return Err(format!(
                    "mean_rotations[{i}] has length {n}, not a unit quaternion"
                ));
            }
        }
        for (i, t) in self.mean_translations.iter().enumerate() {
            for (k, v) in t.iter().enumerate() {
                within(*v, -1e6, 1e6, &format!("mean_translations[{i}][{k}]"))?;
            }
        }
        for (k, d) in self.coordinates.iter().enumerate() {
            let ok = match *d {
                Coordinate::RootHeight => true,
                Coordinate::Translation { joint, axis } | Coordinate::Rotation { joint, axis } => {
                    joint < joints && axis < 3
                }
            };
            if !ok {
                return Err(format!(
                    "coordinates[{k}] names joint or axis {d:?} of a {joints}-joint skeleton"
                ));
            }
        }
        Ok(())
    }

    /// The basis of a clip whose body is `body`.
    pub fn of_clip(clip: &Clip, body: &Body) -> CoordinateBasis {
        let n = clip.skeleton.len();
        let mut coordinates = Vec::new();
        for joint in 0..n {
            for axis in 0..3 {
                let (lo, hi) = clip
                    .frames
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(lo, hi), f| {
                        let v = f.translations[joint][axis];
                        (lo.min(v), hi.max(v))
                    });
                if hi - lo > 1e-4 * body.size && !body.travel_axes[joint][axis] {
                    coordinates.push(Coordinate::Translation { joint, axis });
                }
            }
        }
        for joint in 0..n {
            for axis in 0..3 {
                coordinates.push(Coordinate::Rotation { joint, axis });
            }
        }
        let mean = clip.mean_pose();
        CoordinateBasis {
            coordinates,
            mean_rotations: mean.rotations,
            mean_translations: mean.translations,
        }
    }

    /// Coordinates of a pose, written into `out` (one per [`CoordinateBasis::coordinates`]).
    pub fn values(&self, pose: &Pose, out: &mut [f64]) {
        for (k, d) in self.coordinates.iter().enumerate() {
            out[k] = match d {
                Coordinate::RootHeight => pose.translations[0][1],
                Coordinate::Translation { joint, axis } => pose.translations[*joint][*axis],
                Coordinate::Rotation { joint, axis } => {
                    let v = self.mean_rotations[*joint]
                        .conjugate()
                        .mul_quat(pose.rotations[*joint])
                        .to_rotation_vector();
                    [v.x, v.y, v.z][*axis]
                }
            };
        }
    }

    /// Every coordinate over every frame: `[mapping][frame]`.
    pub fn curves(&self, clip: &Clip) -> Vec<Vec<f64>> {
        let mut out = vec![Vec::with_capacity(clip.frames.len()); self.coordinates.len()];
        let mut v = vec![0.0; self.coordinates.len()];
        let mut prev: Option<Vec<f64>> = None;
        // Each joint's three rotation coordinates (x, y, z in a row).
        let rotations: Vec<usize> = (0..self.coordinates.len())
            .filter(|&k| {
                matches!(self.coordinates[k], Coordinate::Rotation { axis: 0, .. })
                    && k + 2 < self.coordinates.len()
            })
            .collect();
        for f in &clip.frames {
            self.values(f, &mut v);
            // Keep rotation vectors continuous across the +-pi boundary: a joint that turns through half a
            // turn from its mean (an IK foot rolling over) has its vector flip there, to the same rotation
            // the other way round; the curve takes the equivalent vector nearest the last frame's.
            if let Some(p) = &prev {
                for &k in &rotations {
                    let now = DVec3::new(v[k], v[k + 1], v[k + 2]);
                    let last = DVec3::new(p[k], p[k + 1], p[k + 2]);
                    let u = continuous_rotation_vector(now, last);
                    (v[k], v[k + 1], v[k + 2]) = (u.x, u.y, u.z);
                }
            }
            for (k, c) in out.iter_mut().enumerate() {
                c.push(v[k]);
            }
            prev = Some(v.clone());
        }
        out
    }

    /// Rebuild a pose from coordinates (joints' translations from the mean, except the root height).
    pub fn pose(&self, values: &[f64], out: &mut Pose) {
        let n = self.mean_rotations.len();
        out.translations.resize(n, [0.0; 3]);
        out.rotations.resize(n, DQuat::IDENTITY);
        out.translations.copy_from_slice(&self.mean_translations);
        let mut rv = [0.0; 3];
        for (k, d) in self.coordinates.iter().enumerate() {
            match d {
                Coordinate::RootHeight => out.translations[0][1] = values[k],
                Coordinate::Translation { joint, axis } => {
                    out.translations[*joint][*axis] = values[k]
                }
                Coordinate::Rotation { joint, axis } => {
                    let j = *joint;
                    rv[*axis] = values[k];
                    if *axis == 2 {
                        out.rotations[j] = self.mean_rotations[j]
                            .mul_quat(DQuat::from_scaled_axis(DVec3::new(rv[0], rv[1], rv[2])));
                    }
                }
            }
        }
    }
}

/// Of the rotation vectors of `now`'s rotation (its angle plus or minus whole turns about its axis), the one
/// nearest `last`: the same rotation, continuous with the frame before across the half turn where the
/// shortest-arc vector flips.
pub(crate) fn continuous_rotation_vector(now: DVec3, last: DVec3) -> DVec3 {
    let angle = now.length();
    let axis = if angle > 1e-9 {
        now / angle
    } else if last.length() > 1e-9 {
        last.normalize()
    } else {
        return now;
    };
    let turns = ((last.dot(axis) - angle) / std::f64::consts::TAU).round();
    if turns == 0.0 || !turns.is_finite() {
        return now;
    }
    axis * (angle + turns * std::f64::consts::TAU)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{BvhOptions, parse_bvh};

    #[test]
    fn reconstruction_is_exact() {
        let text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\nJOINT B\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n0 5 0 10 20 30 40 -50 60\n1 6 0 -10 25 35 170 -20 10\n2 7 0 0 0 0 -175 10 -5\n";
        let clip = parse_bvh(text, "t", BvhOptions::default()).unwrap();
        let basis = CoordinateBasis::of_clip(&clip, &Body::find(&clip));
        let mut v = vec![0.0; basis.coordinates.len()];
        let mut pose = clip.frames[0].clone();
        for f in &clip.frames {
            basis.values(f, &mut v);
            basis.pose(&v, &mut pose);
            for j in 0..2 {
                assert!(pose.rotations[j].dot(f.rotations[j]).abs() > 1.0 - 1e-12);
            }
            assert_eq!(pose.translations[0][1], f.translations[0][1]);
        }
    }

    #[test]
    fn a_joint_rolling_through_half_a_turn_keeps_a_continuous_curve_of_its_own_rotations() {
        // Joint B rests, then rolls about X through 240 degrees and back (an IK foot rolling over): its mean
        // stays near the rest, so the roll passes half a turn from the mean, where the shortest-arc vector
        // flips to the other way round.
        let mut rolls = vec![0.0; 40];
        rolls.extend((1..=8).map(|i| 30.0 * f64::from(i)));
        rolls.extend((1..=7).rev().map(|i| 30.0 * f64::from(i)));
        let mut text = String::from(
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\nJOINT B\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\n",
        );
        text += &format!("Frames: {}\nFrame Time: 0.1\n", rolls.len());
        for r in &rolls {
            text += &format!("0 5 0 0 0 0 0 0 {r}\n");
        }
        let clip = parse_bvh(&text, "t", BvhOptions::default()).unwrap();
        let basis = CoordinateBasis::of_clip(&clip, &Body::find(&clip));
        let curves = basis.curves(&clip);
        let k = basis
            .coordinates
            .iter()
            .position(|c| *c == Coordinate::Rotation { joint: 1, axis: 0 })
            .unwrap();
        // Continuous: no step between frames larger than the roll's (30 degrees) and a bit.
        for w in curves[k].windows(2) {
            assert!((w[1] - w[0]).abs() < 31f64.to_radians(), "{:?}", curves[k]);
        }
        // And each frame's curve values still make that frame's rotation.
        let mut pose = clip.frames[0].clone();
        for (i, f) in clip.frames.iter().enumerate() {
            let v: Vec<f64> = curves.iter().map(|c| c[i]).collect();
            basis.pose(&v, &mut pose);
            assert!(
                pose.rotations[1].dot(f.rotations[1]).abs() > 1.0 - 1e-12,
                "frame {i}"
            );
        }
        // The nearest equivalent vector: across the half turn, and unchanged elsewhere.
        let pi = std::f64::consts::PI;
        let flipped = continuous_rotation_vector(
            DVec3::new(-(pi - 0.1), 0.0, 0.0),
            DVec3::new(pi - 0.05, 0.0, 0.0),
        );
        assert!((flipped.x - (pi + 0.1)).abs() < 1e-12, "{flipped}");
        let v = DVec3::new(0.3, -0.2, 0.1);
        assert_eq!(continuous_rotation_vector(v, v * 1.1), v);
        assert_eq!(
            continuous_rotation_vector(DVec3::ZERO, DVec3::ZERO),
            DVec3::ZERO
        );
    }
}
