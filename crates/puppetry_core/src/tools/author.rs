//! The project's own robot characters and their authored clips (the paper: reference motion may come from
//! motion capture or from modelling software; these are authored here, procedurally, and saved as BVH in
//! `assets/clips/` by `puppetry author`).
//!
//! Units are metres, y up, walking along +z. Every clip is one seamless cycle.

use crate::rotation::{Axis, RotationExt};
use crate::skeleton::{Channel, Clip, Joint, Pose, Skeleton};
use glam::DQuat;
use std::f64::consts::TAU;

const ZYX: [Axis; 3] = [Axis::Z, Axis::Y, Axis::X];

fn joint(name: &str, parent: Option<usize>, offset: [f64; 3], end: Option<[f64; 3]>) -> Joint {
    let mut channels = Vec::new();
    if parent.is_none() {
        channels.extend([
            Channel::Position(Axis::X),
            Channel::Position(Axis::Y),
            Channel::Position(Axis::Z),
        ]);
    }
    channels.extend([
        Channel::Rotation(Axis::Z),
        Channel::Rotation(Axis::Y),
        Channel::Rotation(Axis::X),
    ]);
    Joint {
        name: name.into(),
        parent,
        offset,
        channels,
        rotation_order: ZYX,
        end_site: end,
    }
}

/// A skeleton being authored: the root first, then each joint below a parent added before it.
struct Bones(Vec<Joint>);

impl Bones {
    /// Add a joint below `parent`; its index.
    fn add(&mut self, name: &str, parent: usize, offset: [f64; 3], end: Option<[f64; 3]>) -> usize {
        self.0.push(joint(name, Some(parent), offset, end));
        self.0.len() - 1
    }

    fn skeleton(self) -> Skeleton {
        Skeleton {
            joints: self.0,
            parent_frame: None,
        }
    }
}

/// The biped robot: hips, spine, chest, head; arms; legs with feet and toes. 17 joints.
pub fn biped_skeleton() -> Skeleton {
    let mut b = Bones(vec![joint("Hips", None, [0.0, 0.95, 0.0], None)]);
    let spine = b.add("Spine", 0, [0.0, 0.12, 0.0], None);
    let chest = b.add("Chest", spine, [0.0, 0.22, 0.0], None);
    b.add("Head", chest, [0.0, 0.25, 0.0], Some([0.0, 0.2, 0.0]));
    for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
        let upper = b.add(
            &format!("{side}UpperArm"),
            chest,
            [0.2 * x, 0.18, 0.0],
            None,
        );
        let lower = b.add(&format!("{side}LowerArm"), upper, [0.0, -0.28, 0.0], None);
        b.add(
            &format!("{side}Hand"),
            lower,
            [0.0, -0.26, 0.0],
            Some([0.0, -0.08, 0.0]),
        );
    }
    for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
        let thigh = b.add(&format!("{side}Thigh"), 0, [0.1 * x, -0.05, 0.0], None);
        let shin = b.add(&format!("{side}Shin"), thigh, [0.0, -0.42, 0.0], None);
        let foot = b.add(&format!("{side}Foot"), shin, [0.0, -0.42, 0.0], None);
        b.add(
            &format!("{side}Toe"),
            foot,
            [0.0, -0.05, 0.12],
            Some([0.0, 0.0, 0.05]),
        );
    }
    b.skeleton()
}

/// The quadruped robot: body, neck, head, tail, four legs (upper, lower, paw). 17 joints.
pub fn quadruped_skeleton() -> Skeleton {
    let mut b = Bones(vec![joint("Body", None, [0.0, 0.55, 0.0], None)]);
    let neck = b.add("Neck", 0, [0.0, 0.08, 0.35], None);
    b.add("Head", neck, [0.0, 0.15, 0.1], Some([0.0, 0.0, 0.18]));
    b.add("Tail", 0, [0.0, 0.05, -0.38], Some([0.0, 0.1, -0.3]));
    for (end, z) in [("Front", 0.3), ("Hind", -0.3)] {
        for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
            let upper = b.add(&format!("{side}{end}Upper"), 0, [0.12 * x, -0.05, z], None);
            let lower = b.add(&format!("{side}{end}Lower"), upper, [0.0, -0.25, 0.0], None);
            b.add(
                &format!("{side}{end}Paw"),
                lower,
                [0.0, -0.24, 0.0],
                Some([0.0, -0.02, 0.06]),
            );
        }
    }
    b.skeleton()
}

