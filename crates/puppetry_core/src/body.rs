//! Finding the body in a rig, whatever the file did with it: which way is up, the pelvis, the joints above it
//! that carry the travel, and which leaves end a limb.
//!
//! Files put the body in many places. The pelvis may be the file's root (CMU), hang below a static reference
//! joint at the floor (MotionBuilder and Unreal exports, every joint with 6 channels), or below a floor root
//! that carries the travel (Character Creator). Game rigs animate feet by translation beside the legs
//! (RobotExpressive). Rigs carry dozens of leaves (toes, fingers, twist and helper bones) of which only a few
//! end a limb. This module finds what the analysis needs without hand preparation:
//!
//! - **Up** ([`detect_up`], BVH only; glTF is Y-up by its specification and its armature nodes are baked on
//!   import): among the axes along which the leaves spread nearly as far as along the longest (excluding the
//!   axis the body travels along), the one at one end of which most leaves gather (the feet; a quadruped
//!   standing in place is longer than it is tall), signed so that end is down. BVH is Y-up by convention: a
//!   file whose vertical axis is found to be Y is taken as +Y-up (never flipped), and another axis is taken
//!   over a Y that competes (not the travel axis, nearly as long) only when its end gathers at least as many
//!   leaves as Y's ends. A Z-up file is turned Y-up by baking a rotation
//!   into [`Skeleton::parent_frame`](crate::Skeleton::parent_frame) ([`bake_up`]).
//! - **Pelvis**: the lowest common ancestor of the leaves near the floor (the feet), in the mean pose; or,
//!   where that joint holds only the legs, its first ancestor that also holds the upper body.
//! - **Chain**: the joints from the file's root down to the pelvis. Their horizontal translation is travel (the
//!   controller's locomotion, not a coordinate); their vertical translation is the body's bob.
//! - **Travel joint**: the topmost joint of the chain whose translation moves; where the travel is written.
//! - **Effectors**: leaves that end a limb. A leaf that branches off beside a chain more than twice as long
//!   (a twist bone beside the leg, a toe helper beside the toes, a head beside the arms at the chest) is not
//!   an end effector when it is also shorter than a quarter of the body's height; its joints follow the joint
//!   they hang from.

use crate::rotation::RotationExt;
use crate::skeleton::{Clip, ParentFrame, forward_kinematics};
use glam::{DQuat, DVec3};

/// Leaves whose mean height is within this fraction of the body's height above the lowest leaf are feet.
pub const FOOT_BAND: f64 = 0.15;
/// A leaf branching off at a joint with a chain shorter than this fraction of that joint's longest chain is a
/// side branch, not an end effector.
pub const SIDE_BRANCH_RATIO: f64 = 0.5;

/// ... and shorter than this fraction of the body's height (a leg beside an arm is not a side branch).
pub const SIDE_BRANCH_SIZE: f64 = 0.25;

/// Where the body is in a rig.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// The pelvis: the joint whose subtree holds the legs. Effector motion is measured relative to it.
    pub pelvis: usize,
    /// The joints from the file's root down to the pelvis, root first.
    pub chain: Vec<usize>,
    /// The topmost joint of [`Self::chain`] whose translation moves in the clip (the pelvis when none does):
    /// the joint that locomotion moves.
    pub travel_joint: usize,
    /// Per joint, which local translation components are horizontal travel (chain joints only).
    pub travel_axes: Vec<[bool; 3]>,
    /// Leaves that end a limb, in joint order.
    pub effectors: Vec<usize>,
    /// Height of the body in the mean pose (highest joint above the lowest), clip units: the scale of
    /// unit-free thresholds.
    pub size: f64,
}

