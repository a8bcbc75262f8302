//! BVH import and export.
//!
//! Reads CRLF or LF files, `Frame Time` written as `.0083333`, any rotation order, 6-channel non-root joints.
//! Position channels give a joint's local translation on their axes (replacing the `OFFSET` there); rotation
//! channels compose in the order listed (`Zrotation Yrotation Xrotation` is `Rz * Ry * Rx`). Malformed files
//! give an error naming the line, never a panic.

use crate::rotation::{Axis, RotationExt};
use crate::skeleton::{Channel, Clip, Joint, Pose, Skeleton};
use glam::DQuat;
use std::fmt::Write as _;
use std::path::Path;
use thiserror::Error;

/// Largest magnitude accepted for a channel value or offset; larger values are treated as corruption.
pub const MAX_VALUE: f64 = 1e6;
/// Channel values up to which a clip keeps the values it was read from (for exact write-back): 2 million
/// (16 MB; for the 96 channels of a CMU skeleton at 120 fps, about 3 minutes).
pub const KEEP_RAW_VALUES: usize = 2_000_000;
pub use crate::skeleton::MAX_JOINTS;

/// Why a BVH file could not be read.
#[derive(Debug, Error, PartialEq)]
pub enum BvhError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// Malformed content at a line.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// Line number from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Options for reading BVH.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhOptions {
    /// Drop frame 0 (a T-pose reference frame, as in CMU's `01_01.bvh`).
    pub drop_first_frame: bool,
}

struct Lexer<'a> {
    tokens: Vec<(usize, &'a str)>,
    pos: usize,
    path: String,
    /// The lines after the header (the motion), not tokenized up front: a long file's motion is read line by
    /// line instead of being held as a token list as well as values.
    motion: std::iter::Skip<std::iter::Enumerate<std::str::Lines<'a>>>,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str, path: &str) -> Self {
        let mut tokens = Vec::new();
        let mut header_lines = 0;
        for (n, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace().peekable();
            let frame_time = words
                .peek()
                .is_some_and(|w| w.eq_ignore_ascii_case("Frame"));
            for tok in words {
                tokens.push((n + 1, tok));
            }
            header_lines = n + 1;
            // The header ends with the `Frame Time:` line.
            if frame_time && line.to_ascii_lowercase().contains("time:") {
                break;
            }
        }
        Lexer {
            tokens,
            pos: 0,
            path: path.to_owned(),
            motion: text.lines().enumerate().skip(header_lines),
        }
    }

    fn line(&self) -> usize {
        self.tokens
            .get(self.pos)
            .or_else(|| self.tokens.last())
            .map_or(1, |t| t.0)
    }

    fn err(&self, message: impl Into<String>) -> BvhError {
        BvhError::Syntax {
            path: self.path.clone(),
            line: self.line(),
            message: message.into(),
        }
    }

    fn next(&mut self, what: &str) -> Result<&'a str, BvhError> {
        match self.tokens.get(self.pos) {
            Some((_, t)) => {
                self.pos += 1;
                Ok(t)
            }
            None => Err(self.err(format!("file ends where {what} was expected"))),
        }
    }

    fn peek(&self) -> Option<&'a str> {
        self.tokens.get(self.pos).map(|t| t.1)
    }

    fn expect(&mut self, word: &str) -> Result<(), BvhError> {
        let line = self.line();
        let t = self.next(word)?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            Err(BvhError::Syntax {
                path: self.path.clone(),
                line,
                message: format!("expected `{word}`, found `{t}`"),
            })
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let line = self.line();
        let t = self.next(what)?;
        parse_number(t).ok_or_else(|| BvhError::Syntax {
            path: self.path.clone(),
            line,
            message: format!(
                "{what}: `{}` is not a finite number within +-{MAX_VALUE:e}",
                if t.len() > 24 {
                    format!(
                        "{}... ({} characters)",
                        &t[..t.char_indices().nth(20).map_or(t.len(), |c| c.0)],
                        t.len()
                    )
                } else {
                    t.to_owned()
                }
            ),
        })
    }
}

/// A token for a message: at most 20 characters of it.
fn short_token(t: &str) -> String {
    match t.char_indices().nth(20) {
        Some((end, _)) => format!("{}... ({} characters)", &t[..end], t.chars().count()),
        None => t.to_owned(),
    }
}

