//! glTF import of skinned characters and their clips (no Bevy): the skin's joints become the skeleton, each
//! animation a clip resampled at a fixed rate. Clips are chosen by name or by index (some files, such as
//! CesiumMan, have unnamed clips).

use crate::rotation::RotationExt;
use crate::skeleton::{Clip, Joint, ParentFrame, Pose, Skeleton};
pub use checks::check_buffer_uri;
use checks::{check_animation_indices, check_channel, check_glb};
use glam::{DMat4, DQuat};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

mod checks;

/// Why a glTF file or clip could not be used.
#[derive(Debug, Error, PartialEq)]
pub enum GltfError {
    /// The file could not be read or parsed.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What was wrong.
        message: String,
    },
    /// The file has no skin.
    #[error("{path}: no skinned mesh (skin) found; puppetry needs a character with a skeleton")]
    NoSkin {
        /// The file.
        path: String,
    },
    /// The requested clip does not exist.
    #[error("{path}: no animation {wanted}; it has {available}")]
    NoClip {
        /// The file.
        path: String,
        /// What was asked for.
        wanted: String,
        /// The clips there are.
        available: String,
    },
    /// The clip animates none of the skin's joints.
    #[error("{path}: animation {clip} animates none of the skeleton's joints")]
    EmptyClip {
        /// The file.
        path: String,
        /// The clip.
        clip: String,
    },
}

/// Which clip of a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClipSelector {
    /// By name.
    Name(String),
    /// By index (0-based).
    Index(usize),
}

impl ClipSelector {
    /// `"Walk"` selects by name, `"0"` by index.
    pub fn parse(s: &str) -> ClipSelector {
        match s.parse::<usize>() {
            Ok(i) => ClipSelector::Index(i),
            Err(_) => ClipSelector::Name(s.to_owned()),
        }
    }
}

/// The names of a file's animations (`#INDEX` for unnamed ones).
///
/// # Errors
/// When the file cannot be read.
pub fn gltf_clip_names(path: impl AsRef<Path>) -> Result<Vec<String>, GltfError> {
    let (doc, _) = open(path.as_ref())?;
    Ok(clip_names(&doc))
}

/// The URIs of the external buffers a `.gltf` file needs (none for a `.glb`), for a loader that must read them
/// before [`load_gltf_clip_from_bytes`].
///
/// # Errors
/// When the bytes are not a glTF file.
pub fn gltf_buffer_uris(bytes: &[u8], name: &str) -> Result<Vec<String>, GltfError> {
    parse(bytes, name)?
        .document
        .buffers()
        .filter_map(|b| match b.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => Some(uri.to_owned()),
            _ => None,
        })
        .map(|uri| {
            check_buffer_uri(&uri).map_err(|message| GltfError::File {
                path: name.to_owned(),
                message,
            })?;
            Ok(uri)
        })
        .collect()
}

fn clip_names(doc: &gltf::Document) -> Vec<String> {
    doc.animations()
        .map(|a| {
            a.name()
                .map_or_else(|| format!("#{}", a.index()), str::to_owned)
        })
        .collect()
}

/// Parse a glTF document, checking a `.glb` container first (the gltf crate would index past the end, or
/// underflow, on a corrupt length).
fn parse(bytes: &[u8], name: &str) -> Result<gltf::Gltf, GltfError> {
    let err = |message: String| GltfError::File {
        path: name.to_owned(),
        message,
    };
    if bytes.starts_with(b"glTF") {
        check_glb(bytes).map_err(err)?;
    }
    gltf::Gltf::from_slice(bytes).map_err(|e| err(e.to_string()))
}

/// Reads the external buffers a `.gltf` file names (by their URI, relative to the file).
pub type BufferReader<'a> = dyn FnMut(&str) -> Result<Vec<u8>, String> + 'a;

