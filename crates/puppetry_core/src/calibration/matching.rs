//! Stage 2, topology matching: each end effector to the finger whose velocity direction agrees best with it
//! (the mean cosine, maximized), searching the user's lag.

use super::drivers::Drivers;
use super::error::CalibrationError;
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
    m: &Drivers,
    options: &CalibrationOptions,
) -> Result<Matching, CalibrationError> {
    let hop = m.hop;
    let n_eff = analysis.effectors.len();
    let finger_vel = finger_velocities(m);
    let finger_speed = finger_vel
        .iter()
        .map(|v| v.iter().map(|v| v.length()).collect())
        .collect();
    let scorer = Scorer {
        analysis,
        duration: clip.duration(),
        frame_time: clip.frame_time,
        times: &m.u.times,
        finger_vel,
        finger_speed,
    };
    let (user_lag, all_scores): (f64, Vec<[f64; 2]>) = if hop {
        (0.0, vec![[1.0, f64::MIN]; n_eff])
    } else {
        search_lag(&scorer, analysis, m.u.dt, options)
    };
    let assignment: Vec<(usize, f64)> = all_scores
        .iter()
        .map(|s| if s[0] >= s[1] { (0, s[0]) } else { (1, s[1]) })
        .collect();
    let primary = primary_limbs(analysis, &assignment, hop, options);
    if !hop {
        check_primaries(analysis, clip, &m.fingers, &primary, &assignment, options)?;
    }
    Ok(Matching {
        user_lag,
        scores: all_scores,
        assignment,
        primary,
    })
}

/// The velocity of each finger driver on the recording's grid (central differences, one sample shorter at
/// each end): the fingertip's along the walking direction, or for a hop the wrist's vertical one.
fn finger_velocities(m: &Drivers) -> Vec<Vec<DVec3>> {
    let (u, dt) = (&m.u, m.u.dt);
    if m.hop {
        return vec![
            u.wrist_y
                .windows(3)
                .map(|w| DVec3::new(0.0, (w[2] - w[0]) / (2.0 * dt), 0.0))
                .collect(),
        ];
    }
    m.fingers
        .iter()
        .map(|f| {
            u.bends[f.index()]
                .windows(3)
                .map(|w| {
                    // Flexion only: the sensor cannot see the fingertip lift that finger walking adds, so the
                    // model's velocity is taken along the walking direction (see `fingertip`).
                    let v = (fingertip(w[2]) - fingertip(w[0])) * (1.0 / (2.0 * dt));
                    DVec3::new(0.0, 0.0, v.z)
                })
                .collect()
        })
        .collect()
}

/// The mean cosine between a finger's velocity and an effector's, at a lag.
struct Scorer<'a> {
    analysis: &'a ClipAnalysis,
    duration: f64,
    frame_time: f64,
    times: &'a [f64],
    finger_vel: Vec<Vec<DVec3>>,
    /// The length of each of `finger_vel`, found once rather than at every lag and limb.
    finger_speed: Vec<Vec<f64>>,
}

impl Scorer<'_> {
    /// Effector `e`'s velocity at clip time `c`, interpolated (across the seam of a looping clip).
    fn effector_velocity(&self, e: usize, c: f64) -> DVec3 {
        let v = &self.analysis.effectors[e].velocity;
        let f = crate::signal::wrap(c, self.duration) / self.frame_time;
        // `f` is not negative: truncation is the floor.
        let i = (f as usize).min(v.len() - 1);
        let j = if self.analysis.loops {
            (i + 1) % v.len()
        } else {
            (i + 1).min(v.len() - 1)
        };
        let w = f - (f as usize) as f64;
        v[i] * (1.0 - w) + v[j] * w
    }

    /// The mean cosine of effector `e` with each of the two fingers when the user lags the screen by `lag`
    /// seconds (0 for a finger that never moves while the effector does). One pass: the effector's velocity
    /// at each sample is read once for both fingers, and the fingers' speeds are [`Scorer::finger_speed`].
    fn scores(&self, e: usize, lag: f64) -> [f64; 2] {
        let (mut sum, mut count) = ([0.0; 2], [0.0; 2]);
        let n = self.finger_vel.iter().map(Vec::len).max().unwrap_or(0);
        for k in (0..n).step_by(2) {
            let t = self.times[k + 1];
            let vc = self.effector_velocity(e, t - lag);
            let b = vc.length();
            for j in 0..self.finger_vel.len().min(2) {
                let (Some(vh), Some(&a)) = (self.finger_vel[j].get(k), self.finger_speed[j].get(k))
                else {
                    continue;
                };
                if a > 1e-6 && b > 1e-9 {
                    sum[j] += vh.dot(vc) / (a * b);
                    count[j] += 1.0;
                }
            }
        }
        [0, 1].map(|j| {
            if count[j] > 0.0 {
                sum[j] / count[j]
            } else {
                0.0
            }
        })
    }
}

/// The user's lag: the one at which each finger best matches some limb (the limbs the user actually mimicked
/// decide it; limbs nobody mimicked, such as a dog's front legs, do not pull it around). Returns it and every
/// effector's score with each finger there.
fn search_lag(
    scorer: &Scorer,
    analysis: &ClipAnalysis,
    dt: f64,
    options: &CalibrationOptions,
) -> (f64, Vec<[f64; 2]>) {
    let period = analysis.period;
    let n_eff = analysis.effectors.len();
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
    let max_speed = fastest_limb(analysis);
    let mut best = (f64::MIN, 0.0, Vec::new());
    for &lag in &lag_steps {
        let scores: Vec<[f64; 2]> = (0..n_eff).map(|e| scorer.scores(e, lag)).collect();
        let total: f64 = (0..2)
            .map(|j| {
                (0..n_eff)
                    .filter(|&e| {
                        analysis.effectors[e].mean_speed > options.limb_speed_fraction * max_speed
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
}

/// The fastest effector's mean speed.
fn fastest_limb(analysis: &ClipAnalysis) -> f64 {
    analysis
        .effectors
        .iter()
        .map(|e| e.mean_speed)
        .fold(0.0, f64::max)
}

/// The primary limb of each finger driver: its best-matching effector among those that move substantially
/// (for a hop, the fastest).
fn primary_limbs(
    analysis: &ClipAnalysis,
    assignment: &[(usize, f64)],
    hop: bool,
    options: &CalibrationOptions,
) -> Vec<Option<usize>> {
    let finger_drivers = if hop { 1 } else { 2 };
    let max_speed = fastest_limb(analysis);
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
    primary
}

/// Every finger has a primary limb, and agrees with it well enough.
fn check_primaries(
    analysis: &ClipAnalysis,
    clip: &Clip,
    fingers: &[glove_data::Finger],
    primary: &[Option<usize>],
    assignment: &[(usize, f64)],
    options: &CalibrationOptions,
) -> Result<(), CalibrationError> {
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
    Ok(())
}
