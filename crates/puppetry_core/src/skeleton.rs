//! Skeletons, clips and forward kinematics.

use crate::rotation::{Axis, RotationExt};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// One channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Channel {
    /// Translation along an axis.
    Position(Axis),
    /// Rotation about an axis, degrees.
    Rotation(Axis),
}

impl Channel {
    /// The BVH name (`Xposition`, `Zrotation`, ...).
    pub fn bvh_name(self) -> &'static str {
        match self {
            Channel::Position(Axis::X) => "Xposition",
            Channel::Position(Axis::Y) => "Yposition",
            Channel::Position(Axis::Z) => "Zposition",
            Channel::Rotation(Axis::X) => "Xrotation",
            Channel::Rotation(Axis::Y) => "Yrotation",
            Channel::Rotation(Axis::Z) => "Zrotation",
        }
    }

    /// Parse a BVH channel name (case-insensitive).
    pub fn from_bvh_name(name: &str) -> Option<Channel> {
        let lower = name.to_ascii_lowercase();
        let axis = match lower.as_bytes().first()? {
            b'x' => Axis::X,
            b'y' => Axis::Y,
            b'z' => Axis::Z,
            _ => return None,
        };
        match &lower[1..] {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

/// A joint of a skeleton.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name (unique within the skeleton).
    pub name: String,
    /// Parent joint, `None` for the root.
    pub parent: Option<usize>,
    /// Offset from the parent in the parent's frame (rest translation).
    pub offset: [f64; 3],
    /// BVH channels, in file order (empty for glTF joints).
    pub channels: Vec<Channel>,
    /// Rotation order of the BVH rotation channels (the order they appear in).
    pub rotation_order: [Axis; 3],
    /// Offset of the BVH `End Site`, if the joint has one.
    pub end_site: Option<[f64; 3]>,
}

/// A joint hierarchy. Joints are stored parents first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// The joints, each after its parent.
    pub joints: Vec<Joint>,
    /// The transform of the nodes above the root joint in the file it came from (a glTF `Armature` or
    /// `Z_UP` node), baked into the clip: joint translations are scaled by it and the root joint is in the
    /// scene's frame (Y up), so analysis and export need not know about it. `None`: the identity (BVH, and glTF
    /// files whose skeleton has no transformed ancestor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent_frame: Option<ParentFrame>,
}

/// A similarity transform (uniform scale, rotation, translation), applied as `translation + rotation *
/// (scale * v)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParentFrame {
    /// Translation.
    pub translation: [f64; 3],
    /// Rotation.
    #[serde(with = "crate::rotation::stored_quat")]
    pub rotation: DQuat,
    /// Uniform scale.
    pub scale: f64,
}

impl Skeleton {
    /// Check a skeleton read from a file: one to [`MAX_JOINTS`] joints, each after its parent,
    /// offsets and the parent frame finite and plausible.
    ///
    /// # Errors
    /// The field that is wrong (`joints[3].offset[1]`).
    pub fn validate(&self) -> Result<(), String> {
        use crate::checks::{finite, within};
        let joints = self.len();
        if joints == 0 {
            return Err("joints is empty".into());
        }
        if joints > MAX_JOINTS {
            return Err(format!(
                "joints holds {joints} joints, more than {}",
                MAX_JOINTS
            ));
        }
        for (i, j) in self.joints.iter().enumerate() {
            if j.parent.is_some_and(|p| p >= i) {
                return Err(format!("joints[{i}] ({}) comes before its parent", j.name));
            }
            for (k, v) in j
                .offset
                .iter()
                .chain(j.end_site.iter().flatten())
                .enumerate()
            {
                within(*v, -1e6, 1e6, &format!("joints[{i}].offset[{k}]"))?;
            }
        }
        if let Some(f) = &self.parent_frame {
            for (k, v) in f.translation.iter().enumerate() {
                within(*v, -1e6, 1e6, &format!("parent_frame.translation[{k}]"))?;
            }
            for (k, v) in [f.rotation.w, f.rotation.x, f.rotation.y, f.rotation.z]
                .iter()
                .enumerate()
            {
                finite(*v, &format!("parent_frame.rotation[{k}]"))?;
            }
            within(f.scale, 1e-6, 1e6, "parent_frame.scale")?;
        }
        Ok(())
    }
}