fn open(path: &Path) -> Result<(gltf::Document, Vec<Vec<u8>>), GltfError> {
    let cap = glove_data::files::MAX_INPUT_BYTES;
    let bytes = glove_data::files::read_input(path, cap).map_err(|e| GltfError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    open_bytes(&bytes, &path.display().to_string(), &mut |uri| {
        check_buffer_uri(uri)?;
        let p = glove_data::files::resolve_beside(path, uri)?;
        glove_data::files::read_input(&p, cap).map_err(|e| format!("buffer {}: {e}", p.display()))
    })
}

/// The files a clip argument reads: the file itself and, for a `.gltf`, the external buffers it names (those
/// that exist beside it), so that a command can refuse to write over any of them.
pub fn clip_inputs(path: &Path) -> Vec<PathBuf> {
    let mut files = vec![path.to_path_buf()];
    let lower = path.to_string_lossy().to_ascii_lowercase();
    if lower.ends_with(".gltf")
        && let Ok(bytes) = glove_data::files::read_input(path, glove_data::files::MAX_INPUT_BYTES)
        && let Ok(uris) = gltf_buffer_uris(&bytes, &path.display().to_string())
    {
        files.extend(
            uris.iter()
                .filter_map(|uri| glove_data::files::resolve_beside(path, uri).ok()),
        );
    }
    files
}

fn open_bytes(
    bytes: &[u8],
    name: &str,
    read_buffer: &mut BufferReader,
) -> Result<(gltf::Document, Vec<Vec<u8>>), GltfError> {
    let err = |message: String| GltfError::File {
        path: name.to_owned(),
        message,
    };
    let gltf = parse(bytes, name)?;
    let mut buffers = Vec::new();
    for b in gltf.document.buffers() {
        match b.source() {
            gltf::buffer::Source::Bin => {
                let blob = gltf
                    .blob
                    .clone()
                    .ok_or_else(|| err("binary buffer missing from the .glb".into()))?;
                buffers.push(blob);
            }
            gltf::buffer::Source::Uri(uri) => {
                if uri.starts_with("data:") {
                    return Err(err(
                        "data: URI buffers are not supported; convert the file to .glb".into(),
                    ));
                }
                buffers.push(read_buffer(uri).map_err(err)?);
            }
        }
    }
    check_animation_indices(gltf.document.as_json()).map_err(err)?;
    Ok((gltf.document, buffers))
}

/// Load one clip of a skinned glTF character, resampled at `fps`.
///
/// # Errors
/// An unreadable file, no skin, no such clip, or a clip that animates no joint.
pub fn load_gltf_clip(
    path: impl AsRef<Path>,
    clip: &ClipSelector,
    fps: f64,
) -> Result<Clip, GltfError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    guarded(&name, fps, || {
        let (doc, buffers) = open(path)?;
        clip_from(&doc, &buffers, &name, clip, fps)
    })
}

/// [`load_gltf_clip`] from a file's bytes (a `.glb`, or a `.gltf` whose external buffers `read_buffer` reads by
/// URI): for an engine's asset loader, which reads files itself. `name` is the file's name in messages.
///
/// # Errors
/// As [`load_gltf_clip`].
pub fn load_gltf_clip_from_bytes(
    bytes: &[u8],
    name: &str,
    clip: &ClipSelector,
    fps: f64,
    read_buffer: &mut BufferReader,
) -> Result<Clip, GltfError> {
    guarded(name, fps, || {
        let (doc, buffers) = open_bytes(bytes, name, read_buffer)?;
        clip_from(&doc, &buffers, name, clip, fps)
    })
}

/// One animation of a file, by name, and its clip or why it is not one.
pub type NamedClip = (String, Result<Clip, GltfError>);

/// Every animation of a glTF file's bytes as a clip, by name (`#INDEX` for unnamed ones), the document parsed
/// once: for a loader that offers all of a file's clips. The outer error is the file's (unreadable, corrupt,
/// no skin checked per clip); each clip has its own result (an animation of no joint is an error of its own).
///
/// # Errors
/// When the bytes are not a usable glTF file, or a buffer cannot be read.
pub fn load_gltf_clips_from_bytes(
    bytes: &[u8],
    name: &str,
    fps: f64,
    read_buffer: &mut BufferReader,
) -> Result<Vec<NamedClip>, GltfError> {
    guarded(name, fps, || {
        let (doc, buffers) = open_bytes(bytes, name, read_buffer)?;
        Ok(clip_names(&doc)
            .into_iter()
            .enumerate()
            .map(|(i, clip)| {
                let result = clip_from(&doc, &buffers, name, &ClipSelector::Index(i), fps);
                (clip, result)
            })
            .collect())
    })
}

