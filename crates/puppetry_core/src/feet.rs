//! Feet that stay planted: while the clip's foot is on the ground, the generated foot stays where it landed,
//! the leg solved by two-bone inverse kinematics (hip and knee), blended in at the strike and out at the
//! lift-off. The contacts come from the clip ([`find_feet`], at calibration); the controller tracks each
//! leg's clip time (its delayed driver's phase clock) and holds the foot ([`FootPlanter`]) in the skeleton's
//! own frame, where the ground moves back under the body at the controller's speed and turns back with its
//! turn: the foot stays on its spot of the world's ground. The same frame: planting adds no delay.

use crate::analysis::ClipAnalysis;
use crate::calibration::model::{CYCLE_SAMPLES, sample_cycle};
use crate::skeleton::{Clip, Pose, Skeleton};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A foot's contact is blended in over this share of the clip period after its strike, and out over the same
/// before its lift-off.
const RAMP: f64 = 0.06;

/// A foot counts as on the ground when it is in the lowest part of its height range ...
const LOW: f64 = 0.3;
/// ... and moves over the ground at under this share of the body's speed.
const STILL: f64 = 0.5;

/// The leg of a foot the planter holds, as calibrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FootContact {
    /// The joint the thigh hangs from (rotated by the solver).
    pub hip: usize,
    /// The knee (rotated by the solver).
    pub knee: usize,
    /// The ankle (its orientation kept as the mapping made it).
    pub ankle: usize,
    /// The foot's end, the point held on the ground (the ankle moved so that it stays: a heel rises about
    /// it as the clip's does); the ankle itself for a leg without a joint below it.
    pub toe: usize,
    /// The delayed driver whose clip time says where in the stride this leg is.
    pub delayed_driver: usize,
    /// Contact weight (0 in the air .. 1 planted) over one clip period from clip time 0, [`CYCLE_SAMPLES`]
    /// values, ramped at the strike and the lift-off.
    pub contact: Vec<f64>,
    /// The direction the ground moves under the body in the skeleton's frame (horizontal unit vector): the
    /// way the clip's planted foot moves relative to the root, backwards as the body walks forwards.
    pub ground: [f64; 3],
}

/// Whether a foot at `height` (its clip's height range `range`) moving at `velocity` relative to the pelvis
/// (heading frame: left, up, forward) is on the ground while the body moves at `speed` along the forward axis,
/// `sign` saying which way: in the lowest [`LOW`] of its range and moving over the ground at under [`STILL`] of
/// the body's speed. The contacts' one definition, for the planter and for `tools::feet`'s measure.
pub(crate) fn on_ground(
    height: f64,
    (lo, hi): (f64, f64),
    velocity: DVec3,
    (sign, speed): (f64, f64),
) -> bool {
    let over_ground = DVec3::new(velocity.x, 0.0, velocity.z + sign * speed).length();
    height <= lo + LOW * (hi - lo) && over_ground < STILL * speed
}

/// The contacts for the body moving along the heading's forward axis one way or the other, whichever has more
/// (a rig's forward axis may face either way), with that way's sign. `contacts(sign)` gives them for one way.
pub(crate) fn either_way(contacts: impl Fn(f64) -> Vec<Vec<bool>>) -> (f64, Vec<Vec<bool>>) {
    let count = |c: &[Vec<bool>]| c.iter().flatten().filter(|on| **on).count();
    let (ahead, behind) = (contacts(1.0), contacts(-1.0));
    if count(&ahead) >= count(&behind) {
        (1.0, ahead)
    } else {
        (-1.0, behind)
    }
}

/// The bin of [`CYCLE_SAMPLES`] over one clip period that frame `i` of a clip falls in.
fn bin_of(i: usize, frame_time: f64, period: f64) -> usize {
    let c = (i as f64 * frame_time).rem_euclid(period) / period;
    ((c * CYCLE_SAMPLES as f64) as usize).min(CYCLE_SAMPLES - 1)
}