/// A number for a message: at most 6 significant digits, however many the file wrote.
fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = 5 - v.abs().log10().floor() as i64;
    if (0..=15).contains(&decimals) {
        let s = format!("{v:.*}", decimals as usize);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    } else {
        format!("{v:.5e}")
    }
}

fn parse_number(t: &str) -> Option<f64> {
    let v: f64 = t.parse().ok()?;
    (v.is_finite() && v.abs() <= MAX_VALUE).then_some(v)
}

/// Read a BVH file.
///
/// # Errors
/// I/O errors, or the first malformed line.
pub fn load_bvh(path: impl AsRef<Path>, options: BvhOptions) -> Result<Clip, BvhError> {
    let path = path.as_ref();
    // A regular file of at most 1 GiB (`MAX_INPUT_BYTES`; a 105 MB take peaks at 306 MB resident, so this
    // fits): a FIFO, a device or a huge sparse file is refused before reading.
    let text =
        glove_data::files::read_input(path, glove_data::files::MAX_INPUT_BYTES).map_err(|e| {
            BvhError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            }
        })?;
    let text = String::from_utf8_lossy(&text);
    let name = path
        .file_stem()
        .map_or_else(|| "clip".to_owned(), |s| s.to_string_lossy().into_owned());
    let mut clip = parse_bvh(&text, &path.display().to_string(), options)?;
    clip.name = name;
    Ok(clip)
}

/// Parse BVH text; `path` names it in errors.
///
/// # Errors
/// The first malformed line.
pub fn parse_bvh(text: &str, path: &str, options: BvhOptions) -> Result<Clip, BvhError> {
    // A byte-order mark (some editors write one) is not part of `HIERARCHY`.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lx = Lexer::new(text, path);
    let joints = parse_hierarchy(&mut lx)?;
    let (frame_count, frame_time) = parse_motion_header(&mut lx, path)?;
    let skeleton = Skeleton {
        joints,
        parent_frame: None,
    };
    let per_frame = skeleton.channel_count();
    if lx.peek().is_some() {
        let extra = lx.peek().unwrap_or_default();
        return Err(lx.err(format!(
            "unexpected `{extra}` after the frame time; the motion starts on the next line"
        )));
    }
    let (mut raw, last_line) = read_frames(&mut lx, text.len(), path, frame_count, per_frame)?;
    if options.drop_first_frame {
        if raw.len() < 2 {
            return Err(BvhError::Syntax {
                path: path.to_owned(),
                line: last_line,
                message: "cannot drop the first frame of a one-frame clip".into(),
            });
        }
        raw.remove(0);
    }
    // The channel values are kept for exact write-back, except for a very long file, where they would add
    // a third to the memory the poses take (reading stays under about 3x the file's size).
    let (frames, raw_channels) = if raw.len() * per_frame <= KEEP_RAW_VALUES {
        let frames = raw
            .iter()
            .map(|v| pose_from_channels(&skeleton, v))
            .collect();
        (frames, Some(raw))
    } else {
        let frames = raw
            .into_iter()
            .map(|v| pose_from_channels(&skeleton, &v))
            .collect();
        (frames, None)
    };
    Ok(Clip {
        name: "clip".into(),
        skeleton,
        frame_time,
        frames,
        raw_channels,
    })
}

/// `HIERARCHY`, its one `ROOT` and the joints below it.
fn parse_hierarchy(lx: &mut Lexer<'_>) -> Result<Vec<Joint>, BvhError> {
    lx.expect("HIERARCHY")?;
    let mut joints: Vec<Joint> = Vec::new();
    let kw = lx.next("ROOT")?;
    if !kw.eq_ignore_ascii_case("ROOT") {
        return Err(lx.err(format!("expected `ROOT`, found `{kw}`")));
    }
    parse_joint(lx, None, &mut joints)?;
    if lx.peek().is_some_and(|t| t.eq_ignore_ascii_case("ROOT")) {
        return Err(lx.err("more than one ROOT; only single-skeleton files are supported"));
    }
    Ok(joints)
}

