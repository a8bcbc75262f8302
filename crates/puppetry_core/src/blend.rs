//! Several clips per character (the paper's future work): a character calibrated on a walk and on a run, each
//! mimicked once, blends between them by the live finger cadence and amplitude, so faster fingers give a real
//! run rather than a sped-up walk. A hop clip ([`BlendRole::Hop`]) takes over while the wrist signals a hop.
//! Weights change smoothly, so the pose does not pop at the switch.

use crate::calibration::Calibration;
use crate::controller::{ControlOutput, Controller};
use crate::rotation::RotationExt;
use crate::skeleton::Pose;
use glove_data::GloveSample;

/// Whether two calibrations are of one skeleton (same joints, same names, same parents).
pub(crate) fn same_skeleton(a: &Calibration, b: &Calibration) -> bool {
    a.skeleton.joints.len() == b.skeleton.joints.len()
        && a.skeleton
            .joints
            .iter()
            .zip(&b.skeleton.joints)
            .all(|(x, y)| x.name == y.name && x.parent == y.parent)
}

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

/// What a clip is for in a blend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BlendRole {
    /// A gait (walk, trot, run): weighted by how close the live finger cadence and amplitude are to the ones it
    /// was mimicked with.
    #[default]
    Gait,
    /// A hop or jump: takes over while the wrist is raised past the hop threshold, whatever the fingers do.
    Hop,
}

/// One clip's controller and what its mimicry looked like.
#[derive(Clone, Debug)]
struct Member {
    ctl: Controller,
    role: BlendRole,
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
    /// Time constant of the gait weights' changes, seconds.
    pub smoothing: f64,
    /// Time constant of the hop clip's weight, seconds (a hop is brief: it must show within a few frames).
    pub hop_smoothing: f64,
    /// Weight of the hop clips (0..1), eased towards 1 while the wrist signals a hop.
    hop_weight: f64,
    last_time: Option<f64>,
}

impl BlendController {
    /// A blend of calibrations of the same skeleton (e.g. walk and run), all gaits.
    ///
    /// # Errors
    /// No calibration, or calibrations for different skeletons.
    pub fn new(cals: Vec<Calibration>) -> Result<Self, BlendError> {
        BlendController::with_roles(
            cals.into_iter()
                .map(|c| (Controller::new(c), BlendRole::Gait))
                .collect(),
        )
    }

    /// A blend of controllers of the same skeleton, each with its role (a controller made with
    /// [`Controller::from_compiled`] shares its mapping with other puppets). Without a [`BlendRole::Gait`] member
    /// the first is treated as the gait.
    ///
    /// # Errors
    /// No controller, or controllers for different skeletons.
    pub fn with_roles(controllers: Vec<(Controller, BlendRole)>) -> Result<Self, BlendError> {
        let (first, _) = controllers.first().ok_or(BlendError::Empty)?;
        let first = first.calibration();
        for (c, _) in &controllers[1..] {
            let c = c.calibration();
            if !same_skeleton(first, c) {
                return Err(BlendError::SkeletonMismatch(
                    first.clip_name.clone(),
                    c.clip_name.clone(),
                ));
            }
        }
        let any_gait = controllers.iter().any(|(_, r)| *r == BlendRole::Gait);
        let mut members: Vec<Member> = controllers
            .into_iter()
            .enumerate()
            .map(|(i, (ctl, role))| {
                let d = &ctl.calibration().drivers[0];
                Member {
                    cadence: 1.0 / d.period,
                    amplitude: d.hi - d.lo,
                    weight: 0.0,
                    role: if !any_gait && i == 0 {
                        BlendRole::Gait
                    } else {
                        role
                    },
                    ctl,
                }
            })
            .collect();
        let gaits = members.iter().filter(|m| m.role == BlendRole::Gait).count() as f64;
        for m in &mut members {
            if m.role == BlendRole::Gait {
                m.weight = 1.0 / gaits;
            }
        }
        let out = members[0].ctl.output().clone();
        Ok(BlendController {
            members,
            out,
            smoothing: 0.4,
            hop_smoothing: 0.08,
            hop_weight: 0.0,
            last_time: None,
        })
    }

    /// How many clips are blended.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether it blends nothing (never: construction needs a clip).
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// The calibrations, in the order given.
    pub fn calibrations(&self) -> impl Iterator<Item = &Calibration> {
        self.members.iter().map(|m| m.ctl.calibration())
    }

    /// The controller of the first gait clip (the one whose view of the fingers sets the cadence).
    pub fn primary(&self) -> &Controller {
        &self.members[self.lead()].ctl
    }

    fn lead(&self) -> usize {
        self.members
            .iter()
            .position(|m| m.role == BlendRole::Gait)
            .unwrap_or(0)
    }

    /// Current weight of each clip (sums to 1), in the order given.
    pub fn weights(&self) -> Vec<f64> {
        self.members.iter().map(|m| m.weight).collect()
    }