/// The hip, knee and ankle of a leg ending at `end`: the joints around the two longest consecutive bones on
/// the chain from the pelvis down (a toe or a twist bone is shorter than thigh and shin).
fn leg_chain(skeleton: &Skeleton, pelvis: usize, end: usize) -> Option<(usize, usize, usize)> {
    let mut chain = vec![end];
    let mut j = end;
    while let Some(p) = skeleton.joints[j].parent {
        if p == pelvis {
            break;
        }
        chain.push(p);
        j = p;
    }
    chain.reverse();
    let length = |j: usize| DVec3::from(skeleton.joints[j].offset).length();
    // Bone i runs from chain[i]'s parent to chain[i]; thigh and shin are consecutive bones ending at the knee
    // and at the ankle.
    let best = (1..chain.len())
        .max_by(|&a, &b| {
            (length(chain[a - 1]) + length(chain[a]))
                .total_cmp(&(length(chain[b - 1]) + length(chain[b])))
        })
        .filter(|&i| i >= 1)?;
    let (knee, ankle) = (chain[best - 1], chain[best]);
    let hip = skeleton.joints[knee].parent?;
    (length(knee) > 0.0 && length(ankle) > 0.0).then_some((hip, knee, ankle))
}

/// The feet of a clip: each leg effector's chain, its contacts (low and nearly still on the ground, the body
/// moving along the heading one way or the other, as the clip's feet say), folded onto one clip period and
/// ramped, and the leg's delayed driver (`joint_delayed_driver`, from the calibration). Empty for a clip
/// without two feet or whose feet never rest (a hop).
pub fn find_feet(
    analysis: &ClipAnalysis,
    clip: &Clip,
    joint_delayed_driver: &[usize],
) -> Vec<FootContact> {
    let legs = analysis.leg_effectors();
    if legs.len() < 2 || analysis.period <= 0.0 {
        return Vec::new();
    }
    let global = clip.global_positions();
    let speed = analysis.stride_length / analysis.period;
    if global.is_empty() || speed <= 0.0 {
        return Vec::new();
    }
    // On the ground, per leg and frame.
    let (_, contacts) = either_way(|sign| {
        legs.iter()
            .map(|&e| {
                let track = &analysis.effectors[e];
                let range = global
                    .iter()
                    .map(|p| p[track.joint].y)
                    .fold((f64::MAX, f64::MIN), |(l, h), y| (l.min(y), h.max(y)));
                (0..global.len().min(track.velocity.len()))
                    .map(|i| {
                        let height = global[i][track.joint].y;
                        on_ground(height, range, track.velocity[i], (sign, speed))
                    })
                    .collect()
            })
            .collect()
    });
    let root = (0..clip.skeleton.len())
        .find(|&j| clip.skeleton.joints[j].parent.is_none())
        .unwrap_or(0);
    legs.iter()
        .zip(&contacts)
        .filter_map(|(&e, on)| {
            let joint = analysis.effectors[e].joint;
            let (hip, knee, ankle) = leg_chain(&clip.skeleton, analysis.body.pelvis, joint)?;
            let contact = fold(on, analysis.frame_time, analysis.period)?;
            let relative: Vec<DVec3> = global.iter().map(|p| p[joint] - p[root]).collect();
            let track = fold_track(&relative, analysis.frame_time, analysis.period)?;
            // The planted foot's motion under the body, summed over the contact.
            let moved: DVec3 = (0..CYCLE_SAMPLES)
                .map(|b| {
                    let next = DVec3::from(track[(b + 1) % CYCLE_SAMPLES]);
                    (next - DVec3::from(track[b])) * contact[b]
                })
                .sum();
            let ground = DVec3::new(moved.x, 0.0, moved.z).try_normalize()?;
            Some(FootContact {
                hip,
                knee,
                ankle,
                toe: joint,
                delayed_driver: *joint_delayed_driver.get(ankle)?,
                contact,
                ground: [ground.x, 0.0, ground.z],
            })
        })
        .collect()
}