/// `MOTION`, `Frames: N` and `Frame Time: T`: the declared frame count and the frame time, seconds.
fn parse_motion_header(lx: &mut Lexer<'_>, path: &str) -> Result<(usize, f64), BvhError> {
    lx.expect("MOTION")?;
    lx.expect("Frames:")?;
    let line = lx.line();
    let frames_tok = lx.next("the frame count")?;
    let frame_count: usize = frames_tok
        .parse()
        .ok()
        .filter(|n| *n > 0 && *n < 10_000_000)
        .ok_or_else(|| BvhError::Syntax {
            path: path.to_owned(),
            line,
            message: format!("frame count `{frames_tok}` is not a positive whole number"),
        })?;
    lx.expect("Frame")?;
    lx.expect("Time:")?;
    let line = lx.line();
    let frame_time = lx.number("frame time")?;
    if !(frame_time > 1e-5 && frame_time < 10.0) {
        return Err(BvhError::Syntax {
            path: path.to_owned(),
            line,
            message: format!(
                "frame time {} s is not above 0.00001 and below 10",
                short_number(frame_time)
            ),
        });
    }
    Ok((frame_count, frame_time))
}

/// The motion lines: `frame_count` frames of `per_frame` values, one frame per line. Returns the frames'
/// values and the last line read (for errors after it).
fn read_frames(
    lx: &mut Lexer<'_>,
    text_len: usize,
    path: &str,
    frame_count: usize,
    per_frame: usize,
) -> Result<(Vec<Vec<f64>>, usize), BvhError> {
    let syntax = |line: usize, message: String| BvhError::Syntax {
        path: path.to_owned(),
        line,
        message,
    };
    // The declared count is the file's word: reserve no more than the file can hold.
    let mut raw: Vec<Vec<f64>> =
        Vec::with_capacity(frame_count.min(text_len / (2 * per_frame.max(1)) + 1));
    let mut values: Vec<f64> = Vec::with_capacity(per_frame);
    let mut last_line = lx.tokens.last().map_or(1, |t| t.0);
    for (n, line) in lx.motion.by_ref() {
        let line_no = n + 1;
        let mut words = line.split_whitespace().peekable();
        if words.peek().is_none() {
            continue;
        }
        last_line = line_no;
        while let Some(w) = words.next() {
            if raw.len() == frame_count {
                return Err(syntax(
                    line_no,
                    format!(
                        "unexpected `{}` after the {frame_count} declared frames: the channel counts in the \
                         hierarchy do not match the motion lines",
                        short_token(w)
                    ),
                ));
            }
            let v = parse_number(w).ok_or_else(|| {
                syntax(
                    line_no,
                    format!(
                        "channel value: `{}` is not a finite number within +-{MAX_VALUE:e}",
                        short_token(w)
                    ),
                )
            })?;
            values.push(v);
            if values.len() == per_frame {
                // One frame per line: a value left on this frame's line means the line holds more values than
                // the hierarchy's channels (blame that line, not the end of the file).
                if words.peek().is_some() {
                    let on_line = line.split_whitespace().count();
                    return Err(syntax(
                        line_no,
                        format!(
                            "frame {} holds {on_line} values, but the hierarchy declares {per_frame} channels",
                            raw.len() + 1
                        ),
                    ));
                }
                raw.push(std::mem::replace(
                    &mut values,
                    Vec::with_capacity(per_frame),
                ));
            }
        }
    }
    if raw.len() < frame_count {
        return Err(syntax(
            last_line,
            format!(
                "motion is truncated: the header declares {frame_count} frames of {per_frame} channels, the file \
                 ends in frame {}",
                raw.len() + 1
            ),
        ));
    }
    Ok((raw, last_line))
}