fn rest_pose(sk: &Skeleton) -> Pose {
    Pose {
        translations: sk.joints.iter().map(|j| j.offset).collect(),
        rotations: vec![DQuat::IDENTITY; sk.len()],
    }
}

fn rot_x(deg: f64) -> DQuat {
    DQuat::from_bvh_euler(ZYX, [0.0, 0.0, deg])
}

/// Leg joint angles (hip pitch, knee bend, ankle pitch) at gait phase `p` (0..1; 0 = heel strike, leg
/// forward). Stance is the first 60%.
fn leg(p: f64) -> (f64, f64, f64) {
    let p = p.rem_euclid(1.0);
    // Hip: forward (negative x-rotation swings the leg forward) at heel strike, back at toe-off.
    let hip = -25.0 * (TAU * p).cos();
    // Knee: a small bend in loading response, a large bend in swing.
    let knee =
        12.0 * (-((p - 0.12) / 0.09).powi(2)).exp() + 60.0 * (-((p - 0.72) / 0.14).powi(2)).exp();
    let ankle = -10.0 * (TAU * (p - 0.1)).sin();
    (hip, knee, ankle)
}

fn frames(cycle: f64, fps: f64) -> usize {
    (cycle * fps).round() as usize
}

/// The biped's walk: 1.0 s per cycle, 1.2 m per stride; arms counter-swing; the chest pitches and the hips
/// bob twice per cycle (half-cycle coordinates).
pub fn biped_walk(fps: f64) -> Clip {
    let sk = biped_skeleton();
    let (cycle, stride) = (1.0, 1.2);
    let n = frames(cycle, fps);
    let find = |name: &str| sk.find(name).unwrap_or(0);
    let mut out = Vec::with_capacity(n);
    for f in 0..n {
        let p = f as f64 / n as f64;
        let mut pose = rest_pose(&sk);
        pose.translations[0][1] = 0.95 + 0.025 * (2.0 * TAU * p).cos();
        pose.translations[0][2] = stride * p;
        pose.rotations[0] = DQuat::from_bvh_euler(ZYX, [0.0, 5.0 * (TAU * p).sin(), 0.0]);
        pose.rotations[find("Chest")] = DQuat::from_bvh_euler(
            ZYX,
            [0.0, -8.0 * (TAU * p).sin(), 3.0 * (2.0 * TAU * p).cos()],
        );
        pose.rotations[find("Head")] = rot_x(-2.0 * (2.0 * TAU * p).cos());
        for (side, phase) in [("Left", 0.0), ("Right", 0.5)] {
            let (hip, knee, ankle) = leg(p + phase);
            pose.rotations[find(&format!("{side}Thigh"))] = rot_x(hip);
            pose.rotations[find(&format!("{side}Shin"))] = rot_x(knee);
            pose.rotations[find(&format!("{side}Foot"))] = rot_x(ankle);
            // Arms swing with the opposite leg.
            let arm = 20.0 * (TAU * (p + phase)).cos();
            pose.rotations[find(&format!("{side}UpperArm"))] = rot_x(arm);
            pose.rotations[find(&format!("{side}LowerArm"))] =
                rot_x(-15.0 - 10.0 * (TAU * (p + phase)).cos());
        }
        out.push(pose);
    }
    clip("robot_walk", sk, fps, out)
}

/// The biped's hop: both legs together, 0.8 s per hop, 0.1 m off the ground.
pub fn biped_hop(fps: f64) -> Clip {
    let sk = biped_skeleton();
    let n = frames(0.8, fps);
    let find = |name: &str| sk.find(name).unwrap_or(0);
    let mut out = Vec::with_capacity(n);
    for f in 0..n {
        let p = f as f64 / n as f64;
        let air = (std::f64::consts::PI * p).sin().powi(2);
        let crouch = 1.0 - air;
        let mut pose = rest_pose(&sk);
        pose.translations[0][1] = 0.95 - 0.12 * crouch + 0.1 * air;
        for side in ["Left", "Right"] {
            pose.rotations[find(&format!("{side}Thigh"))] = rot_x(-35.0 * crouch);
            pose.rotations[find(&format!("{side}Shin"))] = rot_x(70.0 * crouch);
            pose.rotations[find(&format!("{side}Foot"))] = rot_x(-35.0 * crouch + 20.0 * air);
            pose.rotations[find(&format!("{side}UpperArm"))] = rot_x(-40.0 * air + 20.0 * crouch);
        }
        pose.rotations[find("Chest")] = rot_x(15.0 * crouch);
        out.push(pose);
    }
    clip("robot_hop", sk, fps, out)
}