/// A leg's contact frames folded onto one period ([`CYCLE_SAMPLES`] bins: planted where most cycles are),
/// each planted stretch ramped in and out over [`RAMP`]; `None` when the foot never or always rests.
fn fold(on: &[bool], frame_time: f64, period: f64) -> Option<Vec<f64>> {
    let mut hits = vec![0usize; CYCLE_SAMPLES];
    let mut all = vec![0usize; CYCLE_SAMPLES];
    for (i, &o) in on.iter().enumerate() {
        let b = bin_of(i, frame_time, period);
        all[b] += 1;
        hits[b] += usize::from(o);
    }
    let planted: Vec<bool> = (0..CYCLE_SAMPLES)
        .map(|b| all[b] > 0 && 2 * hits[b] > all[b])
        .collect();
    let n = planted.iter().filter(|p| **p).count();
    if n == 0 || n == CYCLE_SAMPLES {
        return None;
    }
    // Each planted bin's distance (in bins, round the period) to the nearest bin in the air.
    let ramp = (RAMP * CYCLE_SAMPLES as f64).max(1.0);
    Some(
        (0..CYCLE_SAMPLES)
            .map(|b| {
                if !planted[b] {
                    return 0.0;
                }
                let d = (1..CYCLE_SAMPLES)
                    .find(|&k| {
                        !planted[(b + k) % CYCLE_SAMPLES]
                            || !planted[(b + CYCLE_SAMPLES - k) % CYCLE_SAMPLES]
                    })
                    .unwrap_or(CYCLE_SAMPLES);
                (d as f64 / ramp).min(1.0)
            })
            .collect(),
    )
}

/// A foot's positions per frame folded onto one period: the mean per bin of [`CYCLE_SAMPLES`], a bin no frame
/// falls in taken from the one before; `None` without frames.
fn fold_track(relative: &[DVec3], frame_time: f64, period: f64) -> Option<Vec<[f64; 3]>> {
    let mut sum = vec![DVec3::ZERO; CYCLE_SAMPLES];
    let mut count = vec![0usize; CYCLE_SAMPLES];
    for (i, p) in relative.iter().enumerate() {
        let b = bin_of(i, frame_time, period);
        sum[b] += *p;
        count[b] += 1;
    }
    let first = (0..CYCLE_SAMPLES).find(|&b| count[b] > 0)?;
    let mut out = vec![[0.0; 3]; CYCLE_SAMPLES];
    let mut last = sum[first] / count[first] as f64;
    for k in 0..CYCLE_SAMPLES {
        let b = (first + k) % CYCLE_SAMPLES;
        if count[b] > 0 {
            last = sum[b] / count[b] as f64;
        }
        out[b] = [last.x, last.y, last.z];
    }
    Some(out)
}

/// A contact weight of the folded table (ramped linearly over [`RAMP`]) eased for the planter: a smooth step,
/// flat at both ends, so that a foot is taken and let go without a kink in its path (the strike and the
/// lift-off trembled with the linear ramp: cc_002_01 planted 0.33% of the body's height against the clip's
/// 0.11%; eased 0.29%).
#[inline]
pub(crate) fn eased(w: f64) -> f64 {
    let w = w.clamp(0.0, 1.0);
    w * w * (3.0 - 2.0 * w)
}

/// A table over one clip period ([`CYCLE_SAMPLES`] values: a contact weight, a speed) at clip time `t`
/// (seconds within `period`), linearly interpolated, round the period; 0 for a table of another size.
#[inline]
pub(crate) fn cycle_at(contact: &[f64], t: f64, period: f64) -> f64 {
    if contact.len() != CYCLE_SAMPLES || period <= 0.0 {
        return 0.0;
    }
    sample_cycle(contact, t / period * CYCLE_SAMPLES as f64)
}