fn parse_joint(
    lx: &mut Lexer<'_>,
    parent: Option<usize>,
    joints: &mut Vec<Joint>,
) -> Result<(), BvhError> {
    if joints.len() >= MAX_JOINTS {
        return Err(lx.err(format!("more than {MAX_JOINTS} joints")));
    }
    let name = lx.next("a joint name")?.to_owned();
    if joints.iter().any(|j| j.name == name) {
        return Err(lx.err(format!("joint name `{name}` is used twice")));
    }
    lx.expect("{")?;
    lx.expect("OFFSET")?;
    let offset = [
        lx.number("offset x")?,
        lx.number("offset y")?,
        lx.number("offset z")?,
    ];
    lx.expect("CHANNELS")?;
    let line = lx.line();
    let count_tok = lx.next("the channel count")?;
    let count: usize =
        count_tok
            .parse()
            .ok()
            .filter(|n| *n <= 6)
            .ok_or_else(|| BvhError::Syntax {
                path: lx.path.clone(),
                line,
                message: format!("channel count `{count_tok}` must be 0 to 6"),
            })?;
    let mut channels = Vec::with_capacity(count);
    for _ in 0..count {
        let line = lx.line();
        let t = lx.next("a channel name")?;
        let ch = Channel::from_bvh_name(t).ok_or_else(|| BvhError::Syntax {
            path: lx.path.clone(),
            line,
            message: format!(
                "`{t}` is not a BVH channel (Xposition ... Zrotation); is the channel count right?"
            ),
        })?;
        if channels.contains(&ch) {
            return Err(BvhError::Syntax {
                path: lx.path.clone(),
                line,
                message: format!("channel `{t}` appears twice"),
            });
        }
        channels.push(ch);
    }
    let mut rot: Vec<Axis> = channels
        .iter()
        .filter_map(|c| match c {
            Channel::Rotation(a) => Some(*a),
            Channel::Position(_) => None,
        })
        .collect();
    for a in [Axis::Z, Axis::Y, Axis::X] {
        if !rot.contains(&a) {
            rot.push(a);
        }
    }
    let index = joints.len();
    joints.push(Joint {
        name,
        parent,
        offset,
        channels,
        rotation_order: [rot[0], rot[1], rot[2]],
        end_site: None,
    });
    loop {
        let line = lx.line();
        let t = lx.next("`JOINT`, `End Site` or `}`")?;
        if t == "}" {
            return Ok(());
        } else if t.eq_ignore_ascii_case("JOINT") {
            parse_joint(lx, Some(index), joints)?;
        } else if t.eq_ignore_ascii_case("End") {
            lx.expect("Site")?;
            lx.expect("{")?;
            lx.expect("OFFSET")?;
            let e = [
                lx.number("end site x")?,
                lx.number("end site y")?,
                lx.number("end site z")?,
            ];
            lx.expect("}")?;
            joints[index].end_site = Some(e);
        } else {
            return Err(BvhError::Syntax {
                path: lx.path.clone(),
                line,
                message: format!("expected `JOINT`, `End Site` or `}}`, found `{t}`"),
            });
        }
    }
}

/// Build a pose from one frame of channel values.
pub fn pose_from_channels(skeleton: &Skeleton, values: &[f64]) -> Pose {
    let mut translations = Vec::with_capacity(skeleton.len());
    let mut rotations = Vec::with_capacity(skeleton.len());
    let mut k = 0;
    for j in &skeleton.joints {
        let mut t = j.offset;
        let mut q = DQuat::IDENTITY;
        for c in &j.channels {
            let v = values.get(k).copied().unwrap_or(0.0);
            k += 1;
            match c {
                Channel::Position(a) => t[a.index()] = v,
                Channel::Rotation(a) => {
                    q = q.mul_quat(DQuat::from_axis_angle(a.unit(), v.to_radians()))
                }
            }
        }
        translations.push(t);
        rotations.push(q);
    }
    Pose {
        translations,
        rotations,
    }
}

/// Channel values of a pose, continuing from `previous` (the previous frame's values) so Euler angles stay
/// continuous.
pub fn channels_from_pose(skeleton: &Skeleton, pose: &Pose, previous: Option<&[f64]>) -> Vec<f64> {
    let mut out = Vec::with_capacity(skeleton.channel_count());
    for (i, j) in skeleton.joints.iter().enumerate() {
        let start = out.len();
        let mut hint = [0.0; 3];
        if let Some(prev) = previous {
            let mut r = 0;
            for (n, c) in j.channels.iter().enumerate() {
                if let Channel::Rotation(_) = c {
                    if r < 3 {
                        hint[r] = prev.get(start + n).copied().unwrap_or(0.0);
                    }
                    r += 1;
                }
            }
        }
        // The rotation order lists the joint's own rotation channels first (completed with any missing axes,
        // whose angles are then about zero), so the first angles belong to its channels, in file order.
        let angles = pose.rotations[i].to_bvh_euler(j.rotation_order, hint);
        let mut r = 0;
        for c in &j.channels {
            match c {
                Channel::Position(a) => out.push(pose.translations[i][a.index()]),
                Channel::Rotation(_) => {
                    out.push(angles[r.min(2)]);
                    r += 1;
                }
            }
        }
    }
    out
}

