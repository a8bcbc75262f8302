//! The feet in an evaluation ([`crate::tools::eval`]): how much the generated feet slide while the clip's feet
//! are planted, and how much they tremble, each against the clip's own at the same instants.
//!
//! Both motions are measured alike: each foot's position relative to the pelvis (forward kinematics), in the
//! clip's heading frame, carried along by the distance the body has travelled (the generated motion's speed
//! integrated; the clip's stride over its period; the direction is the one the clip's planted feet move
//! against): a foot planted on the ground then stands still. A **contact** is an instant at which the clip's
//! foot (at the clip time the player was following, at the best lag) is low (the lowest 30% of its height
//! range) and nearly still on the ground (under half the body's speed). **Slide**: over each run of contact samples, how far the foot moved from the first to the last,
//! summed and divided by the runs' duration, as a share of the body's mean speed (0: planted; 1: dragged at the
//! body's speed; the frame-to-frame tremble left out). **Tremble**: the RMS distance of the foot from the mean
//! of it and its neighbouring samples, as a share of the body's height.

use crate::reference::Reference;
use crate::skeleton::{Pose, forward_kinematics};
use glam::DVec3;

/// The feet's figures of an evaluation, each beside the clip's own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeetFigures {
    /// The generated feet's mean horizontal speed during the clip's contacts, over the body's speed.
    pub slide: f64,
    /// The clip's own, at the same instants.
    pub clip_slide: f64,
    /// The generated feet's frame-to-frame tremble, as a share of the body's height.
    pub tremble: f64,
    /// The clip's own.
    pub clip_tremble: f64,
}

/// Each foot of `pose` relative to the pelvis, in the heading frame (left, up, forward), and its height.
fn foot_frame(reference: &Reference, feet: &[usize], pose: &Pose) -> (Vec<DVec3>, Vec<f64>) {
    let a = &reference.analysis;
    let (p, _) = forward_kinematics(&reference.clip.skeleton, pose);
    feet.iter()
        .map(|&j| (a.heading.local(p[j] - p[a.body.pelvis]), p[j].y))
        .unzip()
}

/// The feet's drift over the contacts: per run of contact samples of a foot, its horizontal displacement from
/// the first sample to the last, summed over the runs and divided by their summed duration: the speed at which
/// a planted foot creeps, the frame-to-frame tremble left out. As a share of `body_speed`.
fn slide(positions: &[Vec<DVec3>], contact: &[Vec<bool>], rate: f64, body_speed: f64) -> f64 {
    let feet = positions.first().map_or(0, Vec::len);
    let (mut distance, mut samples) = (0.0, 0usize);
    for k in 0..feet {
        let mut start: Option<usize> = None;
        let on_at = contact.iter().map(|c| c[k]).chain(std::iter::once(false));
        for (i, on) in on_at.enumerate().take(positions.len() + 1) {
            match (on, start) {
                (true, None) => start = Some(i),
                (false, Some(s0)) => {
                    let last = i - 1;
                    if last >= s0 + 2 {
                        let d = positions[last][k] - positions[s0][k];
                        distance += DVec3::new(d.x, 0.0, d.z).length();
                        samples += last - s0;
                    }
                    start = None;
                }
                _ => {}
            }
        }
    }
    if samples == 0 || body_speed <= 0.0 {
        return 0.0;
    }
    distance / (samples as f64 / rate) / body_speed
}

/// The RMS distance of each foot from the mean of it and its neighbouring samples, over `size`.
fn tremble(positions: &[Vec<DVec3>], size: f64) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for w in positions.windows(3) {
        for ((a, b), c) in w[0].iter().zip(&w[1]).zip(&w[2]) {
            let mean = (*a + *b + *c) / 3.0;
            sum += (*b - mean).length_squared();
            n += 1;
        }
    }
    if n == 0 || size <= 0.0 {
        return 0.0;
    }
    (sum / n as f64).sqrt() / size
}