/// Global position and rotation of `joint` and of every joint above it, into `pos`/`rot` (the others left
/// as they were): the chain alone, not the whole skeleton.
fn chain_globals(
    skeleton: &Skeleton,
    pose: &Pose,
    joint: usize,
    pos: &mut [DVec3],
    rot: &mut [DQuat],
) {
    let mut chain = [0usize; 64];
    let (mut n, mut j) = (0, Some(joint));
    while let Some(k) = j {
        if n == chain.len() {
            break;
        }
        chain[n] = k;
        n += 1;
        j = skeleton.joints[k].parent;
    }
    for &k in chain[..n].iter().rev() {
        let t = DVec3::from(pose.translations[k]);
        match skeleton.joints[k].parent {
            Some(p) => {
                pos[k] = pos[p] + rot[p].mul_vec3(t);
                rot[k] = rot[p].mul_quat(pose.rotations[k]);
            }
            None => {
                pos[k] = t;
                rot[k] = pose.rotations[k];
            }
        }
    }
}

/// Two-bone inverse kinematics: turn `hip` and `knee` (local rotations in `pose`) so that `ankle` reaches
/// `target` (in the skeleton's frame; as near as the leg's length allows), bending the knee in the plane it
/// already bends in, the ankle's orientation kept. `pos`/`rot` hold the chain's globals before the change.
fn reach(
    skeleton: &Skeleton,
    pose: &mut Pose,
    leg: &FootContact,
    target: DVec3,
    (pos, rot): (&[DVec3], &[DQuat]),
) {
    let (h, k, a) = (leg.hip, leg.knee, leg.ankle);
    let (ph, pk, pa) = (pos[h], pos[k], pos[a]);
    let (l1, l2) = ((pk - ph).length(), (pa - pk).length());
    if l1 <= 1e-9 || l2 <= 1e-9 {
        return;
    }
    let d = (target - ph)
        .length()
        .clamp((l1 - l2).abs() + 1e-6 * (l1 + l2), (l1 + l2) * 0.9999);
    // The knee: from its angle now to the one that puts the ankle at distance d from the hip.
    let (u, v) = (ph - pk, pa - pk);
    let mut axis = u.cross(v);
    if axis.length_squared() <= 1e-18 * (l1 * l2).powi(2) {
        // A straight leg: bend it about the knee's own sideways axis.
        axis = rot[k].mul_vec3(DVec3::X);
    }
    let Some(axis) = axis.try_normalize() else {
        return;
    };
    let now = u.angle_between(v);
    let want = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2))
        .clamp(-1.0, 1.0)
        .acos();
    let bend = DQuat::from_axis_angle(axis, want - now);
    let pa2 = pk + bend.mul_vec3(v);
    // The hip: swing the leg so that the ankle points at the target.
    let (Some(from), Some(to)) = ((pa2 - ph).try_normalize(), (target - ph).try_normalize()) else {
        return;
    };
    let swing = DQuat::from_rotation_arc(from, to);
    let parent_rot = |j: usize| {
        skeleton.joints[j]
            .parent
            .map_or(DQuat::IDENTITY, |p| rot[p])
    };
    // New locals: L' = (parent's new global)^-1 * (new global). Joints between hip and knee turn with the
    // hip, so the knee's parent's new global is swing * its old one, and the swing cancels.
    pose.rotations[h] = parent_rot(h)
        .conjugate()
        .mul_quat(swing)
        .mul_quat(rot[h])
        .normalize();
    pose.rotations[k] = parent_rot(k)
        .conjugate()
        .mul_quat(bend)
        .mul_quat(rot[k])
        .normalize();
    // The ankle keeps its global orientation: its parent turned by swing * bend.
    let turned = swing.mul_quat(bend).mul_quat(parent_rot(a));
    pose.rotations[a] = turned.conjugate().mul_quat(rot[a]).normalize();
}

/// How far the solver may straighten a leg, as a share of thigh and shin together: near full extension a
/// small move of the foot takes a large turn of the knee, which shows as a snap.
const REACH: f64 = 0.97;