    /// Feed one sample; returns the blended output. With one clip it is that clip's controller's output.
    pub fn update(&mut self, sample: &GloveSample) -> &ControlOutput {
        let dt = match self.last_time {
            Some(t) if sample.time > t => sample.time - t,
            _ => 0.0,
        };
        self.last_time = Some(sample.time);
        for m in &mut self.members {
            m.ctl.update(sample);
        }
        if self.members.len() == 1 {
            // One clip: its controller's output is the output, as it is (no copy per frame).
            return self.members[0].ctl.output();
        }
        let lead = self.lead();
        let first_cycle = self.members[lead].ctl.output().cycle;
        self.update_weights(dt, lead);
        let wsum: f64 = self
            .members
            .iter()
            .map(|m| m.weight)
            .sum::<f64>()
            .max(1e-12);
        let mut pose = std::mem::replace(
            &mut self.out.pose,
            Pose {
                translations: Vec::new(),
                rotations: Vec::new(),
            },
        );
        let outs: Vec<&ControlOutput> = self.members.iter().map(|m| m.ctl.output()).collect();
        blend_poses(&outs, &self.members, wsum, &mut pose);
        // Travel comes from the gaits alone: a hop clip lifts the body, the fingers still set the pace.
        let gait_sum: f64 = self
            .members
            .iter()
            .filter(|m| m.role == BlendRole::Gait)
            .map(|m| m.weight)
            .sum::<f64>()
            .max(1e-12);
        let gait = |f: &dyn Fn(&ControlOutput) -> f64| -> f64 {
            outs.iter()
                .zip(&self.members)
                .filter(|(_, m)| m.role == BlendRole::Gait)
                .map(|(o, m)| f(o) * m.weight / gait_sum)
                .sum()
        };
        let all = |f: &dyn Fn(&ControlOutput) -> f64| -> f64 {
            outs.iter()
                .zip(&self.members)
                .map(|(o, m)| f(o) * m.weight / wsum)
                .sum()
        };
        let speed = gait(&|o| o.speed);
        let turn_rate = gait(&|o| o.turn_rate);
        let rest_blend = all(&|o| o.rest_blend);
        let moving = outs.iter().any(|o| o.moving);
        let hop = outs[lead].hop;
        self.out.coordinates.clone_from(&outs[lead].coordinates);
        self.out.speed = speed;
        self.out.turn_rate = turn_rate;
        self.out.hop = hop;
        self.out.rest_blend = rest_blend;
        self.out.cycle = first_cycle;
        self.out.moving = moving;
        self.out.pose = pose;
        &self.out
    }

    /// Each clip's weight this frame: a hop clip's eases towards the wrist's hop; the gaits share the rest by
    /// inverse distance in (log cadence, amplitude ratio) to each clip's calibration, eased by the smoothing.
    /// The live cadence, amplitude and hop are the lead gait's view of the fingers and wrist.
    fn update_weights(&mut self, dt: f64, lead: usize) {
        // Live cadence, amplitude and hop, from the first gait's view of the fingers and wrist.
        let lead_out = self.members[lead].ctl.output();
        let first_cycle = lead_out.cycle;
        let hopping = lead_out.hop > 0.0;
        let cadence = 1.0 / first_cycle.max(1e-3);
        let amplitude = self.members[lead].ctl.live_amplitude();
        let ease = |tau: f64| {
            if tau > 0.0 {
                1.0 - (-dt / tau).exp()
            } else {
                1.0
            }
        };
        let hop_members = self
            .members
            .iter()
            .filter(|m| m.role == BlendRole::Hop)
            .count();
        if hop_members > 0 {
            let target = if hopping { 1.0 } else { 0.0 };
            self.hop_weight += (target - self.hop_weight) * ease(self.hop_smoothing);
        }
        // Gait targets: inverse distance in (log cadence, amplitude ratio) to each clip's calibration.
        let score = |m: &Member| {
            let dc = (cadence / m.cadence).ln();
            let da = if m.amplitude > 0.0 && amplitude > 0.0 {
                0.5 * (amplitude / m.amplitude).ln()
            } else {
                0.0
            };
            1.0 / (1e-3 + dc * dc + da * da)
        };
        let total: f64 = self
            .members
            .iter()
            .filter(|m| m.role == BlendRole::Gait)
            .map(score)
            .sum();
        let gait_share = 1.0 - self.hop_weight;
        let k = ease(self.smoothing);
        let hop_weight = self.hop_weight;
        for m in &mut self.members {
            match m.role {
                BlendRole::Gait => {
                    m.weight += (score(m) / total * gait_share - m.weight) * k;
                }
                BlendRole::Hop => m.weight = hop_weight / hop_members as f64,
            }
        }
    }

