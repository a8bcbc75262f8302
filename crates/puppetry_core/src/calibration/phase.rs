//! Stages 4 and 5: the phase shift of each limb behind its finger's primary limb (a trotting dog's diagonal
//! legs), and the delayed driver (driver and delay) that drives each joint.

use super::matching::Matching;
use super::model::DelayedDriver;
use crate::analysis::ClipAnalysis;
use crate::signal::correlation;
use crate::skeleton::Clip;

/// Stage 4, phase shifts: the delay of each non-primary limb behind a finger's primary limb in the clip (a
/// trotting dog's diagonal legs), kept so the control stage can scale it with the player's cycle.
pub(super) fn phase_shifts(
    analysis: &ClipAnalysis,
    clip: &Clip,
    hop: bool,
    matching: &mut Matching,
) -> Vec<f64> {
    let (period, cdt) = (analysis.period, clip.frame_time);
    let n_eff = analysis.effectors.len();
    let primary = matching.primary.clone();
    let all_scores = &matching.scores;
    let assignment = &mut matching.assignment;
    // Phase shifts of non-primary limbs behind a finger's primary limb. Where the velocity match does not
    // clearly prefer one finger (a quadruped's front legs, a quarter cycle off the hind legs), the finger whose
    // limb the chain follows with the shorter delay drives it: a shorter delay tracks tempo changes better.
    let mut effector_delay = vec![0.0; n_eff];
    if !hop {
        let steps = (period / cdt).round().max(1.0) as usize;
        let delay_behind = |p: usize, e: usize| -> f64 {
            let rp: Vec<f64> = analysis.effectors[p]
                .relative
                .iter()
                .map(|v| -v.z)
                .collect();
            let re: Vec<f64> = analysis.effectors[e]
                .relative
                .iter()
                .map(|v| -v.z)
                .collect();
            let mut best = (f64::MIN, 0usize);
            for k in 0..steps {
                let shifted: Vec<f64> = if analysis.loops {
                    (0..re.len()).map(|i| re[(i + k) % re.len()]).collect()
                } else {
                    re[k.min(re.len())..].to_vec()
                };
                let c = correlation(&rp[..shifted.len()], &shifted).unwrap_or(f64::MIN);
                if c > best.0 {
                    best = (c, k);
                }
            }
            let delay = best.1 as f64 * cdt;
            if delay < 0.12 * period || delay > 0.88 * period {
                0.0
            } else {
                delay
            }
        };
        for e in 0..n_eff {
            if primary.contains(&Some(e)) {
                continue;
            }
            let top = all_scores[e][0].max(all_scores[e][1]);
            let mut choice: Option<(usize, f64)> = None;
            for j in 0..2 {
                let Some(p) = primary[j] else { continue };
                if all_scores[e][j] < top - 0.6 {
                    continue;
                }
                let d = delay_behind(p, e);
                if choice.is_none_or(|c| d < c.1) {
                    choice = Some((j, d));
                }
            }
            if let Some((j, d)) = choice {
                assignment[e] = (j, all_scores[e][j]);
                effector_delay[e] = d;
            }
        }
    }
    effector_delay
}

/// Stage 5, which delayed driver drives each joint: a joint follows the effectors below it.
pub(super) fn joint_delayed_drivers(
    analysis: &ClipAnalysis,
    clip: &Clip,
    hop: bool,
    matching: &Matching,
    effector_delay: &[f64],
) -> (Vec<DelayedDriver>, Vec<usize>) {
    let period = analysis.period;
    let n_eff = analysis.effectors.len();
    let assignment = &matching.assignment;
    let leaves: Vec<usize> = analysis.effectors.iter().map(|e| e.joint).collect();
    let mut delayed_drivers: Vec<DelayedDriver> = Vec::new();
    let mut delayed_driver_of = |driver: usize, delay: f64| -> usize {
        if let Some(i) = delayed_drivers
            .iter()
            .position(|c| c.driver == driver && (c.delay - delay).abs() < 1e-9)
        {
            return i;
        }
        delayed_drivers.push(DelayedDriver { driver, delay });
        delayed_drivers.len() - 1
    };
    let sk = &clip.skeleton;
    // A joint follows the effectors below it: one finger's (with its phase shift when they agree), the
    // difference for a joint above both limbs, and its parent's delayed driver when no limb end hangs below it (a
    // toe or twist bone beside a longer chain).
    let mut joint_delayed_driver: Vec<usize> = Vec::with_capacity(sk.len());
    for j in 0..sk.len() {
        if hop {
            joint_delayed_driver.push(delayed_driver_of(0, 0.0));
            continue;
        }
        let below: Vec<usize> = (0..n_eff)
            .filter(|&e| sk.is_ancestor(j, leaves[e]))
            .collect();
        let mut ds: Vec<usize> = below.iter().map(|&e| assignment[e].0).collect();
        ds.sort();
        ds.dedup();
        let ch = match (ds.as_slice(), sk.joints[j].parent) {
            ([single], _) => {
                let delays: Vec<f64> = below.iter().map(|&e| effector_delay[e]).collect();
                let d0 = delays.first().copied().unwrap_or(0.0);
                let same = delays.iter().all(|d| (d - d0).abs() < 0.05 * period);
                delayed_driver_of(*single, if same { d0 } else { 0.0 })
            }
            ([], Some(p)) => joint_delayed_driver[p],
            _ => delayed_driver_of(2, 0.0),
        };
        joint_delayed_driver.push(ch);
    }
    (delayed_drivers, joint_delayed_driver)
}
