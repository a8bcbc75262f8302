//! Several clips per character (the paper's future work): a character calibrated on a walk and on a run, each
//! mimicked once, blends between them by the live finger cadence and amplitude, so faster fingers give a real
//! run rather than a sped-up walk. Weights change smoothly, so the pose does not pop at the switch.

use crate::calibration::Calibration;
use crate::controller::{ControlOutput, Controller};
use crate::rotation::RotationExt;
use crate::skeleton::Pose;
use glove_data::GloveSample;

/// Why clips cannot be blended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlendError {
    /// Nothing to blend.
    #[error("blending needs at least one calibration")]
    Empty,
    /// Different skeletons.
    #[error(
        "calibrations {0:?} and {1:?} are for different skeletons; blend only clips of one character"
    )]
    SkeletonMismatch(String, String),
}

/// One clip's controller and what its mimicry looked like.
#[derive(Clone, Debug)]
struct Member {
    ctl: Controller,
    /// Cadence during calibration, cycles per second.
    cadence: f64,
    /// Finger amplitude during calibration (first driver's range).
    amplitude: f64,
    weight: f64,
}

/// Blends the controllers of several clips of one character.
#[derive(Clone, Debug)]
pub struct BlendController {
    members: Vec<Member>,
    out: ControlOutput,
    /// Time constant of weight changes, seconds.
    pub smoothing: f64,
    last_time: Option<f64>,
}

impl BlendController {
    /// A blend of calibrations of the same skeleton (e.g. walk and run).
    ///
    /// # Errors
    /// No calibration, or calibrations for different skeletons.
    pub fn new(cals: Vec<Calibration>) -> Result<Self, BlendError> {
        let first = cals.first().ok_or(BlendError::Empty)?;
        for c in &cals[1..] {
            let same = c.skeleton.joints.len() == first.skeleton.joints.len()
                && c.skeleton
                    .joints
                    .iter()
                    .zip(&first.skeleton.joints)
                    .all(|(a, b)| a.name == b.name && a.parent == b.parent);
            if !same {
                return Err(BlendError::SkeletonMismatch(
                    first.clip_name.clone(),
                    c.clip_name.clone(),
                ));
            }
        }
        let n = cals.len() as f64;
        let members: Vec<Member> = cals
            .into_iter()
            .map(|c| {
                let d = &c.drivers[0];
                Member {
                    cadence: 1.0 / d.period,
                    amplitude: d.hi - d.lo,
                    weight: 1.0 / n,
                    ctl: Controller::new(c),
                }
            })
            .collect();
        let out = members[0].ctl.output().clone();
        Ok(BlendController {
            members,
            out,
            smoothing: 0.4,
            last_time: None,
        })
    }

    /// Current weight of each clip (sums to 1), in the order given.
    pub fn weights(&self) -> Vec<f64> {
        self.members.iter().map(|m| m.weight).collect()
    }

    /// Feed one sample; returns the blended output.
    pub fn update(&mut self, sample: &GloveSample) -> &ControlOutput {
        let dt = match self.last_time {
            Some(t) if sample.time > t => sample.time - t,
            _ => 0.0,
        };
        self.last_time = Some(sample.time);
        for m in &mut self.members {
            m.ctl.update(sample);
        }
        // Live cadence and amplitude, from the first clip's view of the fingers.
        let first_cycle = self.members[0].ctl.output().cycle;
        let cadence = 1.0 / first_cycle.max(1e-3);
        let amplitude = self.members[0].ctl.live_amplitude();
        // Target weights: inverse distance in (log cadence, amplitude ratio) to each clip's calibration.
        let scores: Vec<f64> = self
            .members
            .iter()
            .map(|m| {
                let dc = (cadence / m.cadence).ln();
                let da = if m.amplitude > 0.0 && amplitude > 0.0 {
                    0.5 * (amplitude / m.amplitude).ln()
                } else {
                    0.0
                };
                1.0 / (1e-3 + dc * dc + da * da)
            })
            .collect();
        let total: f64 = scores.iter().sum();
        let k = if self.smoothing > 0.0 {
            1.0 - (-dt / self.smoothing).exp()
        } else {
            1.0
        };
        for (m, s) in self.members.iter_mut().zip(&scores) {
            m.weight += (s / total - m.weight) * k;
        }
        let wsum: f64 = self.members.iter().map(|m| m.weight).sum();
        // Blend poses joint by joint (successive slerps with normalized weights), and the root motion.
        let outs: Vec<&ControlOutput> = self.members.iter().map(|m| m.ctl.output()).collect();
        let n_joints = outs[0].pose.rotations.len();
        let mut pose = Pose {
            translations: outs[0].pose.translations.clone(),
            rotations: outs[0].pose.rotations.clone(),
        };
        for j in 0..n_joints {
            let mut acc = outs[0].pose.rotations[j];
            let mut w_acc = self.members[0].weight / wsum;
            let mut t = [0.0; 3];
            for (i, o) in outs.iter().enumerate() {
                let w = self.members[i].weight / wsum;
                for (ta, oa) in t.iter_mut().zip(o.pose.translations[j]) {
                    *ta += w * oa;
                }
                if i > 0 && w > 0.0 {
                    w_acc += w;
                    acc = acc.slerp(o.pose.rotations[j], w / w_acc);
                }
            }
            pose.rotations[j] = acc.unit_or_identity();
            pose.translations[j] = t;
        }
        let blend = |f: &dyn Fn(&ControlOutput) -> f64| -> f64 {
            outs.iter()
                .zip(&self.members)
                .map(|(o, m)| f(o) * m.weight / wsum)
                .sum()
        };
        self.out.speed = blend(&|o| o.speed);
        self.out.turn_rate = blend(&|o| o.turn_rate);
        self.out.hop = blend(&|o| o.hop);
        self.out.rest_blend = blend(&|o| o.rest_blend);
        self.out.cycle = first_cycle;
        self.out.moving = outs.iter().any(|o| o.moving);
        self.out.dofs.clone_from(&outs[0].dofs);
        self.out.pose = pose;
        &self.out
    }

    /// The latest output of one clip's own controller.
    pub fn member_output(&self, i: usize) -> Option<&ControlOutput> {
        self.members.get(i).map(|m| m.ctl.output())
    }

    /// The latest output.
    pub fn output(&self) -> &ControlOutput {
        &self.out
    }
}