impl Body {
    /// Find the body of a Y-up clip.
    pub fn find(clip: &Clip) -> Body {
        let sk = &clip.skeleton;
        let n = sk.len();
        let frames = clip.frames.len().max(1);
        // Mean global positions over the clip.
        let mut mean = vec![DVec3::ZERO; n];
        for pose in &clip.frames {
            let (pos, _) = forward_kinematics(sk, pose);
            for (m, p) in mean.iter_mut().zip(pos) {
                *m += p * (1.0 / frames as f64);
            }
        }
        let leaves = sk.leaves();
        let (lo, hi) = mean.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
        let size = if n > 0 && hi > lo { hi - lo } else { 1.0 };
        let lowest_leaf = leaves.iter().map(|&j| mean[j].y).fold(f64::MAX, f64::min);
        let feet: Vec<usize> = leaves
            .iter()
            .copied()
            .filter(|&j| mean[j].y <= lowest_leaf + FOOT_BAND * size)
            .collect();
        let mut pelvis = lowest_common_ancestor(clip, &feet).unwrap_or(0);
        // A single foot (or feet on one chain) names a leg joint: go up to the first joint that branches. A
        // joint that holds only the legs (a Character Creator `Pelvis` beside its `Waist`) is not the body's
        // root: go up to the joint that also holds the upper body (at least half of the skeleton).
        let children = sk.children();
        let mut subtree = vec![1usize; n];
        for j in (0..n).rev() {
            if let Some(p) = sk.joints[j].parent {
                subtree[p] += subtree[j];
            }
        }
        while children[pelvis].len() < 2 || 2 * subtree[pelvis] < n {
            match sk.joints[pelvis].parent {
                Some(p) => pelvis = p,
                None => break,
            }
        }
        let mut chain = vec![pelvis];
        while let Some(p) = sk.joints[*chain.last().unwrap_or(&0)].parent {
            chain.push(p);
        }
        chain.reverse();

        // Which chain joints move by translation, and which of their axes are horizontal.
        let moves = |j: usize, k: usize| {
            let (mut a, mut b) = (f64::MAX, f64::MIN);
            for f in &clip.frames {
                a = a.min(f.translations[j][k]);
                b = b.max(f.translations[j][k]);
            }
            b - a > 1e-4 * size
        };
        let mut travel_axes = vec![[false; 3]; n];
        let mut travel_joint = None;
        for &j in &chain {
            let parent_rot = parent_mean_rotation(clip, j);
            for (k, axis) in travel_axes[j].iter_mut().enumerate() {
                let mut e = [0.0; 3];
                e[k] = 1.0;
                let world = parent_rot.mul_vec3(DVec3::from(e));
                *axis = world.y.abs() < 0.7;
            }
            if travel_joint.is_none() && (0..3).any(|k| moves(j, k)) {
                travel_joint = Some(j);
            }
        }
        let travel_joint = travel_joint.unwrap_or(pelvis);

        let effectors = limb_ends(clip, pelvis, &children, size);
        Body {
            pelvis,
            chain,
            travel_joint,
            travel_axes,
            effectors,
            size,
        }
    }

    /// Whether `joint` is on the chain from the file's root to the pelvis.
    pub fn on_chain(&self, joint: usize) -> bool {
        self.chain.contains(&joint)
    }
}

/// The mean world rotation of a joint's parent over the clip (identity for a root joint).
fn parent_mean_rotation(clip: &Clip, joint: usize) -> DQuat {
    let Some(p) = clip.skeleton.joints[joint].parent else {
        return DQuat::IDENTITY;
    };
    let rots = clip
        .frames
        .iter()
        .map(|pose| forward_kinematics(&clip.skeleton, pose).1[p]);
    crate::rotation::mean_rotation(rots)
}

/// The deepest joint that is an ancestor of (or equal to) every joint in `joints`.
fn lowest_common_ancestor(clip: &Clip, joints: &[usize]) -> Option<usize> {
    let sk = &clip.skeleton;
    let path = |mut j: usize| {
        let mut v = vec![j];
        while let Some(p) = sk.joints[j].parent {
            v.push(p);
            j = p;
        }
        v.reverse();
        v
    };
    let mut common = path(*joints.first()?);
    for &j in &joints[1..] {
        let p = path(j);
        let keep = common.iter().zip(&p).take_while(|(a, b)| a == b).count();
        common.truncate(keep);
    }
    common.last().copied()
}