/// The share of `shift` the ankle can move by from `ankle`: all of it, or as much as keeps the leg within
/// [`REACH`] of its length; a leg already straighter than that may close half of what is left to full
/// stretch.
fn within_reach(pos: &[DVec3], leg: &FootContact, ankle: DVec3, shift: DVec3) -> f64 {
    let hip = pos[leg.hip];
    let length = (pos[leg.knee] - hip).length() + (ankle - pos[leg.knee]).length();
    let now = (ankle - hip).length();
    let limit = (REACH * length).max(now + 0.5 * (0.9995 * length - now).max(0.0));
    if (ankle + shift - hip).length() <= limit {
        return 1.0;
    }
    // The largest share of the shift within the limit (bisection: the distance grows along the shift here).
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if (ankle + shift * mid - hip).length() <= limit {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// One leg's state: where its foot is held.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Held {
    at: Option<DVec3>,
}

/// Holds planted feet where they landed. One per controller; no allocation per frame.
#[derive(Clone, Debug)]
pub struct FootPlanter {
    held: Vec<Held>,
    pos: Vec<DVec3>,
    rot: Vec<DQuat>,
}

impl FootPlanter {
    /// A planter for `legs` of a `joints`-joint skeleton, no foot held.
    pub fn new(legs: usize, joints: usize) -> Self {
        FootPlanter {
            held: vec![Held::default(); legs],
            pos: vec![DVec3::ZERO; joints],
            rot: vec![DQuat::IDENTITY; joints],
        }
    }

    /// Hold the feet of `pose` (changed in place). `weights`: each leg's contact weight this frame (0 in the
    /// air .. 1 planted); `travel`: the body's travel since the last frame (clip units along its walking
    /// direction) and `turn` its turn (radians, positive to the left) about the vertical through `pivot` (the
    /// skeleton's frame). A foot's end, once it lands, stays on that spot of the ground: in the skeleton's
    /// frame it moves back by the travel along the leg's ground direction and turns back by the turn; the leg
    /// reaches it by two-bone inverse kinematics, blended by the weight. A leg whose weight is 0 is let go.
    pub fn plant(
        &mut self,
        skeleton: &Skeleton,
        legs: &[FootContact],
        pose: &mut Pose,
        weights: &[f64],
        (travel, turn, pivot): (f64, f64, DVec3),
    ) {
        let undo_turn = DQuat::from_rotation_y(-turn);
        for ((leg, held), &w) in legs.iter().zip(&mut self.held).zip(weights) {
            if w <= 0.0 || leg.toe >= pose.rotations.len() {
                held.at = None;
                continue;
            }
            chain_globals(skeleton, pose, leg.toe, &mut self.pos, &mut self.rot);
            let here = self.pos[leg.toe];
            let at = match held.at {
                Some(p) => {
                    let moved = p + DVec3::from(leg.ground) * travel;
                    let about = DVec3::new(pivot.x, moved.y, pivot.z);
                    about + undo_turn.mul_vec3(moved - about)
                }
                None => here,
            };
            // The height stays the mapping's; the ground position is held. The ankle moves with the foot's end
            // (its orientation, and so the foot's, kept). Out of the leg's reach the foot is dragged as little
            // as the leg needs, and held from there: it slides, it does not snap back to the mapping's.
            let shift = (DVec3::new(at.x, here.y, at.z) - here) * w.min(1.0);
            let share = within_reach(&self.pos, leg, self.pos[leg.ankle], shift);
            held.at = Some(if share < 1.0 {
                here + (at - here) * share
            } else {
                at
            });
            let target = self.pos[leg.ankle] + shift * share;
            reach(skeleton, pose, leg, target, (&self.pos, &self.rot));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::Axis;
    use crate::skeleton::{Channel, Joint};

    /// A leg: pelvis, hip 0.1 to the side, thigh 0.45 down, shin 0.45 down, toe 0.15 ahead.
    fn leg_skeleton() -> Skeleton {
        let joint = |name: &str, parent: Option<usize>, offset: [f64; 3]| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![
                Channel::Rotation(Axis::Z),
                Channel::Rotation(Axis::X),
                Channel::Rotation(Axis::Y),
            ],
            rotation_order: [Axis::Z, Axis::X, Axis::Y],
            end_site: None,
        };
        Skeleton {
            joints: vec![
                joint("pelvis", None, [0.0, 1.0, 0.0]),
                joint("hip", Some(0), [0.1, 0.0, 0.0]),
                joint("knee", Some(1), [0.0, -0.45, 0.0]),
                joint("ankle", Some(2), [0.0, -0.45, 0.0]),
                joint("toe", Some(3), [0.0, -0.05, 0.15]),
            ],
            parent_frame: None,
        }
    }

    fn rest(sk: &Skeleton) -> Pose {
        Pose {
            translations: sk.joints.iter().map(|j| j.offset).collect(),
            rotations: vec![DQuat::IDENTITY; sk.len()],
        }
    }

    /// [`leg_skeleton`]'s leg, always in contact, the ground moving back along -z.
    fn test_leg() -> FootContact {
        FootContact {
            hip: 1,
            knee: 2,
            ankle: 3,
            toe: 3,
            delayed_driver: 0,
            contact: vec![1.0; CYCLE_SAMPLES],
            ground: [0.0, 0.0, -1.0],
        }
    }

    #[test]
    fn the_chain_is_thigh_and_shin_not_the_toe() {
        let sk = leg_skeleton();
        assert_eq!(leg_chain(&sk, 0, 4), Some((1, 2, 3)));
    }

    #[test]
    fn two_bone_ik_reaches_a_target_within_the_legs_length_and_keeps_the_foot_level() {
        let sk = leg_skeleton();
        let leg = test_leg();
        // A slightly bent knee, as a walk's.
        let mut pose = rest(&sk);
        pose.rotations[2] = DQuat::from_rotation_x(0.3);
        for target in [
            DVec3::new(0.1, 0.25, 0.2),
            DVec3::new(0.15, 0.2, -0.25),
            DVec3::new(0.1, 0.4, 0.0),
        ] {
            let mut p = pose.clone();
            let (pos, rot) = crate::skeleton::forward_kinematics(&sk, &p);
            reach(&sk, &mut p, &leg, target, (&pos, &rot));
            let (pos2, rot2) = crate::skeleton::forward_kinematics(&sk, &p);
            assert!(
                (pos2[3] - target).length() < 1e-6,
                "{target} -> {}",
                pos2[3]
            );
            // The ankle's orientation, and so the foot's, is as it was.
            assert!(rot2[3].dot(rot[3]).abs() > 1.0 - 1e-9);
            // Bone lengths kept.
            assert!(((pos2[3] - pos2[2]).length() - 0.45).abs() < 1e-9);
        }
        // Out of reach: the leg straightens towards it.
        let mut p = pose.clone();
        let (pos, rot) = crate::skeleton::forward_kinematics(&sk, &p);
        let far = DVec3::new(0.1, -1.0, 0.3);
        reach(&sk, &mut p, &leg, far, (&pos, &rot));
        let (pos2, _) = crate::skeleton::forward_kinematics(&sk, &p);
        let dir = (pos2[3] - pos2[1]).normalize();
        assert!(dir.dot((far - pos2[1]).normalize()) > 0.9999);
        assert!((pos2[3] - pos2[1]).length() > 0.899);
    }

    #[test]
    fn a_held_foot_stays_on_the_ground_while_the_body_walks_on() {
        let sk = leg_skeleton();
        let leg = test_leg();
        let mut planter = FootPlanter::new(1, sk.len());
        // The mapping drags the foot along with the body (the stance leg not swinging back).
        let mut pose = rest(&sk);
        pose.rotations[2] = DQuat::from_rotation_x(0.6);
        let (pos, _) = crate::skeleton::forward_kinematics(&sk, &pose);
        let landed = pos[3];
        let legs = [leg];
        for frame in 1..=8 {
            let mut p = pose.clone();
            planter.plant(&sk, &legs, &mut p, &[1.0], (0.005, 0.0, DVec3::ZERO));
            let (pos, _) = crate::skeleton::forward_kinematics(&sk, &p);
            // The body walked on 5 mm a frame: the ground, and the held foot, moved back under it.
            let want = landed + DVec3::new(0.0, 0.0, -0.005 * f64::from(frame - 1));
            assert!((pos[3] - want).length() < 1e-6, "frame {frame}: {}", pos[3]);
        }
        // Walking on past what the leg reaches: the foot is dragged along at the leg's stretch, never past
        // full stretch, and never snaps back to where the mapping has it.
        let mut last_z = f64::MAX;
        for frame in 9..=40 {
            let mut p = pose.clone();
            planter.plant(&sk, &legs, &mut p, &[1.0], (0.005, 0.0, DVec3::ZERO));
            let (pos, _) = crate::skeleton::forward_kinematics(&sk, &p);
            assert!((pos[3] - pos[1]).length() < 0.9 * 0.9996, "frame {frame}");
            assert!(
                pos[3].z <= last_z + 1e-6 && pos[3].z < landed.z - 0.03,
                "frame {frame}: {} after {last_z}, landed {}",
                pos[3].z,
                landed.z
            );
            last_z = pos[3].z;
        }
        // Turning left by 0.01 rad a frame about the hip's vertical: the held foot turns back about it.
        let mut turning = FootPlanter::new(1, sk.len());
        let pivot = DVec3::new(0.1, 0.0, 0.0);
        for frame in 0..10 {
            let mut p = pose.clone();
            turning.plant(&sk, &legs, &mut p, &[1.0], (0.0, 0.01, pivot));
            let (pos, _) = crate::skeleton::forward_kinematics(&sk, &p);
            let back = DQuat::from_rotation_y(-0.01 * f64::from(frame));
            let want = DVec3::new(pivot.x, landed.y, pivot.z)
                + back.mul_vec3(landed - DVec3::new(pivot.x, landed.y, pivot.z));
            assert!((pos[3] - want).length() < 1e-6, "frame {frame}: {}", pos[3]);
        }
        // Let go, the foot is the mapping's again.
        let mut p = pose.clone();
        planter.plant(&sk, &legs, &mut p, &[0.0], (0.005, 0.0, DVec3::ZERO));
        assert_eq!(p, pose);
    }

    #[test]
    fn the_planters_weight_eases_in_and_out_of_the_ramp() {
        assert_eq!((eased(0.0), eased(0.5), eased(1.0)), (0.0, 0.5, 1.0));
        assert_eq!(
            (eased(-1.0), eased(2.0), eased(f64::NAN).is_nan()),
            (0.0, 1.0, true)
        );
        // Flat at both ends (no kink where a foot is taken or let go), rising in between.
        let step = 1e-4;
        assert!(eased(step) < 1e-7 && 1.0 - eased(1.0 - step) < 1e-7);
        let mut last = 0.0;
        for i in 1..=100 {
            let w = eased(f64::from(i) / 100.0);
            assert!(w > last);
            last = w;
        }
    }

    #[test]
    fn contacts_fold_onto_the_period_with_ramps() {
        // On the ground for the first 60% of each 1 s cycle, 100 frames a second, three cycles.
        let on: Vec<bool> = (0..300).map(|i| (i % 100) < 60).collect();
        let c = fold(&on, 0.01, 1.0).unwrap();
        assert_eq!(c.len(), CYCLE_SAMPLES);
        let at = |t: f64| cycle_at(&c, t, 1.0);
        assert_eq!(at(0.3), 1.0);
        assert_eq!(at(0.8), 0.0);
        assert!(at(0.01) > 0.0 && at(0.01) < 1.0, "ramped in at the strike");
        assert!(
            at(0.585) > 0.0 && at(0.585) < 1.0,
            "ramped out at the lift-off"
        );
        assert!(fold(&[true; 300], 0.01, 1.0).is_none());
        assert!(fold(&[false; 300], 0.01, 1.0).is_none());
    }
}