    /// The latest output of one clip's own controller.
    pub fn member_output(&self, i: usize) -> Option<&ControlOutput> {
        self.members.get(i).map(|m| m.ctl.output())
    }

    /// The latest output (with one clip, that clip's controller's).
    pub fn output(&self) -> &ControlOutput {
        match self.members.as_slice() {
            [only] => only.ctl.output(),
            _ => &self.out,
        }
    }
}

/// The members' poses blended joint by joint (successive slerps with normalized weights), and their
/// translations (the root's height among them) by weight, into `pose`.
fn blend_poses(outs: &[&ControlOutput], members: &[Member], wsum: f64, pose: &mut Pose) {
    let n_joints = outs[0].pose.rotations.len();
    pose.translations.clone_from(&outs[0].pose.translations);
    pose.rotations.clone_from(&outs[0].pose.rotations);
    for j in 0..n_joints {
        let mut acc = outs[0].pose.rotations[j];
        let mut w_acc = members[0].weight / wsum;
        let mut t = [0.0; 3];
        for (i, o) in outs.iter().enumerate() {
            let w = members[i].weight / wsum;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::mimic::{MimicSettings, synthesize_mimic};

    fn calibrated(clip: &crate::Clip, wrist: bool) -> Calibration {
        let a = crate::analysis::analyse_clip(clip, &Default::default()).unwrap();
        let settings = MimicSettings {
            seconds: 10.0,
            wrist,
            ..Default::default()
        };
        let rec = synthesize_mimic(clip, &a, &settings).unwrap();
        crate::calibrate(clip, &rec, &Default::default()).unwrap()
    }

    #[test]
    fn one_clip_blends_to_its_own_controller_exactly() {
        let walk = crate::tools::author::biped_walk(60.0);
        let cal = calibrated(&walk, false);
        let a = crate::analysis::analyse_clip(&walk, &Default::default()).unwrap();
        let live = synthesize_mimic(
            &walk,
            &a,
            &MimicSettings {
                seconds: 4.0,
                seed: 9,
                ..Default::default()
            },
        )
        .unwrap();
        let mut alone = Controller::new(cal.clone());
        let mut blend = BlendController::new(vec![cal]).unwrap();
        for s in &live.samples {
            let a = alone.update(s).clone();
            let b = blend.update(s);
            assert_eq!(a.pose.rotations, b.pose.rotations);
            assert_eq!(a.speed, b.speed);
            assert_eq!(a.hop, b.hop);
        }
    }

    #[test]
    fn a_hop_clip_takes_over_while_the_wrist_is_up_and_the_gait_keeps_the_pace() {
        let walk = crate::tools::author::biped_walk(60.0);
        let hop = crate::tools::author::biped_hop(60.0);
        let walk_cal = calibrated(&walk, false);
        let hop_cal = calibrated(&hop, true);
        let mut alone = Controller::new(walk_cal.clone());
        let mut blend = BlendController::with_roles(vec![
            (Controller::new(walk_cal.clone()), BlendRole::Gait),
            (Controller::new(hop_cal), BlendRole::Hop),
        ])
        .unwrap();
        assert_eq!(blend.weights(), vec![1.0, 0.0]);
        let a = crate::analysis::analyse_clip(&walk, &Default::default()).unwrap();
        let live = synthesize_mimic(
            &walk,
            &a,
            &MimicSettings {
                seconds: 6.0,
                seed: 4,
                ..Default::default()
            },
        )
        .unwrap();
        // Walking for 3 s, the hand raised 10 cm from 3 s to 4 s, then walking again.
        let mut weights = Vec::new();
        for s in &live.samples {
            let mut s = *s;
            if (3.0..4.0).contains(&s.time)
                && let Some(w) = &mut s.wrist
            {
                w.position[1] = (walk_cal.wrist_height + 0.1) as f32;
            }
            let solo = alone.update(&s).clone();
            let out = blend.update(&s);
            assert!(out.pose.rotations.iter().all(|q| q.is_finite()));
            // The pace is the gait's: the hop clip does not slow the character down.
            assert!(
                (out.speed - solo.speed).abs() < 1e-9,
                "{} vs {}",
                out.speed,
                solo.speed
            );
            weights.push((s.time, blend.weights()[1]));
        }
        let at = |t: f64| {
            weights
                .iter()
                .find(|(time, _)| *time >= t)
                .map(|(_, w)| *w)
                .unwrap()
        };
        assert!(at(2.9) < 1e-6, "no hop while walking: {}", at(2.9));
        assert!(at(3.3) > 0.95, "the hop shows within 0.3 s: {}", at(3.3));
        assert!(
            at(4.4) < 0.05,
            "and goes when the hand comes down: {}",
            at(4.4)
        );
        // No frame jumps the weight by more than a smooth ease allows (no pop).
        let biggest = weights
            .windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max);
        assert!(biggest < 0.35, "{biggest}");
    }
}
