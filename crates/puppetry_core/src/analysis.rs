//! Analysis of a reference clip: heading frame, end effectors' motion relative to the root, the gait period,
//! whether the clip loops, stride length, and the period of every generalized coordinate.

use crate::body::Body;
use crate::coordinates::CoordinateBasis;
use crate::signal::{PeriodSettings, find_period, std_dev, tips_and_pits};
use crate::skeleton::Clip;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The character's frame for comparing motion: horizontal `forward`, `up` (+y), and `left = up x forward`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeadingFrame {
    /// Walking direction (horizontal unit vector).
    pub forward: [f64; 3],
    /// Left (horizontal unit vector).
    pub left: [f64; 3],
}

impl HeadingFrame {
    /// Express a world vector as (left, up, forward).
    pub fn local(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            v.dot(DVec3::from(self.left)),
            v.y,
            v.dot(DVec3::from(self.forward)),
        )
    }
}

/// One end effector's motion over the clip.
#[derive(Clone, Debug)]
pub struct EffectorTrack {
    /// Its joint.
    pub joint: usize,
    /// Position relative to the pelvis, in the heading frame (left, up, forward), per frame.
    pub relative: Vec<DVec3>,
    /// Velocity relative to the pelvis, in the heading frame, per frame (units/s).
    pub velocity: Vec<DVec3>,
    /// Mean speed relative to the root.
    pub mean_speed: f64,
}

impl EffectorTrack {
    /// Its mean height relative to the pelvis over the clip (0 for a track of no frames).
    pub fn mean_height(&self) -> f64 {
        self.relative.iter().map(|p| p.y).sum::<f64>() / self.relative.len().max(1) as f64
    }
}

/// Everything calibration needs to know about the clip.
#[derive(Clone, Debug)]
pub struct ClipAnalysis {
    /// The generalized coordinates' basis.
    pub basis: CoordinateBasis,
    /// Each coordinate's curve, `[coordinate][frame]`.
    pub curves: Vec<Vec<f64>>,
    /// The heading frame.
    pub heading: HeadingFrame,
    /// End effectors (the leaves that end a limb, [`Body::effectors`]) and their motion relative to the
    /// pelvis.
    pub effectors: Vec<EffectorTrack>,
    /// Gait period, seconds.
    pub period: f64,
    /// Whether the clip loops seamlessly (last frame flows into the first).
    pub loops: bool,
    /// How far the root travels per gait cycle (clip units), measured or estimated from the feet.
    pub stride_length: f64,
    /// Whether the stride was measured from root travel (else estimated from foot excursion).
    pub stride_measured: bool,
    /// Each coordinate's period in seconds, if any.
    pub coordinate_periods: Vec<Option<f64>>,
    /// The clip's seconds per frame.
    pub frame_time: f64,
    /// Where the body is in the rig.
    pub body: Body,
    /// The body's height above the origin per frame, clip units (the hop's signal): the pelvis's, or for a rig
    /// whose pelvis does not bob the median height of its joints.
    pub height: Vec<f64>,
    /// The frames in which the limbs move (`start..end`; the whole clip for a loop).
    pub active: (usize, usize),
}

impl ClipAnalysis {
    /// The effectors of the legs: those whose mean height is within 30% of the body's height of the lowest
    /// effector's (feet and paws; toes beside them).
    pub fn leg_effectors(&self) -> Vec<usize> {
        let heights: Vec<f64> = self
            .effectors
            .iter()
            .map(EffectorTrack::mean_height)
            .collect();
        let lowest = heights.iter().cloned().fold(f64::MAX, f64::min);
        (0..self.effectors.len())
            .filter(|&e| heights[e] <= lowest + 0.3 * self.body.size)
            .collect()
    }
}

/// The longest gait cycle looked for, seconds (a very slow walk takes about 2 s).
pub const MAX_GAIT_PERIOD: f64 = 5.0;