/// The feet's figures of generated `poses` (one per sample at `rate`, `speeds` the controller's forward speed)
/// against the clip poses at the clip times `followed`, sample `i` compared with `followed[i + lead - lag]`,
/// over samples `from..to`. `None` for a clip without two feet.
pub fn measure(
    reference: &Reference,
    poses: &[Pose],
    speeds: &[f64],
    followed: &[f64],
    (lead, lag): (usize, usize),
    (from, to): (usize, usize),
    rate: f64,
) -> Option<FeetFigures> {
    let a = &reference.analysis;
    let feet: Vec<usize> = a
        .leg_effectors()
        .into_iter()
        .map(|e| a.effectors[e].joint)
        .collect();
    let from = from.max(lag);
    if feet.len() < 2 || to <= from + 2 {
        return None;
    }
    let clip = &reference.clip;
    let clip_speed = a.stride_length / a.period;
    let times: Vec<f64> = (from..to).map(|i| followed[i + lead - lag]).collect();
    // The clip's feet at the followed times (one pose buffer, one forward kinematics per time).
    let mut buffer = clip.frames[0].clone();
    let (clip_rel, heights): (Vec<Vec<DVec3>>, Vec<Vec<f64>>) = times
        .iter()
        .map(|&c| {
            clip.sample(c, true, &mut buffer);
            foot_frame(reference, &feet, &buffer)
        })
        .unzip();
    let generated_rel: Vec<Vec<DVec3>> = poses[from..to]
        .iter()
        .map(|pose| foot_frame(reference, &feet, pose).0)
        .collect();
    // Each foot's height range over the clip.
    let global = clip.global_positions();
    let (lo, hi): (Vec<f64>, Vec<f64>) = feet
        .iter()
        .map(|&j| {
            global
                .iter()
                .map(|p| p[j].y)
                .fold((f64::MAX, f64::MIN), |(l, h), y| (l.min(y), h.max(y)))
        })
        .unzip();
    let body = speeds[from..to].iter().sum::<f64>() / (to - from) as f64;
    // Contacts from the clip, by height and speed ([`crate::feet::on_ground`]: low and nearly still on the
    // ground), the body travelling along the heading frame's forward axis one way or the other.
    let (sign, contact) = crate::feet::either_way(|sign| {
        (0..times.len())
            .map(|i| {
                (0..feet.len())
                    .map(|k| {
                        let j = i.max(1);
                        let v = (clip_rel[j][k] - clip_rel[j - 1][k]) * rate;
                        crate::feet::on_ground(heights[i][k], (lo[k], hi[k]), v, (sign, clip_speed))
                    })
                    .collect()
            })
            .collect()
    });
    let carry = |rel: &[Vec<DVec3>], travelled: &[f64]| -> Vec<Vec<DVec3>> {
        rel.iter()
            .zip(travelled)
            .map(|(f, s)| {
                f.iter()
                    .map(|p| *p + DVec3::new(0.0, 0.0, sign * s))
                    .collect()
            })
            .collect()
    };
    let clip_travel: Vec<f64> = times.iter().map(|c| c * clip_speed).collect();
    let mut travelled = Vec::with_capacity(to - from);
    let mut s = 0.0;
    for sp in &speeds[from..to] {
        s += sp / rate;
        travelled.push(s);
    }
    let clip_feet = carry(&clip_rel, &clip_travel);
    let generated = carry(&generated_rel, &travelled);
    Some(FeetFigures {
        slide: slide(&generated, &contact, rate, body),
        clip_slide: slide(&clip_feet, &contact, rate, clip_speed),
        tremble: tremble(&generated, a.body.size),
        clip_tremble: tremble(&clip_feet, a.body.size),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planted_foot_does_not_slide_a_dragged_one_does_and_noise_is_tremble_not_slide() {
        let rate = 60.0;
        // Two feet over 60 samples, both in contact; the body moves at 1 unit/s.
        let contact = vec![vec![true, true]; 60];
        let planted: Vec<Vec<DVec3>> = (0..60).map(|_| vec![DVec3::ZERO, DVec3::X]).collect();
        assert_eq!(slide(&planted, &contact, rate, 1.0), 0.0);
        assert_eq!(tremble(&planted, 1.7), 0.0);
        let dragged: Vec<Vec<DVec3>> = (0..60)
            .map(|i| {
                let z = i as f64 / rate;
                vec![DVec3::new(0.0, 0.0, z), DVec3::new(1.0, 0.0, z)]
            })
            .collect();
        assert!((slide(&dragged, &contact, rate, 1.0) - 1.0).abs() < 1e-9);
        // Alternating 1 cm: no drift, but tremble.
        let shaking: Vec<Vec<DVec3>> = (0..60)
            .map(|i| {
                let z = if i % 2 == 0 { 0.01 } else { 0.0 };
                vec![DVec3::new(0.0, 0.0, z), DVec3::new(1.0, 0.0, z)]
            })
            .collect();
        assert!(slide(&shaking, &contact, rate, 1.0) < 0.02);
        assert!(tremble(&shaking, 1.0) > 0.005);
        // Out of contact nothing counts.
        let none = vec![vec![false, false]; 60];
        assert_eq!(slide(&dragged, &none, rate, 1.0), 0.0);
    }
}