/// Check the sampling rate, then run `load` with the glTF reader's panics caught: a corrupt file that still
/// gets one past the checks is this file's error, not the program's end. No panic hook is installed (that is the
/// application's to choose), so such a panic is also printed by the application's hook; every item the importer
/// reads is checked first, and the fuzz tests assert that the reader never panics.
fn guarded<T>(
    name: &str,
    fps: f64,
    load: impl FnOnce() -> Result<T, GltfError>,
) -> Result<T, GltfError> {
    if !(fps.is_finite() && (1.0..=1000.0).contains(&fps)) {
        return Err(GltfError::File {
            path: name.to_owned(),
            message: format!("sampling rate {fps} fps is not between 1 and 1000"),
        });
    }
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(load)).unwrap_or_else(|_| {
        Err(GltfError::File {
            path: name.to_owned(),
            message: "the file is corrupt (the glTF reader failed on its accessors or buffers); export it \
                      again"
                .into(),
        })
    })
}

/// The longest clip accepted, seconds: a keyframe time beyond it is corruption, not animation.
pub const MAX_CLIP_SECONDS: f64 = 600.0;

fn clip_from(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    name: &str,
    clip: &ClipSelector,
    fps: f64,
) -> Result<Clip, GltfError> {
    let rig = SkinRig::of(doc, name)?;
    let anim = find_animation(doc, name, clip)?;
    let clip_name = anim
        .name()
        .map_or_else(|| format!("#{}", anim.index()), str::to_owned);
    let tracks = Tracks::read(&anim, buffers, &rig.index_of, name, &clip_name)?;
    let (frame_time, frames) = tracks.resample(&rig.rest, fps);
    let mut clip = Clip {
        name: clip_name,
        skeleton: rig.skeleton,
        frame_time,
        frames,
        raw_channels: None,
    };
    if let Some(frame) = clip.skeleton.parent_frame {
        bake_parent_frame(&mut clip, &frame);
    }
    Ok(clip)
}

/// The first skin's joints as a skeleton, parents first, with their rest pose.
struct SkinRig {
    skeleton: Skeleton,
    rest: Pose,
    /// Node index to joint index.
    index_of: HashMap<usize, usize>,
}

impl SkinRig {
    fn of(doc: &gltf::Document, name: &str) -> Result<SkinRig, GltfError> {
        let file_error = |message: String| GltfError::File {
            path: name.to_owned(),
            message,
        };
        let skin = doc.skins().next().ok_or_else(|| GltfError::NoSkin {
            path: name.to_owned(),
        })?;
        let joint_nodes: Vec<gltf::Node> = skin.joints().collect();
        let parent_of = node_parents(doc).map_err(file_error)?;
        let is_joint: HashMap<usize, ()> = joint_nodes.iter().map(|n| (n.index(), ())).collect();
        let joint_parent = |node: usize| -> Option<usize> {
            let mut p = parent_of.get(&node).copied();
            while let Some(q) = p {
                if is_joint.contains_key(&q) {
                    return Some(q);
                }
                p = parent_of.get(&q).copied();
            }
            None
        };
        let order = parents_first(
            joint_nodes.iter().map(gltf::Node::index).collect(),
            &joint_parent,
        );
        let index_of: HashMap<usize, usize> =
            order.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        let nodes: Vec<gltf::Node> = doc.nodes().collect();
        let mut joints = Vec::with_capacity(order.len());
        let mut rest = Pose {
            translations: Vec::new(),
            rotations: Vec::new(),
        };
        for &n in &order {
            let node = &nodes[n];
            let (t, r, _s) = node.transform().decomposed();
            let t = [f64::from(t[0]), f64::from(t[1]), f64::from(t[2])];
            joints.push(Joint {
                name: node
                    .name()
                    .map_or_else(|| format!("node{n}"), str::to_owned),
                parent: joint_parent(n).and_then(|p| index_of.get(&p).copied()),
                offset: t,
                channels: Vec::new(),
                rotation_order: [crate::Axis::Z, crate::Axis::Y, crate::Axis::X],
                end_site: None,
            });
            rest.translations.push(t);
            rest.rotations
                .push(DQuat::from_array(r.map(f64::from)).unit_or_identity());
        }
        let parent_frame = match order.first() {
            Some(&root) => ancestors_frame(&nodes, &parent_of, root).map_err(file_error)?,
            None => None,
        };
        Ok(SkinRig {
            skeleton: Skeleton {
                joints,
                parent_frame,
            },
            rest,
            index_of,
        })
    }
}