/// Why a clip cannot be used as a reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClipError {
    /// Too short.
    #[error(
        "clip {clip:?}: only {frames} frames; a reference clip needs at least one full gait cycle"
    )]
    TooShort {
        /// The clip's name.
        clip: String,
        /// Its frames.
        frames: usize,
    },
    /// No periodic limb motion.
    #[error(
        "clip {clip:?}: no periodic limb motion found; puppetry needs a cyclic locomotion clip (walk, trot, run, \
         hop) with at least one whole cycle of steady motion"
    )]
    NotPeriodic {
        /// The clip's name.
        clip: String,
    },
    /// No loop of whole cycles could be cut from the take.
    #[error("clip {clip:?}: {message}")]
    NoLoop {
        /// The clip's name.
        clip: String,
        /// Why.
        message: String,
    },
}

/// How different two frames of a clip are: the sum over joints of the angle between their rotations
/// (radians), plus the change of every translation that is not travel, in body sizes.
pub fn frame_distance(clip: &Clip, body: &Body, a: usize, b: usize) -> f64 {
    let (fa, fb) = (&clip.frames[a], &clip.frames[b]);
    let rot = rotation_change(clip, a, b);
    let mut moved = 0.0;
    for (j, (ta, tb)) in fa.translations.iter().zip(&fb.translations).enumerate() {
        for k in 0..3 {
            if !body.travel_axes[j][k] {
                moved += (ta[k] - tb[k]).abs();
            }
        }
    }
    rot + moved / body.size.max(1e-12)
}

use crate::skeleton::rotation_change;

/// Whether the clip's last frame flows into its first as smoothly as consecutive frames flow (within 3x the
/// typical frame-to-frame change).
pub fn clip_loops(clip: &Clip) -> bool {
    clip_loops_with(clip, &Body::find(clip))
}

fn clip_loops_with(clip: &Clip, body: &Body) -> bool {
    let n = clip.frames.len();
    if n < 3 {
        return false;
    }
    let mut steps: Vec<f64> = (0..n - 1)
        .map(|i| frame_distance(clip, body, i, i + 1))
        .collect();
    steps.sort_by(f64::total_cmp);
    let typical = steps[steps.len() / 2].max(1e-6);
    frame_distance(clip, body, n - 1, 0) <= 3.0 * typical + 1e-9
}