/// Write a clip as BVH text. An unmodified clip read from BVH writes its original channel values.
pub fn write_bvh(clip: &Clip) -> String {
    let mut s = String::from("HIERARCHY\n");
    let children = clip.skeleton.children();
    let names = bvh_names(&clip.skeleton);
    write_joint(&clip.skeleton, &children, &names, 0, 0, &mut s);
    let _ = writeln!(
        s,
        "MOTION\nFrames: {}\nFrame Time: {}",
        clip.frames.len(),
        fmt_num(clip.frame_time, 7)
    );
    let computed;
    let rows: &[Vec<f64>] = match &clip.raw_channels {
        Some(raw) if raw.len() == clip.frames.len() => raw,
        _ => {
            let mut rows: Vec<Vec<f64>> = Vec::with_capacity(clip.frames.len());
            for p in &clip.frames {
                let row = channels_from_pose(&clip.skeleton, p, rows.last().map(Vec::as_slice));
                rows.push(row);
            }
            computed = rows;
            &computed
        }
    };
    for row in rows {
        let line: Vec<String> = row.iter().map(|v| fmt_num(*v, 6)).collect();
        s.push_str(&line.join(" "));
        s.push('\n');
    }
    s
}

fn fmt_num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with("-0.") && s[3..].bytes().all(|b| b == b'0') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// Each joint's name as BVH can hold it (one token): glTF node names may have spaces, braces or nothing, so
/// whitespace, control characters and braces become `_`, an empty name `joint<i>`, and a name taken twice gets
/// `_<i>`; the project's reader reads every one back.
pub fn bvh_names(sk: &Skeleton) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    sk.joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let mut name: String = j
                .name
                .chars()
                .map(|c| {
                    if c.is_whitespace() || c.is_control() || c == '{' || c == '}' {
                        '_'
                    } else {
                        c
                    }
                })
                .collect();
            if name.is_empty() {
                name = format!("joint{i}");
            }
            while !seen.insert(name.clone()) {
                name = format!("{name}_{i}");
            }
            name
        })
        .collect()
}

fn write_joint(
    sk: &Skeleton,
    children: &[Vec<usize>],
    names: &[String],
    i: usize,
    depth: usize,
    s: &mut String,
) {
    let j = &sk.joints[i];
    let tab = "\t".repeat(depth);
    let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
    let _ = writeln!(s, "{tab}{kind} {}\n{tab}{{", names[i]);
    let _ = writeln!(
        s,
        "{tab}\tOFFSET {} {} {}",
        fmt_num(j.offset[0], 6),
        fmt_num(j.offset[1], 6),
        fmt_num(j.offset[2], 6)
    );
    let channels: Vec<&str> = j.channels.iter().map(|c| c.bvh_name()).collect();
    let _ = writeln!(
        s,
        "{tab}\tCHANNELS {} {}",
        channels.len(),
        channels.join(" ")
    );
    for &c in &children[i] {
        write_joint(sk, children, names, c, depth + 1, s);
    }
    if let Some(e) = j.end_site {
        let _ = writeln!(
            s,
            "{tab}\tEnd Site\n{tab}\t{{\n{tab}\t\tOFFSET {} {} {}\n{tab}\t}}",
            fmt_num(e[0], 6),
            fmt_num(e[1], 6),
            fmt_num(e[2], 6)
        );
    }
    let _ = writeln!(s, "{tab}}}");
}

