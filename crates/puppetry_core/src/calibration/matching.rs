//! Stage 2, topology matching: each end effector to the finger whose velocity direction agrees best with it
//! (the mean cosine, maximized), searching the user's lag.

use super::error::CalibrationError;
use super::mimicry::Mimicry;
use super::options::CalibrationOptions;
use crate::analysis::{ClipAnalysis, fingertip};
use crate::skeleton::Clip;
use glam::DVec3;

/// How the effectors follow the fingers.
pub(super) struct Matching {
    /// The user's lag behind the screen, seconds.
    pub(super) user_lag: f64,
    /// Per effector, the mean cosine with each finger.
    pub(super) scores: Vec<[f64; 2]>,
    /// Per effector, its finger driver and score.
    pub(super) assignment: Vec<(usize, f64)>,
    /// Per finger driver, its primary limb (an effector index).
    pub(super) primary: Vec<Option<usize>>,
}

/// Stage 2, topology matching: each end effector to the finger whose velocity direction agrees best with it
/// (the mean cosine, maximized), searching the user's lag.
pub(super) fn match_limbs(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Mimicry,
    options: &CalibrationOptions,
) -> Result<Matching, CalibrationError> {
    let (u, dt, hop, fingers) = (&m.u, m.u.dt, m.hop, &m.fingers);
    let period = analysis.period;
    let duration = clip.duration();
    let cdt = clip.frame_time;
    let effector_velocity = |e: usize, c: f64| -> DVec3 {
        let v = &analysis.effectors[e].velocity;
        let f = c.rem_euclid(duration) / cdt;
        let i = (f.floor() as usize).min(v.len() - 1);
        let j = if analysis.loops {
            (i + 1) % v.len()
        } else {
            (i + 1).min(v.len() - 1)
        };
        let w = f - f.floor();
        v[i] * (1.0 - w) + v[j] * w
    };
    let n_eff = analysis.effectors.len();
    let finger_vel: Vec<Vec<DVec3>> = if hop {
        vec![
            u.wrist_y
                .windows(3)
                .map(|w| DVec3::new(0.0, (w[2] - w[0]) / (2.0 * dt), 0.0))
                .collect(),
        ]
    } else {
        fingers
            .iter()
            .map(|f| {
                u.bends[f.index()]
                    .windows(3)
                    .map(|w| {
                        // Flexion only: the sensor cannot see the fingertip lift that finger walking adds, so
                        // the model's velocity is taken along the walking direction (see `fingertip`).
                        let v = (fingertip(w[2]) - fingertip(w[0])) * (1.0 / (2.0 * dt));
                        DVec3::new(0.0, 0.0, v.z)
                    })
                    .collect()
            })
            .collect()
    };
    let score = |e: usize, j: usize, lag: f64| -> f64 {
        let (mut sum, mut count) = (0.0, 0.0);
        for (k, vh) in finger_vel[j].iter().enumerate().step_by(2) {
            let t = u.times[k + 1];
            let vc = effector_velocity(e, t - lag);
            let (a, b) = (vh.length(), vc.length());
            if a > 1e-6 && b > 1e-9 {
                sum += vh.dot(vc) / (a * b);
                count += 1.0;
            }
        }
        if count > 0.0 { sum / count } else { 0.0 }
    };
    let lag_steps: Vec<f64> = {
        let (lo, hi) = (options.lag_search.0 * period, options.lag_search.1 * period);
        let step = (period / 60.0).max(dt);
        let mut v = Vec::new();
        let mut l = lo;
        while l <= hi {
            v.push(l);
            l += step;
        }
        v
    };
    let (user_lag, all_scores): (f64, Vec<[f64; 2]>) = if hop {
        (0.0, vec![[1.0, f64::MIN]; n_eff])
    } else {
        // The lag at which each finger best matches some limb (the limbs the user actually mimicked decide the
        // lag; limbs nobody mimicked, such as a dog's front legs, do not pull it around).
        let max_speed = analysis
            .effectors
            .iter()
            .map(|e| e.mean_speed)
            .fold(0.0, f64::max);
        let mut best = (f64::MIN, 0.0, Vec::new());
        for &lag in &lag_steps {
            let scores: Vec<[f64; 2]> = (0..n_eff)
                .map(|e| [score(e, 0, lag), score(e, 1, lag)])
                .collect();
            let total: f64 = (0..2)
                .map(|j| {
                    (0..n_eff)
                        .filter(|&e| {
                            analysis.effectors[e].mean_speed
                                > options.limb_speed_fraction * max_speed
                        })
                        .map(|e| scores[e][j])
                        .fold(f64::MIN, f64::max)
                })
                .sum();
            if total > best.0 {
                best = (total, lag, scores);
            }
        }
        (best.1, best.2)
    };
    let assignment: Vec<(usize, f64)> = all_scores
        .iter()
        .map(|s| if s[0] >= s[1] { (0, s[0]) } else { (1, s[1]) })
        .collect();
    // Primary limb of each finger driver: its best-matching effector among those that move substantially
    // (for a hop, the fastest).
    let finger_drivers = if hop { 1 } else { 2 };
    let max_speed = analysis
        .effectors
        .iter()
        .map(|e| e.mean_speed)
        .fold(0.0, f64::max);
    let mut primary: Vec<Option<usize>> = vec![None; finger_drivers];
    for (e, (j, s)) in assignment.iter().enumerate() {
        if analysis.effectors[e].mean_speed < options.limb_speed_fraction * max_speed {
            continue;
        }
        let key = |e: usize, s: f64| {
            if hop {
                analysis.effectors[e].mean_speed
            } else {
                s
            }
        };
        let better = primary[*j].is_none_or(|p| key(e, *s) > key(p, assignment[p].1));
        if better {
            primary[*j] = Some(e);
        }
    }
    if !hop {
        for (j, p) in primary.iter().enumerate() {
            let Some(p) = *p else {
                return Err(CalibrationError::UnmatchedFinger(fingers[j]));
            };
            if assignment[p].1 < options.min_match_score {
                return Err(CalibrationError::WeakMatch {
                    finger: fingers[j],
                    limb: clip.skeleton.joints[analysis.effectors[p].joint]
                        .name
                        .clone(),
                    score: assignment[p].1,
                    needed: options.min_match_score,
                });
            }
        }
    }

    Ok(Matching {
        user_lag,
        scores: all_scores,
        assignment,
        primary,
    })
}