/// The longest run of frames in which the limbs move (a take's standing start and stop left out): frames whose
/// limb speed, smoothed over a quarter of a second, is at least a third of the take's typical walking speed
/// (its 90th percentile). The whole clip for a loop.
fn active_span(effectors: &[EffectorTrack], dt: f64, loops: bool) -> (usize, usize) {
    let n = effectors.first().map_or(0, |e| e.velocity.len());
    if loops || n < 8 {
        return (0, n);
    }
    let raw: Vec<f64> = (0..n)
        .map(|f| effectors.iter().map(|e| e.velocity[f].length()).sum())
        .collect();
    let half = ((0.125 / dt).round() as usize).max(1);
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + raw[i];
    }
    let smooth: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect();
    let mut sorted = smooth.clone();
    sorted.sort_by(f64::total_cmp);
    let threshold = sorted[n * 9 / 10] / 3.0;
    let (mut best, mut start) = ((0, n), None);
    let mut best_len = 0;
    for (i, on) in smooth
        .iter()
        .map(|v| *v >= threshold)
        .chain(std::iter::once(false))
        .enumerate()
    {
        match (on, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s > best_len {
                    best_len = i - s;
                    best = (s, i);
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// The body's height per frame, the hop's signal: the pelvis's, or where the pelvis does not move up and down
/// (an IK-style game rig whose pelvis-level root holds the feet while a child carries the bob, as
/// RobotExpressive's `Bone` and `Body`) the median height of its joints, which rises with a hop as the body
/// does (the median, not the mean: IK helpers such as pole targets swing far from the body).
fn body_height(global: &[Vec<DVec3>], pelvis: usize, size: f64) -> Vec<f64> {
    let pelvis_y: Vec<f64> = global.iter().map(|f| f[pelvis].y).collect();
    let range = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    if range(&pelvis_y) >= 0.01 * size {
        return pelvis_y;
    }
    global
        .iter()
        .map(|f| {
            let mut y: Vec<f64> = f.iter().map(|p| p.y).collect();
            y.sort_by(f64::total_cmp);
            y.get(y.len() / 2).copied().unwrap_or(0.0)
        })
        .collect()
}

/// Analyse a clip.
///
/// # Errors
/// A clip too short or without periodic limb motion.
pub fn analyse_clip(clip: &Clip, settings: &PeriodSettings) -> Result<ClipAnalysis, ClipError> {
    let n = clip.frames.len();
    if n < 8 {
        return Err(ClipError::TooShort {
            clip: clip.name.clone(),
            frames: n,
        });
    }
    let dt = clip.frame_time;
    let body = Body::find(clip);
    let loops = clip_loops_with(clip, &body);
    let basis = CoordinateBasis::of_clip(clip, &body);
    let curves = basis.curves(clip);
    let global = clip.global_positions();
    let pelvis = body.pelvis;
    let height = body_height(&global, pelvis, body.size);

    // Heading: the pelvis's horizontal travel, or for an in-place clip the axis along which the feet swing.
    let travel = global[n - 1][pelvis] - global[0][pelvis];
    let travel_h = DVec3::new(travel.x, 0.0, travel.z);
    let traveling = travel_h.length() > 0.25 * body.size;
    let forward = if traveling {
        travel_h * (1.0 / travel_h.length())
    } else {
        swing_axis(&global, &body.effectors, pelvis, dt)
    };
    let up = DVec3::new(0.0, 1.0, 0.0);
    let left = up.cross(forward);
    let heading = HeadingFrame {
        forward: [forward.x, forward.y, forward.z],
        left: [left.x, left.y, left.z],
    };
    let effectors: Vec<EffectorTrack> = body
        .effectors
        .iter()
        .map(|&j| EffectorTrack::of(j, &global, pelvis, &heading, dt, loops))
        .collect();
    let active = active_span(&effectors, dt, loops);
    let period = gait_period(clip, &effectors, &height, active, &body, settings, loops)?;
    let (a0, a1) = active;
    let coordinate_settings = PeriodSettings {
        max_period: settings.max_period.min(3.0 * period),
        ..*settings
    };
    let coordinate_periods = curves
        .iter()
        .map(|c| {
            let c = &c[a0..a1];
            if std_dev(c) < 1e-4 {
                None
            } else {
                find_period(c, dt, &coordinate_settings, loops).map(|p| p.samples * dt)
            }
        })
        .collect();

    // Stride: pelvis travel per cycle, or (in place) estimated from how far the fastest foot slides back
    // during stance: about 0.6 of a cycle, so stride = excursion / 0.6.
    let duration = n as f64 * dt;
    let (stride_length, stride_measured) = if traveling {
        (travel_h.length() / (duration - dt) * period, true)
    } else {
        let fastest = effectors
            .iter()
            .max_by(|a, b| a.mean_speed.total_cmp(&b.mean_speed));
        let excursion = fastest.map_or(0.0, |e| {
            let z: Vec<f64> = e.relative.iter().map(|p| p.z).collect();
            z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min)
        });
        (excursion / 0.6, false)
    };

    Ok(ClipAnalysis {
        basis,
        curves,
        heading,
        effectors,
        period,
        loops,
        stride_length,
        stride_measured,
        coordinate_periods,
        frame_time: dt,
        body,
        height,
        active,
    })
}

impl EffectorTrack {
    /// Joint `j`'s track relative to the pelvis in the heading frame, its velocity (central differences, across
    /// the seam of a looping clip) and mean speed.
    fn of(
        j: usize,
        global: &[Vec<DVec3>],
        pelvis: usize,
        heading: &HeadingFrame,
        dt: f64,
        loops: bool,
    ) -> EffectorTrack {
        let n = global.len();
        let relative: Vec<DVec3> = (0..n)
            .map(|f| heading.local(global[f][j] - global[f][pelvis]))
            .collect();
        let velocity: Vec<DVec3> = (0..n)
            .map(|f| {
                let (a, b) = if loops {
                    ((f + n - 1) % n, (f + 1) % n)
                } else {
                    (f.saturating_sub(1), (f + 1).min(n - 1))
                };
                let span = if loops { 2.0 } else { (b - a).max(1) as f64 };
                (relative[b] - relative[a]) * (1.0 / (span * dt))
            })
            .collect();
        let mean_speed = velocity.iter().map(|v| v.length()).sum::<f64>() / n as f64;
        EffectorTrack {
            joint: j,
            relative,
            velocity,
            mean_speed,
        }
    }
}

/// The gait period: the median of the periods of the effectors' forward motion (those that move), over the
/// part of the take where the limbs move; for a hop in place (no limb swings forward and back), the period of
/// the pelvis's bounce. The search stops at `MAX_GAIT_PERIOD` (and every coordinate's at three gait periods),
/// which keeps the analysis of a long take linear in its length.
fn gait_period(
    clip: &Clip,
    effectors: &[EffectorTrack],
    height: &[f64],
    (a0, a1): (usize, usize),
    body: &Body,
    settings: &PeriodSettings,
    loops: bool,
) -> Result<f64, ClipError> {
    let dt = clip.frame_time;
    let gait_settings = PeriodSettings {
        max_period: settings.max_period.min(MAX_GAIT_PERIOD),
        ..*settings
    };
    let max_speed = effectors.iter().map(|e| e.mean_speed).fold(0.0, f64::max);
    let mut periods: Vec<f64> = effectors
        .iter()
        .filter(|e| e.mean_speed > 0.2 * max_speed)
        .filter_map(|e| {
            let fwd: Vec<f64> = e.relative[a0..a1].iter().map(|p| p.z).collect();
            find_period(&fwd, dt, &gait_settings, loops).map(|p| p.samples * dt)
        })
        .collect();
    if periods.is_empty() {
        let h = &height[a0..a1];
        let bounce = find_period(h, dt, &gait_settings, loops).map(|p| p.samples * dt);
        periods.extend(bounce.filter(|_| std_dev(h) > 1e-4 * body.size));
    }
    if periods.is_empty() {
        return Err(ClipError::NotPeriodic {
            clip: clip.name.clone(),
        });
    }
    periods.sort_by(f64::total_cmp);
    Ok(periods[periods.len() / 2])
}

/// The horizontal axis along which the lowest leaves swing, signed so that the fast (swing) phase is forward.
fn swing_axis(global: &[Vec<DVec3>], leaves: &[usize], root: usize, dt: f64) -> DVec3 {
    let n = global.len();
    // The lowest third of the leaves (feet).
    let mut by_height: Vec<(usize, f64)> = leaves
        .iter()
        .map(|&j| (j, global.iter().map(|f| f[j].y).sum::<f64>() / n as f64))
        .collect();
    by_height.sort_by(|a, b| a.1.total_cmp(&b.1));
    let feet: Vec<usize> = by_height
        .iter()
        .take(by_height.len().div_ceil(3).max(2))
        .map(|x| x.0)
        .collect();
    // 2x2 covariance of horizontal positions relative to the root.
    let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
    for &j in &feet {
        let (mx, mz) = (
            global.iter().map(|f| f[j].x - f[root].x).sum::<f64>() / n as f64,
            global.iter().map(|f| f[j].z - f[root].z).sum::<f64>() / n as f64,
        );
        for f in global {
            let (x, z) = (f[j].x - f[root].x - mx, f[j].z - f[root].z - mz);
            sxx += x * x;
            sxz += x * z;
            szz += z * z;
        }
    }
    let angle = 0.5 * (2.0 * sxz).atan2(sxx - szz);
    let mut axis = DVec3::new(angle.cos(), 0.0, angle.sin());
    // Sign: during the fastest 30% of motion (swing), the feet move forward.
    let mut speeds: Vec<(f64, f64)> = Vec::new();
    for &j in &feet {
        for f in 1..n {
            let a = global[f - 1][j] - global[f - 1][root];
            let b = global[f][j] - global[f][root];
            let v = (b - a) * (1.0 / dt);
            speeds.push((v.length(), v.dot(axis)));
        }
    }
    speeds.sort_by(|a, b| b.0.total_cmp(&a.0));
    let along: f64 = speeds
        .iter()
        .take(speeds.len() * 3 / 10 + 1)
        .map(|s| s.1)
        .sum();
    if along < 0.0 {
        axis *= -1.0;
    }
    if axis.length() < 0.5 {
        DVec3::new(0.0, 0.0, 1.0)
    } else {
        axis
    }
}

/// The clip times (seconds) of the tips and pits of a reference signal sampled at the clip's frames.
pub fn clip_events(signal: &[f64], dt: f64) -> Vec<(f64, crate::signal::Extremum)> {
    tips_and_pits(signal)
        .into_iter()
        .map(|(i, e)| (i as f64 * dt, e))
        .collect()
}

/// The documented finger model: bend (0 straight .. 1 fully bent) to fingertip position relative to the
/// knuckles, in the (left, up, forward) frame of a hand held palm down with the fingers as legs.
///
/// Three phalanges of 45, 25 and 20 mm; a straight finger points down and 20 degrees forward; a bend of 1 flexes
/// the knuckle (MCP) 50, the middle joint (PIP) 60 and the end joint (DIP) 30 degrees, all proportionally
/// (the P5 has one sensor per finger). Bending moves the tip backward (monotonically over 0..1) and up.
///
/// For matching, only the forward component of the fingertip velocity is used: a bend sensor sees flexion
/// but not the lift of the fingertip that finger walking adds during the swing, so the model's vertical
/// motion (up while bending) would oppose a real foot's (up while swinging forward).
pub fn fingertip(bend: f64) -> DVec3 {
    const LENGTHS: [f64; 3] = [0.045, 0.025, 0.020];
    const FLEX: [f64; 3] = [50.0, 60.0, 30.0];
    let mut angle = 20f64.to_radians();
    let mut tip = DVec3::ZERO;
    for k in 0..3 {
        angle -= (FLEX[k] * bend.clamp(0.0, 1.2)).to_radians();
        tip += DVec3::new(0.0, -angle.cos(), angle.sin()) * LENGTHS[k];
    }
    tip
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bending_moves_the_tip_back() {
        let a = fingertip(0.0);
        let b = fingertip(0.5);
        let c = fingertip(1.0);
        assert!(a.z > b.z && b.z > c.z, "{a:?} {b:?} {c:?}");
        for i in 0..100 {
            assert!(fingertip(f64::from(i + 1) / 100.0).z < fingertip(f64::from(i) / 100.0).z);
        }
        assert!(a.y < b.y, "{a:?} {b:?}");
        assert!((a.length() - 0.09).abs() < 1e-9);
    }

    #[test]
    fn analyses_the_cmu_walk() {
        let Some(p) = puppetry_testdata::mocap("02_01.bvh") else {
            return;
        };
        let clip = crate::bvh::load_bvh(&p, Default::default()).unwrap();
        let a = analyse_clip(&clip, &PeriodSettings::default()).unwrap();
        assert!(!a.loops);
        // Walks along +Z; left is +X.
        assert!(a.heading.forward[2] > 0.99, "{:?}", a.heading);
        assert!(a.heading.left[0] > 0.99, "{:?}", a.heading);
        // ~2.5 cycles in 2.86 s: about 1.1 s.
        assert!((1.0..1.25).contains(&a.period), "{}", a.period);
        assert!(a.stride_measured);
    }

    #[test]
    fn analyses_the_fox_walk_loop() {
        let Some(p) = puppetry_testdata::mocap("Fox.glb") else {
            return;
        };
        let clip =
            crate::gltf_import::load_gltf_clip(&p, &crate::ClipSelector::parse("Walk"), 60.0)
                .unwrap();
        let a = analyse_clip(&clip, &PeriodSettings::default()).unwrap();
        assert!(a.loops);
        assert!(
            (a.period - clip.duration()).abs() < 0.02,
            "{} vs {}",
            a.period,
            clip.duration()
        );
        assert!(!a.stride_measured && a.stride_length > 0.0);
    }
}