/// The quadruped's trot: diagonal pairs together, the front leg of each pair 0.2 cycle behind its hind leg
/// (a phase shift, as in the paper's trotting dog), 0.6 s per cycle, 0.9 m per stride.
pub fn quadruped_trot(fps: f64) -> Clip {
    let sk = quadruped_skeleton();
    let (cycle, stride) = (0.6, 0.9);
    let n = frames(cycle, fps);
    let find = |name: &str| sk.find(name).unwrap_or(0);
    let mut out = Vec::with_capacity(n);
    for f in 0..n {
        let p = f as f64 / n as f64;
        let mut pose = rest_pose(&sk);
        pose.translations[0][1] = 0.55 + 0.015 * (2.0 * TAU * p).cos();
        pose.translations[0][2] = stride * p;
        pose.rotations[find("Tail")] = rot_x(10.0 * (2.0 * TAU * p).sin());
        pose.rotations[find("Neck")] = rot_x(4.0 * (2.0 * TAU * p).cos());
        // Left hind and right front are a pair; the front leg lags its hind leg by 0.08 cycle.
        for (name, phase) in [
            ("LeftHind", 0.0),
            ("RightFront", 0.08),
            ("RightHind", 0.5),
            ("LeftFront", 0.58),
        ] {
            let q = (p - phase).rem_euclid(1.0);
            let swing = -28.0 * (TAU * q).cos();
            let bend = 55.0 * (-((q - 0.7) / 0.12).powi(2)).exp();
            let front = name.contains("Front");
            pose.rotations[find(&format!("{name}Upper"))] = rot_x(swing);
            pose.rotations[find(&format!("{name}Lower"))] = rot_x(if front { -bend } else { bend });
        }
        out.push(pose);
    }
    clip("quadruped_trot", sk, fps, out)
}

fn clip(name: &str, skeleton: Skeleton, fps: f64, frames: Vec<Pose>) -> Clip {
    Clip {
        name: name.into(),
        skeleton,
        frame_time: 1.0 / fps,
        frames,
        raw_channels: None,
    }
}

/// A raw take of many cycles made from a loop: `one` played `times` times and a half more, its root carried on
/// by the loop's travel each time (`travel_joint`, the joint that carries the body; the horizontal axes), so
/// that it walks on and does not loop. For the loop-length choice's tests and benchmark.
pub fn walked_on(one: &Clip, travel_joint: usize, times: usize) -> Clip {
    let n = one.frames.len();
    let mut take = one.clone();
    take.frames.clear();
    take.raw_channels = None;
    if n < 2 {
        return take;
    }
    let (first, last) = (&one.frames[0].translations, &one.frames[n - 1].translations);
    // The travel of one pass: the first frame to the last, and one more frame's step to the seam.
    let step =
        |k: usize| (last[travel_joint][k] - first[travel_joint][k]) * n as f64 / (n - 1) as f64;
    for pass in 0..=times {
        let frames = if pass == times { n / 2 } else { n };
        for f in &one.frames[..frames] {
            let mut pose = f.clone();
            for k in [0, 2] {
                pose.translations[travel_joint][k] += step(k) * pass as f64;
            }
            take.frames.push(pose);
        }
    }
    take
}

/// Every authored clip, by file name.
pub fn all_clips(fps: f64) -> Vec<(&'static str, Clip)> {
    vec![
        ("robot_walk.bvh", biped_walk(fps)),
        ("robot_hop.bvh", biped_hop(fps)),
        ("quadruped_trot.bvh", quadruped_trot(fps)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The BVH files in `assets/clips/` are what `puppetry author` writes (regenerate them after changing a clip).
    #[test]
    fn the_committed_clips_are_up_to_date() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
        for (file, clip) in all_clips(60.0) {
            let text = std::fs::read_to_string(dir.join(file)).unwrap_or_default();
            assert_eq!(
                text,
                crate::bvh::write_bvh(&clip),
                "assets/clips/{file} is stale: run `cargo run -p puppetry_core --bin puppetry -- author --out-dir assets/clips`"
            );
            let back = crate::bvh::parse_bvh(&text, file, Default::default()).unwrap();
            assert_eq!(back.frames.len(), clip.frames.len());
            assert!(crate::analysis::clip_loops(&back), "{file} does not loop");
        }
    }
}