/// Give every joint of a skeleton BVH channels (root: position and rotation; others: rotation; joints whose
/// clip moves their translation also get position channels), so a clip from glTF can be written as BVH.
pub fn ensure_channels(clip: &mut Clip) {
    let n = clip.skeleton.len();
    for i in 0..n {
        if !clip.skeleton.joints[i].channels.is_empty() {
            continue;
        }
        let moves = clip.frames.windows(2).any(|w| {
            (0..3).any(|k| (w[0].translations[i][k] - w[1].translations[i][k]).abs() > 1e-9)
        }) || clip.skeleton.joints[i].parent.is_none();
        let mut ch = Vec::new();
        if moves {
            ch.extend([
                Channel::Position(Axis::X),
                Channel::Position(Axis::Y),
                Channel::Position(Axis::Z),
            ]);
        }
        ch.extend([
            Channel::Rotation(Axis::Z),
            Channel::Rotation(Axis::Y),
            Channel::Rotation(Axis::X),
        ]);
        let j = &mut clip.skeleton.joints[i];
        j.channels = ch;
        j.rotation_order = [Axis::Z, Axis::Y, Axis::X];
        if !moves && let Some(f) = clip.frames.first() {
            j.offset = f.translations[i];
        }
    }
    clip.raw_channels = None;
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\r\n\tJOINT Leg\r\n\t{\r\n\t\tOFFSET 0 -1 0\r\n\t\tCHANNELS 6 Xposition Yposition Zposition Xrotation Zrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -1 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: .0083333\r\n0 1 2 10 20 30 0 -1 0 5 6 7\r\n0.5 1 2 -10 -20 -30 0 -1.5 0 -5 -6 -7\r\n";

    #[test]
    fn parses_crlf_leading_dot_and_six_channel_joints() {
        let clip = parse_bvh(SMALL, "small.bvh", BvhOptions::default()).unwrap();
        assert_eq!(clip.skeleton.len(), 2);
        assert!((clip.frame_time - 0.0083333).abs() < 1e-12);
        assert_eq!(
            clip.skeleton.joints[1].rotation_order,
            [Axis::X, Axis::Z, Axis::Y]
        );
        assert_eq!(clip.frames[1].translations[1], [0.0, -1.5, 0.0]);
        assert_eq!(clip.skeleton.joints[1].end_site, Some([0.0, -1.0, 0.0]));
        let q = clip.frames[0].rotations[0];
        let expect = DQuat::from_bvh_euler([Axis::Z, Axis::Y, Axis::X], [10.0, 20.0, 30.0]);
        assert!(q.dot(expect) > 1.0 - 1e-12);
    }

    #[test]
    fn round_trip_is_exact_to_printing_precision() {
        let clip = parse_bvh(SMALL, "small.bvh", BvhOptions::default()).unwrap();
        let text = write_bvh(&clip);
        let back = parse_bvh(&text, "back.bvh", BvhOptions::default()).unwrap();
        assert_eq!(back.raw_channels, clip.raw_channels);
        // Recomputed from the poses (no raw channels) gives the same angles too.
        let mut cooked = clip.clone();
        cooked.raw_channels = None;
        let back = parse_bvh(&write_bvh(&cooked), "cooked.bvh", BvhOptions::default()).unwrap();
        for (a, b) in back
            .raw_channels
            .unwrap()
            .iter()
            .flatten()
            .zip(clip.raw_channels.unwrap().iter().flatten())
        {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn names_a_bvh_cannot_hold_are_written_so_that_they_read_back() {
        let mut clip = parse_bvh(SMALL, "small.bvh", BvhOptions::default()).unwrap();
        for (name, want) in [
            ("Left Up Leg", "Left_Up_Leg"),
            ("", "joint1"),
            ("a\nb{c}", "a_b_c_"),
            ("Hips", "Hips_1"),
        ] {
            clip.skeleton.joints[1].name = name.into();
            let back = parse_bvh(&write_bvh(&clip), "named.bvh", BvhOptions::default())
                .unwrap_or_else(|e| panic!("{name:?}: {e}"));
            assert_eq!(back.skeleton.joints[1].name, want);
            assert_eq!(back.frames.len(), clip.frames.len());
        }
    }

    fn err(text: &str) -> String {
        parse_bvh(text, "bad.bvh", BvhOptions::default())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn malformed_files_name_the_line() {
        let lf = SMALL.replace("\r\n", "\n");
        let e = err(&lf.replace("0.5 1 2 -10 -20 -30 0 -1.5 0 -5 -6 -7\n", ""));
        assert!(
            e.starts_with("bad.bvh:") && e.contains("truncated") && e.contains("frame 2"),
            "{e}"
        );
        let e = err(&lf.replace("0 1 2 10 20 30", "0 1 2 NaN 20 30"));
        assert!(e.starts_with("bad.bvh:19:") && e.contains("`NaN`"), "{e}");
        let e = err(&lf.replace("0 1 2 10 20 30", "0 1 2 1e300 20 30"));
        assert!(e.starts_with("bad.bvh:19:"), "{e}");
        let e = err(&lf.replace(
            "CHANNELS 6 Xposition Yposition Zposition Xrotation",
            "CHANNELS 5 Xposition Yposition Zposition Xrotation",
        ));
        assert!(
            e.starts_with("bad.bvh:9:") && e.contains("`Yrotation` is not a BVH channel")
                || e.contains("expected"),
            "{e}"
        );
        let e = err(&lf.replace(
            "0 1 2 10 20 30 0 -1 0 5 6 7",
            "0 1 2 10 20 30 0 -1 0 5 6 7 8",
        ));
        // The line with one value too many is blamed, not the end of the file.
        assert!(
            e.starts_with("bad.bvh:19:")
                && e.contains("holds 13 values")
                && e.contains("12 channels"),
            "{e}"
        );
        // A byte-order mark is not part of `HIERARCHY`.
        assert!(parse_bvh(&format!("\u{feff}{lf}"), "bom.bvh", BvhOptions::default()).is_ok());
        let e = err(&lf.replace("Frame Time: .0083333", "Frame Time: 0.000001"));
        assert!(
            e.contains("frame time 0.000001 s is not above 0.00001"),
            "{e}"
        );
        let long = format!("1{}", "0".repeat(300));
        let e = err(&lf.replace(
            "0 1 2 10 20 30 0 -1 0 5 6 7",
            &format!("0 1 2 10 20 30 0 -1 0 5 6 {long}"),
        ));
        assert!(e.len() < 200 && e.contains("301 characters"), "{e}");
        let e = err(&lf.replace("Frames: 2", "Frames: -2"));
        assert!(e.starts_with("bad.bvh:17:"), "{e}");
        let e = err(&lf.replace("Frame Time: .0083333", "Frame Time: 0"));
        assert!(e.contains("frame time"), "{e}");
        assert!(err("").contains("file ends"));
        assert!(err("HIERARCHY\nROOT").contains("file ends"));
    }

    #[test]
    fn random_bytes_and_mutations_never_panic() {
        let mut rng = glove_data::SplitMix64::new(7);
        let base = SMALL.as_bytes();
        for _ in 0..20_000 {
            let mut bytes = base.to_vec();
            let edits = 1 + rng.next_u64() % 4;
            for _ in 0..edits {
                let at = (rng.next_u64() as usize) % bytes.len();
                match rng.next_u64() % 3 {
                    0 => bytes[at] = (rng.next_u64() & 0xFF) as u8,
                    1 => {
                        bytes.truncate(at);
                    }
                    _ => bytes.insert(at, b"{} -.e9\n"[(rng.next_u64() % 8) as usize]),
                }
                if bytes.is_empty() {
                    break;
                }
            }
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse_bvh(
                &text,
                "fuzz.bvh",
                BvhOptions {
                    drop_first_frame: rng.next_u64().is_multiple_of(2),
                },
            );
        }
    }
}

#[cfg(test)]
mod real_data {
    use super::*;
    use puppetry_testdata::mocap;

    #[test]
    fn reads_the_cmu_walk() {
        let Some(p) = mocap("02_01.bvh") else { return };
        let clip = load_bvh(&p, BvhOptions::default()).unwrap();
        assert_eq!(clip.skeleton.len(), 31);
        assert_eq!(clip.skeleton.channel_count(), 96);
        assert_eq!(clip.frames.len(), 343);
        assert!((clip.fps() - 120.0).abs() < 0.01);
        assert_eq!(clip.skeleton.leaves().len(), 7);
        // Hips about 17-18 units up.
        let y = clip.frames[0].translations[0][1];
        assert!((15.0..20.0).contains(&y), "{y}");
        let text = write_bvh(&clip);
        let back = parse_bvh(&text, "back", BvhOptions::default()).unwrap();
        for (a, b) in back
            .raw_channels
            .unwrap()
            .iter()
            .flatten()
            .zip(clip.raw_channels.as_ref().unwrap().iter().flatten())
        {
            assert!((a - b).abs() <= 5e-7, "{a} vs {b}");
        }
    }

    #[test]
    fn reads_the_cmu_jumps_and_drops_the_t_pose() {
        let Some(p) = mocap("01_01.bvh") else { return };
        let all = load_bvh(&p, BvhOptions::default()).unwrap();
        let clip = load_bvh(
            &p,
            BvhOptions {
                drop_first_frame: true,
            },
        )
        .unwrap();
        assert_eq!(all.frames.len(), 2752);
        assert_eq!(clip.frames.len(), 2751);
        assert!((clip.frame_time - 0.0083333).abs() < 1e-9);
        assert!(clip.skeleton.find("LFingers").is_some());
        assert_eq!(clip.frames[0], all.frames[1]);
    }
}