/// The leaves below the pelvis that end a limb (see the module docs).
fn limb_ends(clip: &Clip, pelvis: usize, children: &[Vec<usize>], size: f64) -> Vec<usize> {
    let sk = &clip.skeleton;
    let n = sk.len();
    let len = |v: [f64; 3]| DVec3::from(v).length();
    // Distance of each joint from the root along the skeleton, leaves including their end site.
    let mut dist = vec![0.0; n];
    for (j, joint) in sk.joints.iter().enumerate() {
        dist[j] = joint.parent.map_or(0.0, |p| dist[p] + len(joint.offset));
    }
    let reach: Vec<f64> = (0..n)
        .map(|j| dist[j] + sk.joints[j].end_site.map_or(0.0, len))
        .collect();
    // Longest reach below each joint.
    let mut longest = reach.clone();
    for j in (0..n).rev() {
        if let Some(p) = sk.joints[j].parent {
            longest[p] = longest[p].max(longest[j]);
        }
    }
    let mut out = Vec::new();
    for j in 0..n {
        if !children[j].is_empty() || j == pelvis || !sk.is_ancestor(pelvis, j) {
            continue;
        }
        let mut side = false;
        let mut a = sk.joints[j].parent;
        while let Some(p) = a {
            if p == pelvis {
                break;
            }
            let branch = reach[j] - dist[p];
            if branch < SIDE_BRANCH_RATIO * (longest[p] - dist[p])
                && branch < SIDE_BRANCH_SIZE * size
            {
                side = true;
                break;
            }
            a = sk.joints[p].parent;
        }
        if !side {
            out.push(j);
        }
    }
    if out.is_empty() {
        // A skeleton of one chain: its leaf.
        out = sk.leaves();
    }
    out
}

/// The file's up direction of a clip, as a unit vector along one of its axes (see the module docs). Only
/// meaningful for files without an up convention of their own (BVH).
pub fn detect_up(clip: &Clip) -> DVec3 {
    let sk = &clip.skeleton;
    let (Some(first), Some(last)) = (clip.frames.first(), clip.frames.last()) else {
        return DVec3::new(0.0, 1.0, 0.0);
    };
    let (p0, _) = forward_kinematics(sk, first);
    let (p1, _) = forward_kinematics(sk, last);
    let axis = |v: DVec3, k: usize| [v.x, v.y, v.z][k];
    // The body's extent: its leaves (feet, hands, head), not a static reference joint left at the origin.
    let leaves = sk.leaves();
    let extent = |k: usize| {
        let (lo, hi) = leaves.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &j| {
            (lo.min(axis(p0[j], k)), hi.max(axis(p0[j], k)))
        });
        hi - lo
    };
    // The axis along which the body's centroid travels most is horizontal.
    let centroid = |p: &[DVec3]| p.iter().sum::<DVec3>() / p.len().max(1) as f64;
    let (c0, c1) = (centroid(&p0), centroid(&p1));
    let travel: Vec<f64> = (0..3).map(|k| (axis(c1, k) - axis(c0, k)).abs()).collect();
    let extents: Vec<f64> = (0..3).map(extent).collect();
    let along = (0..3)
        .max_by(|&a, &b| travel[a].total_cmp(&travel[b]))
        .unwrap_or(2);
    let travels = travel[along] > 0.5 * extents.iter().cloned().fold(0.0, f64::max);
    // Per axis: how many leaves gather within the foot band of its lower and of its upper end.
    let gathered = |k: usize| {
        let (lo, hi) = leaves.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &j| {
            (lo.min(axis(p0[j], k)), hi.max(axis(p0[j], k)))
        });
        let band = FOOT_BAND * (hi - lo);
        let near_lo = leaves
            .iter()
            .filter(|&&j| axis(p0[j], k) <= lo + band)
            .count();
        let near_hi = leaves
            .iter()
            .filter(|&&j| axis(p0[j], k) >= hi - band)
            .count();
        (near_lo, near_hi)
    };
    // Among the axes nearly as long as the longest (a quadruped standing in place is longer than tall), the one
    // whose leaves gather most at one end (the feet) is vertical; then the longest.
    let candidates: Vec<usize> = (0..3).filter(|&k| !(travels && k == along)).collect();
    let longest = candidates.iter().map(|&k| extents[k]).fold(0.0, f64::max);
    let k = candidates
        .iter()
        .copied()
        .filter(|&k| extents[k] >= 0.5 * longest)
        .max_by(|&a, &b| {
            let (ga, gb) = (gathered(a), gathered(b));
            ga.0.max(ga.1)
                .cmp(&gb.0.max(gb.1))
                .then(extents[a].total_cmp(&extents[b]))
        })
        .unwrap_or(1);
    // BVH is Y-up by convention: a file is taken for Y-up when Y is the vertical axis found, whatever the sign
    // (raised arms gather leaves at the top of a pose), and for another axis only when that one gathers at
    // least as many leaves at one end as Y does.
    let (near_lo, near_hi) = gathered(k);
    let y_competes = candidates.contains(&1) && extents[1] >= 0.5 * longest;
    let (y_lo, y_hi) = gathered(1);
    if k == 1 || (y_competes && near_lo.max(near_hi) < y_lo.max(y_hi)) {
        return DVec3::new(0.0, 1.0, 0.0);
    }
    // Sign: the end where more leaves gather (feet, toes) is down.
    let sign = if near_hi > near_lo { -1.0 } else { 1.0 };
    let mut e = [0.0; 3];
    e[k] = sign;
    DVec3::from(e)
}