/// The parent of every node; an error when a node is its own ancestor (every walk up the hierarchy would be
/// endless).
fn node_parents(doc: &gltf::Document) -> Result<HashMap<usize, usize>, String> {
    let mut parent_of: HashMap<usize, usize> = HashMap::new();
    for n in doc.nodes() {
        for c in n.children() {
            parent_of.insert(c.index(), n.index());
        }
    }
    let node_count = doc.nodes().count();
    for n in 0..node_count {
        let (mut p, mut steps) = (parent_of.get(&n).copied(), 0);
        while let Some(q) = p {
            steps += 1;
            if steps > node_count {
                return Err(format!(
                    "node {n} is its own ancestor: the node hierarchy has a cycle; the file is corrupt"
                ));
            }
            p = parent_of.get(&q).copied();
        }
    }
    Ok(parent_of)
}

/// Joint nodes ordered parents first (what is left of a broken hierarchy goes last, as it is).
fn parents_first(
    mut remaining: Vec<usize>,
    joint_parent: &impl Fn(usize) -> Option<usize>,
) -> Vec<usize> {
    let mut order: Vec<usize> = Vec::new();
    while !remaining.is_empty() {
        let before = remaining.len();
        remaining.retain(|&n| match joint_parent(n) {
            Some(p) if !order.contains(&p) => true,
            _ => {
                order.push(n);
                false
            }
        });
        if remaining.len() == before {
            order.append(&mut remaining);
        }
    }
    order
}