impl ParentFrame {
    /// A joint translation of the baked clip, back in the file's units below the parent nodes: `t / scale`
    /// for every joint but the root.
    pub fn local_translation(&self, t: [f64; 3]) -> [f64; 3] {
        t.map(|c| c / self.scale)
    }

    /// The root joint's baked translation and rotation, back in its parent nodes' frame (what an engine that
    /// keeps those nodes writes to the root joint's local transform).
    pub fn local_root(&self, t: [f64; 3], r: DQuat) -> ([f64; 3], DQuat) {
        let inv = self.rotation.conjugate();
        let d = DVec3::from(t) - DVec3::from(self.translation);
        let v = inv.mul_vec3(d) * (1.0 / self.scale);
        ([v.x, v.y, v.z], inv.mul_quat(r))
    }

    /// The inverse of [`Self::local_root`]: bake a root joint's local translation and rotation.
    pub fn bake_root(&self, t: [f64; 3], r: DQuat) -> ([f64; 3], DQuat) {
        let v = DVec3::from(self.translation) + self.rotation.mul_vec3(DVec3::from(t) * self.scale);
        (
            [v.x, v.y, v.z],
            self.rotation.mul_quat(r).unit_or_identity(),
        )
    }
}

impl Skeleton {
    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Joint `j`'s translation and rotation of a (baked) clip pose, back in the frame of its parent node in
    /// the file: what an engine that keeps the file's nodes writes to the joint's local transform. The same
    /// values for a skeleton without a [`Self::parent_frame`].
    pub fn file_local(&self, j: usize, t: [f64; 3], r: DQuat) -> ([f64; 3], DQuat) {
        match (&self.parent_frame, self.joints[j].parent) {
            (None, _) => (t, r),
            (Some(frame), None) => frame.local_root(t, r),
            (Some(frame), Some(_)) => (frame.local_translation(t), r),
        }
    }

    /// Whether there are no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Index of the joint with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Children of each joint.
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut c = vec![Vec::new(); self.joints.len()];
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(p) = j.parent {
                c[p].push(i);
            }
        }
        c
    }

    /// Joints with no children: the end effectors (feet, hands, head; paws, tail).
    pub fn leaves(&self) -> Vec<usize> {
        self.children()
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_empty())
            .map(|(i, _)| i)
            .collect()
    }

    /// Whether `ancestor` is `joint` or one of its ancestors.
    pub fn is_ancestor(&self, ancestor: usize, mut joint: usize) -> bool {
        loop {
            if joint == ancestor {
                return true;
            }
            match self.joints[joint].parent {
                Some(p) => joint = p,
                None => return false,
            }
        }
    }

    /// Number of BVH channels per frame.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }
}

/// One frame: each joint's local translation and rotation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Local translation of each joint (its offset, unless the clip animates it).
    pub translations: Vec<Vec3Ser>,
    /// Local rotation of each joint.
    #[serde(with = "crate::rotation::stored_quats")]
    pub rotations: Vec<DQuat>,
}

/// A serializable 3-vector.
pub type Vec3Ser = [f64; 3];

/// A motion clip on a skeleton, at a fixed frame rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clip {
    /// Name (file name, or glTF animation name or index).
    pub name: String,
    /// The skeleton.
    pub skeleton: Skeleton,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Frames.
    pub frames: Vec<Pose>,
    /// The BVH channel values the clip was read from, kept so that an unmodified clip writes back exactly.
    #[serde(skip)]
    pub raw_channels: Option<Vec<Vec<f64>>>,
}