/// Turn a clip whose up direction is `up` Y-up, by baking the rotation into [`Skeleton::parent_frame`](crate::Skeleton::parent_frame) (as
/// glTF armature nodes are baked). Returns whether anything changed.
pub fn bake_up(clip: &mut Clip, up: DVec3) -> bool {
    let y = DVec3::new(0.0, 1.0, 0.0);
    if up.dot(y) > 1.0 - 1e-9 {
        return false;
    }
    // The shortest rotation taking `up` to +Y (half-way vector; a flip about X when opposite).
    let rotation = if up.dot(y) < -1.0 + 1e-9 {
        DQuat::from_axis_angle(DVec3::new(1.0, 0.0, 0.0), std::f64::consts::PI)
    } else {
        let h = up + y;
        let h = h * (1.0 / h.length());
        let c = up.cross(h);
        DQuat::from_xyzw(c.x, c.y, c.z, up.dot(h)).unit_or_identity()
    };
    let frame = ParentFrame {
        translation: [0.0; 3],
        rotation,
        scale: 1.0,
    };
    for (j, joint) in clip.skeleton.joints.iter_mut().enumerate() {
        if joint.parent.is_none() {
            joint.offset = frame.bake_root(joint.offset, DQuat::IDENTITY).0;
            for pose in &mut clip.frames {
                (pose.translations[j], pose.rotations[j]) =
                    frame.bake_root(pose.translations[j], pose.rotations[j]);
            }
        }
    }
    clip.skeleton.parent_frame = Some(match clip.skeleton.parent_frame {
        None => frame,
        Some(old) => ParentFrame {
            translation: {
                let v = frame.rotation.mul_vec3(DVec3::from(old.translation));
                [v.x, v.y, v.z]
            },
            rotation: frame.rotation.mul_quat(old.rotation).unit_or_identity(),
            scale: old.scale,
        },
    });
    clip.raw_channels = None;
    true
}

/// Whether a clip's first frame is a reference pose (a T-pose before the motion starts): its change into
/// frame 1 is far larger than any other step between consecutive frames.
pub fn first_frame_is_reference(clip: &Clip) -> bool {
    let n = clip.frames.len();
    if n < 10 {
        return false;
    }
    let step = |a: usize, b: usize| crate::skeleton::rotation_change(clip, a, b);
    let mut steps: Vec<f64> = (1..n - 1).map(|i| step(i, i + 1)).collect();
    steps.sort_by(f64::total_cmp);
    let largest = steps[steps.len() - 1];
    let median = steps[steps.len() / 2];
    let first = step(0, 1);
    // At least 20 degrees summed over the joints, and 10 times the median and 3 times any other step.
    first > 20f64.to_radians() && first > 10.0 * median && first > 3.0 * largest
}