/// The animation a selector names, or an error listing the file's animations.
fn find_animation<'a>(
    doc: &'a gltf::Document,
    name: &str,
    clip: &ClipSelector,
) -> Result<gltf::Animation<'a>, GltfError> {
    let available = || {
        doc.animations()
            .map(|a| match a.name() {
                Some(n) => format!("{:?} (#{})", n, a.index()),
                None => format!("unnamed #{}", a.index()),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    match clip {
        ClipSelector::Index(i) => doc.animations().nth(*i),
        ClipSelector::Name(wanted) => doc.animations().find(|a| a.name() == Some(wanted.as_str())),
    }
    .ok_or_else(|| GltfError::NoClip {
        path: name.to_owned(),
        wanted: match clip {
            ClipSelector::Index(i) => format!("#{i}"),
            ClipSelector::Name(n) => format!("{n:?}"),
        },
        available: available(),
    })
}

/// One joint's keyframes: translations or rotations.
enum Track {
    T(Vec<f32>, Vec<[f32; 3]>, gltf::animation::Interpolation),
    R(Vec<f32>, Vec<[f32; 4]>, gltf::animation::Interpolation),
}

impl Track {
    fn times(&self) -> &[f32] {
        match self {
            Track::T(times, ..) | Track::R(times, ..) => times,
        }
    }
}

/// The tracks of one animation on the skin's joints, and the time span they cover.
struct Tracks {
    tracks: Vec<(usize, Track)>,
    t_min: f32,
    t_max: f32,
}

impl Tracks {
    /// Read and check every channel of `anim` that targets a joint.
    fn read(
        anim: &gltf::Animation,
        buffers: &[Vec<u8>],
        index_of: &HashMap<usize, usize>,
        name: &str,
        clip_name: &str,
    ) -> Result<Tracks, GltfError> {
        let file_error = |message: String| GltfError::File {
            path: name.to_owned(),
            message: format!("clip {clip_name:?}{message}"),
        };
        let mut out = Tracks {
            tracks: Vec::new(),
            t_min: f32::INFINITY,
            t_max: f32::NEG_INFINITY,
        };
        for ch in anim.channels() {
            let Some(&j) = index_of.get(&ch.target().node().index()) else {
                continue;
            };
            check_channel(&ch, buffers)
                .map_err(|message| file_error(format!(", channel {}: {message}", ch.index())))?;
            let Some(track) = read_track(&ch, buffers).map_err(file_error)? else {
                continue;
            };
            if let (Some(a), Some(b)) = (track.times().first(), track.times().last()) {
                out.t_min = out.t_min.min(*a);
                out.t_max = out.t_max.max(*b);
            }
            out.tracks.push((j, track));
        }
        if out.tracks.is_empty() || !out.t_min.is_finite() {
            return Err(GltfError::EmptyClip {
                path: name.to_owned(),
                clip: clip_name.to_owned(),
            });
        }
        Ok(out)
    }

    /// The pose at time `t`: the rest pose with every track applied.
    fn sample_at(&self, rest: &Pose, t: f64) -> Pose {
        let mut pose = rest.clone();
        for (j, track) in &self.tracks {
            match track {
                Track::T(times, vals, interp) => {
                    let (a, b, u) = bracket(times, t as f32, *interp);
                    if let (Some(va), Some(vb)) = (vals.get(a), vals.get(b)) {
                        for k in 0..3 {
                            pose.translations[*j][k] = f64::from(va[k] + (vb[k] - va[k]) * u);
                        }
                    }
                }
                Track::R(times, vals, interp) => {
                    let (a, b, u) = bracket(times, t as f32, *interp);
                    if let (Some(va), Some(vb)) = (vals.get(a), vals.get(b)) {
                        let qa = DQuat::from_array(va.map(f64::from)).unit_or_identity();
                        let qb = DQuat::from_array(vb.map(f64::from)).unit_or_identity();
                        pose.rotations[*j] = qa.slerp(qb, f64::from(u));
                    }
                }
            }
        }
        pose
    }

    /// Resample at `fps` over one period: a looping clip whose last key repeats the first has period
    /// (last - first); otherwise one more key interval closes the loop, blending back toward the first key.
    fn resample(&self, rest: &Pose, fps: f64) -> (f64, Vec<Pose>) {
        let (t0, t1) = (f64::from(self.t_min), f64::from(self.t_max));
        let first = self.sample_at(rest, t0);
        let last = self.sample_at(rest, t1);
        let closes = first
            .rotations
            .iter()
            .zip(&last.rotations)
            .all(|(a, b)| a.dot(*b).abs() > (0.5f64.to_radians() / 2.0).cos());
        let key_dt = self
            .tracks
            .iter()
            .map(|(_, t)| {
                let times = t.times();
                if times.len() > 1 {
                    f64::from(times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        let period = if closes || key_dt <= 0.0 {
            t1 - t0
        } else {
            t1 - t0 + key_dt
        };
        let period = if period > 0.0 { period } else { 1.0 / fps };
        let n = ((period * fps).round() as usize).max(1);
        let frame_time = period / n as f64;
        let frames = (0..n)
            .map(|i| {
                let t = t0 + i as f64 * frame_time;
                if t > t1 {
                    let u = (t - t1) / (period - (t1 - t0)).max(1e-9);
                    let mut p = last.clone();
                    for j in 0..p.rotations.len() {
                        p.rotations[j] = last.rotations[j].slerp(first.rotations[j], u);
                        for k in 0..3 {
                            p.translations[j][k] = last.translations[j][k]
                                + (first.translations[j][k] - last.translations[j][k]) * u;
                        }
                    }
                    p
                } else {
                    self.sample_at(rest, t)
                }
            })
            .collect();
        (frame_time, frames)
    }
}

/// One channel's keyframes, checked: times finite, within [`MAX_CLIP_SECONDS`] and never going back; values
/// finite (translations) or non-zero (rotations). `None` for a channel without inputs or of another property.
/// Errors start with ", " to follow the clip's name.
fn read_track(ch: &gltf::animation::Channel, buffers: &[Vec<u8>]) -> Result<Option<Track>, String> {
    let reader = ch.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let Some(inputs) = reader.read_inputs() else {
        return Ok(None);
    };
    let times: Vec<f32> = inputs.collect();
    let bad_time = times
        .iter()
        .position(|t| !(t.is_finite() && f64::from(*t).abs() <= MAX_CLIP_SECONDS));
    if let Some(k) = bad_time {
        return Err(format!(
            ": keyframe {k} of channel {} is at {:.6e} s, not a time within {MAX_CLIP_SECONDS} s",
            ch.index(),
            times[k]
        ));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(format!(
            ": the keyframe times of channel {} go back at keyframe {}",
            ch.index(),
            k + 1
        ));
    }
    let interp = ch.sampler().interpolation();
    let take_value = |k: usize, n: usize| {
        if interp == gltf::animation::Interpolation::CubicSpline {
            3 * k + 1
        } else {
            k.min(n.saturating_sub(1))
        }
    };
    match reader.read_outputs() {
        Some(gltf::animation::util::ReadOutputs::Translations(v)) => {
            let all: Vec<[f32; 3]> = v.collect();
            if let Some(k) = all
                .iter()
                .position(|t| t.iter().any(|c| !(c.is_finite() && c.abs() <= 1e6)))
            {
                return Err(format!(
                    ": translation {k} of channel {} is {:?}, not a finite position",
                    ch.index(),
                    all[k]
                ));
            }
            let vals = keyframe_values(&all, times.len(), take_value);
            Ok(Some(Track::T(times, vals, interp)))
        }
        Some(gltf::animation::util::ReadOutputs::Rotations(v)) => {
            let all: Vec<[f32; 4]> = v.into_f32().collect();
            if let Some(k) = all.iter().position(|q| {
                let n = q.iter().map(|c| c * c).sum::<f32>();
                !(n.is_finite() && n > 1e-12)
            }) {
                return Err(format!(
                    ": rotation {k} of channel {} is {:?}, not a rotation",
                    ch.index(),
                    all[k]
                ));
            }
            let vals = keyframe_values(&all, times.len(), take_value);
            Ok(Some(Track::R(times, vals, interp)))
        }
        _ => Ok(None),
    }
}

/// The transform of the nodes above `node` (not including it), or `None` when it is the identity.
fn ancestors_frame(
    nodes: &[gltf::Node],
    parent_of: &HashMap<usize, usize>,
    node: usize,
) -> Result<Option<ParentFrame>, String> {
    let mut m = DMat4::IDENTITY;
    let mut p = parent_of.get(&node).copied();
    while let Some(q) = p {
        let local = nodes[q].transform().matrix().map(|c| c.map(f64::from));
        m = DMat4::from_cols_array_2d(&local) * m;
        p = parent_of.get(&q).copied();
    }
    let mf = m.to_cols_array_2d().map(|c| c.map(|x| x as f32));
    let (t, r, sc) = gltf::scene::Transform::Matrix { matrix: mf }.decomposed();
    let (lo, hi) = sc
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), s| (lo.min(*s), hi.max(*s)));
    if lo <= 0.0 || (hi - lo) > 1e-4 * hi {
        return Err(format!(
            "the nodes above the skeleton's root joint scale it by {sc:?}; only a uniform positive scale is \
             supported: apply the scale to the armature in your modelling tool and export again"
        ));
    }
    let frame = ParentFrame {
        translation: [f64::from(t[0]), f64::from(t[1]), f64::from(t[2])],
        rotation: DQuat::from_array(r.map(f64::from)).unit_or_identity(),
        scale: f64::from(sc[0] + sc[1] + sc[2]) / 3.0,
    };
    let identity = frame.translation.iter().all(|c| c.abs() < 1e-9)
        && frame.rotation.w.abs() > 1.0 - 1e-12
        && (frame.scale - 1.0).abs() < 1e-6;
    Ok((!identity).then_some(frame))
}

/// Bake a parent frame into a clip: every translation scaled, the root joints moved into the scene's frame.
fn bake_parent_frame(clip: &mut Clip, frame: &ParentFrame) {
    let roots: Vec<bool> = clip
        .skeleton
        .joints
        .iter()
        .map(|j| j.parent.is_none())
        .collect();
    for (j, joint) in clip.skeleton.joints.iter_mut().enumerate() {
        joint.offset = if roots[j] {
            frame.bake_root(joint.offset, DQuat::IDENTITY).0
        } else {
            joint.offset.map(|c| c * frame.scale)
        };
    }
    for pose in &mut clip.frames {
        for (j, root) in roots.iter().enumerate() {
            if *root {
                (pose.translations[j], pose.rotations[j]) =
                    frame.bake_root(pose.translations[j], pose.rotations[j]);
            } else {
                pose.translations[j] = pose.translations[j].map(|c| c * frame.scale);
            }
        }
    }
}

/// The value of each of `keys` keyframes among a channel's outputs (`take_value(k, outputs)` picks keyframe
/// `k`'s: a cubic spline stores an in-tangent, the value and an out-tangent per keyframe).
fn keyframe_values<T: Copy>(
    all: &[T],
    keys: usize,
    take_value: impl Fn(usize, usize) -> usize,
) -> Vec<T> {
    (0..keys)
        .filter_map(|k| all.get(take_value(k, all.len())).copied())
        .collect()
}

fn bracket(times: &[f32], t: f32, interp: gltf::animation::Interpolation) -> (usize, usize, f32) {
    if times.is_empty() {
        return (0, 0, 0.0);
    }
    if t <= times[0] {
        return (0, 0, 0.0);
    }
    let last = times.len() - 1;
    if t >= times[last] {
        return (last, last, 0.0);
    }
    let b = times.partition_point(|x| *x <= t);
    let a = b - 1;
    let u = if interp == gltf::animation::Interpolation::Step {
        0.0
    } else {
        (t - times[a]) / (times[b] - times[a]).max(1e-9)
    };
    (a, b, u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use puppetry_testdata::mocap;

    #[test]
    fn a_clip_from_bytes_is_the_clip_from_the_file() {
        let Some(p) = mocap("Fox.glb") else { return };
        let bytes = std::fs::read(&p).unwrap();
        let walk = ClipSelector::Name("Walk".into());
        let from_file = load_gltf_clip(&p, &walk, 60.0).unwrap();
        let mut no_buffers = |uri: &str| Err(format!("no file {uri}"));
        let from_bytes = load_gltf_clip_from_bytes(&bytes, "Fox.glb", &walk, 60.0, &mut no_buffers);
        assert_eq!(from_bytes.unwrap(), from_file);
        // A .gltf's external buffer goes through the reader, and its error names the file.
        let json = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"skin.bin","byteLength":4}]}"#;
        let err = load_gltf_clip_from_bytes(json, "char.gltf", &walk, 60.0, &mut no_buffers)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("char.gltf") && err.contains("no file skin.bin"),
            "{err}"
        );
    }

    #[test]
    fn loads_the_fox_clips_by_name() {
        let Some(p) = mocap("Fox.glb") else { return };
        assert_eq!(gltf_clip_names(&p).unwrap(), ["Survey", "Walk", "Run"]);
        let walk = load_gltf_clip(&p, &ClipSelector::Name("Walk".into()), 60.0).unwrap();
        assert_eq!(walk.skeleton.len(), 24);
        assert!(
            (walk.duration() - 0.708).abs() < 0.05,
            "{}",
            walk.duration()
        );
        let root = walk
            .skeleton
            .joints
            .iter()
            .filter(|j| j.parent.is_none())
            .count();
        assert_eq!(root, 1);
        assert!(walk.skeleton.find("b_LeftLeg01_015").is_some());
        // The legs actually move.
        let i = walk.skeleton.find("b_LeftLeg01_015").unwrap();
        let spread = walk
            .frames
            .iter()
            .map(|f| f.rotations[i].dot(walk.frames[0].rotations[i]).abs())
            .fold(1.0, f64::min);
        assert!(spread < 0.999, "{spread}");
        let err = load_gltf_clip(&p, &ClipSelector::Name("Fly".into()), 60.0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("\"Walk\" (#1)"), "{err}");
    }

    #[test]
    fn loads_cesium_mans_unnamed_clip_by_index() {
        let Some(p) = mocap("CesiumMan.glb") else {
            return;
        };
        assert_eq!(gltf_clip_names(&p).unwrap(), ["#0"]);
        let clip = load_gltf_clip(&p, &ClipSelector::parse("0"), 60.0).unwrap();
        assert_eq!(clip.skeleton.len(), 19);
        assert!((clip.duration() - 2.0).abs() < 0.05, "{}", clip.duration());
        assert!(load_gltf_clip(&p, &ClipSelector::Index(3), 60.0).is_err());
    }

    /// CesiumMan's skeleton hangs below two rotated nodes (`Z_UP`, `Armature`): baked in, the character stands
    /// up (Y) facing glTF's front (+Z), its `_L` joints on its left (+X).
    #[test]
    fn cesium_man_stands_up_in_the_scene_frame() {
        let Some(p) = mocap("CesiumMan.glb") else {
            return;
        };
        let clip = load_gltf_clip(&p, &ClipSelector::Index(0), 60.0).unwrap();
        let frame = clip.skeleton.parent_frame.expect("rotated parent nodes");
        assert!((frame.scale - 1.0).abs() < 1e-6);
        let g = &clip.global_positions()[0];
        let at = |name: &str| g[clip.skeleton.find(name).unwrap()];
        let (hips, head) = (at("Skeleton_torso_joint_1"), at("Skeleton_neck_joint_2"));
        let (left_foot, right_foot) = (at("leg_joint_L_5"), at("leg_joint_R_5"));
        assert!(head.y - hips.y > 0.4, "head {head:?} hips {hips:?}");
        assert!(hips.y - left_foot.y > 0.3 && hips.y - right_foot.y > 0.3);
        assert!(at("leg_joint_L_1").x - at("leg_joint_R_1").x > 0.1);
        assert!(at("Skeleton_arm_joint_L__4_").x - at("Skeleton_arm_joint_R").x > 0.1);
        // Taking the frame back out gives the file's local root transform.
        let node = [1.575_54e-8, 0.004_999_837, 0.678_999_9];
        let (t, _) = frame.local_root(clip.skeleton.joints[0].offset, DQuat::IDENTITY);
        for k in 0..3 {
            assert!((t[k] - node[k]).abs() < 1e-6, "{t:?}");
        }
        // The Fox's ancestors are identities: nothing to bake.
        let fox = load_gltf_clip(
            mocap("Fox.glb").unwrap(),
            &ClipSelector::parse("Walk"),
            60.0,
        );
        assert_eq!(fox.unwrap().skeleton.parent_frame, None);
    }

    #[test]
    fn parent_frames_round_trip() {
        let frame = ParentFrame {
            translation: [0.3, -1.0, 2.0],
            rotation: DQuat::from_axis_angle(crate::DVec3::new(0.6, 0.0, 0.8), 1.1),
            scale: 0.01,
        };
        let r = DQuat::from_axis_angle(crate::DVec3::new(0.0, 1.0, 0.0), 0.4);
        let (t, q) = frame.bake_root([10.0, 20.0, -5.0], r);
        let (t2, q2) = frame.local_root(t, q);
        for (a, b) in t2.iter().zip([10.0, 20.0, -5.0]) {
            assert!((a - b).abs() < 1e-9, "{t2:?}");
        }
        assert!(q2.dot(r).abs() > 1.0 - 1e-12);
        assert_eq!(
            frame.local_translation([1.0, 2.0, 3.0]),
            [100.0, 200.0, 300.0]
        );
    }

    #[test]
    fn bad_files_are_errors() {
        let dir = std::env::temp_dir().join(format!("gp-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("bad.glb");
        std::fs::write(&f, b"glTF\x02\x00\x00\x00garbage").unwrap();
        assert!(matches!(
            load_gltf_clip(&f, &ClipSelector::Index(0), 60.0),
            Err(GltfError::File { .. })
        ));
        assert!(load_gltf_clip(dir.join("missing.glb"), &ClipSelector::Index(0), 60.0).is_err());
    }
}