impl Clip {
    /// Duration, seconds (frames x frame time: a looping clip's period).
    pub fn duration(&self) -> f64 {
        self.frames.len() as f64 * self.frame_time
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    /// Joint `joint`'s mean local translation over the frames (zero for a clip without frames or without
    /// that joint).
    pub fn mean_translation(&self, joint: usize) -> [f64; 3] {
        let count = self.frames.len().max(1) as f64;
        let mut m = [0.0; 3];
        for f in &self.frames {
            let t = f.translations.get(joint).copied().unwrap_or_default();
            for (mk, t) in m.iter_mut().zip(t) {
                *mk += t / count;
            }
        }
        m
    }

    /// Each joint's mean rotation ([`crate::rotation::mean_rotation`]) and mean translation over the frames:
    /// a neutral stance of the clip (the basis its coordinates are measured from).
    pub fn mean_pose(&self) -> Pose {
        let n = self.skeleton.len();
        Pose {
            rotations: (0..n)
                .map(|j| crate::rotation::mean_rotation(self.frames.iter().map(|f| f.rotations[j])))
                .collect(),
            translations: (0..n).map(|j| self.mean_translation(j)).collect(),
        }
    }

    /// The pose at time `t` (seconds), linearly interpolated; `looping` wraps `t` into the clip.
    pub fn sample(&self, t: f64, looping: bool, out: &mut Pose) {
        let n = self.frames.len();
        if n == 0 {
            return;
        }
        let f = t / self.frame_time;
        let (a, b, u) = if looping {
            crate::signal::circular_index(f, n)
        } else {
            crate::signal::clamped_index(f, n)
        };
        let (pa, pb) = (&self.frames[a], &self.frames[b]);
        out.translations.resize(pa.translations.len(), [0.0; 3]);
        out.rotations.resize(pa.rotations.len(), DQuat::IDENTITY);
        for j in 0..pa.rotations.len() {
            for k in 0..3 {
                out.translations[j][k] =
                    pa.translations[j][k] + (pb.translations[j][k] - pa.translations[j][k]) * u;
            }
            out.rotations[j] = pa.rotations[j].slerp(pb.rotations[j], u);
        }
    }

    /// Global joint positions of every frame.
    pub fn global_positions(&self) -> Vec<Vec<DVec3>> {
        self.frames
            .iter()
            .map(|p| forward_kinematics(&self.skeleton, p).0)
            .collect()
    }

    /// Resample to `fps` frames per second (linear translation, slerp rotation).
    pub fn resampled(&self, fps: f64) -> Clip {
        let frame_time = 1.0 / fps;
        let n = ((self.duration() / frame_time).round() as usize).max(1);
        let mut frames = Vec::with_capacity(n);
        let mut pose = self.frames[0].clone();
        for i in 0..n {
            self.sample(i as f64 * frame_time, true, &mut pose);
            frames.push(pose.clone());
        }
        Clip {
            name: self.name.clone(),
            skeleton: self.skeleton.clone(),
            frame_time,
            frames,
            raw_channels: None,
        }
    }
}

/// Global positions and rotations of each joint in a pose.
pub fn forward_kinematics(skeleton: &Skeleton, pose: &Pose) -> (Vec<DVec3>, Vec<DQuat>) {
    let n = skeleton.joints.len();
    let mut pos = vec![DVec3::ZERO; n];
    let mut rot = vec![DQuat::IDENTITY; n];
    forward_kinematics_into(skeleton, pose, &mut pos, &mut rot);
    (pos, rot)
}

/// [`forward_kinematics`] into caller-owned buffers (no allocation).
pub fn forward_kinematics_into(
    skeleton: &Skeleton,
    pose: &Pose,
    pos: &mut [DVec3],
    rot: &mut [DQuat],
) {
    for (i, j) in skeleton.joints.iter().enumerate() {
        let t = DVec3::from(pose.translations[i]);
        match j.parent {
            None => {
                pos[i] = t;
                rot[i] = pose.rotations[i];
            }
            Some(p) => {
                pos[i] = pos[p] + rot[p].mul_vec3(t);
                rot[i] = rot[p].mul_quat(pose.rotations[i]);
            }
        }
    }
}

/// The sum over joints of the angle between their rotations in frames `a` and `b` of a clip, radians.
pub(crate) fn rotation_change(clip: &Clip, a: usize, b: usize) -> f64 {
    use crate::rotation::RotationExt;
    clip.frames[a]
        .rotations
        .iter()
        .zip(&clip.frames[b].rotations)
        .map(|(p, q)| p.conjugate().mul_quat(*q).rotation_angle())
        .sum()
}

/// Most joints a skeleton may have (a BVH or glTF file, a calibration): far above any rig, small enough that
/// a hostile file cannot make the importers allocate without bound.
pub const MAX_JOINTS: usize = 1024;
