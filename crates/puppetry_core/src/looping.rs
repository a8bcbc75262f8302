//! Cutting a motion-capture take of several cycles into a seamless loop of whole cycles, so that a user shown
//! the clip looping mimics a walk rather than the jump at the seam.

use crate::analysis::{ClipAnalysis, frame_distance};
use crate::rotation::RotationExt;
use crate::skeleton::{Clip, Pose};
use glam::DQuat;

/// The most whole cycles a loop cut from a take holds: a player follows a few cycles on screen, not a whole
/// long take (the best-matching seam is searched over the whole take).
pub const MAX_LOOP_CYCLES: usize = 4;

/// The result of [`make_loop`].
#[derive(Clone, Debug)]
pub struct LoopCut {
    /// The seamless clip.
    pub clip: Clip,
    /// First frame taken from the source.
    pub start: usize,
    /// Number of frames (the loop's period in frames).
    pub frames: usize,
    /// Whole gait cycles in the loop.
    pub cycles: usize,
    /// Sum of joint rotation differences across the seam before correction, degrees.
    pub seam_error_degrees: f64,
    /// Whether the clip already looped and was passed through unchanged.
    pub unchanged: bool,
}

impl LoopCut {
    /// What was used, in words: "2 cycles, 0.40-2.60 s of the take" or "the clip already loops".
    pub fn describe(&self) -> String {
        if self.unchanged {
            return format!(
                "the clip already loops ({:.2} s, used whole)",
                self.clip.duration()
            );
        }
        let dt = self.clip.frame_time;
        format!(
            "{} cycle{}, {:.2}-{:.2} s of the take",
            self.cycles,
            if self.cycles == 1 { "" } else { "s" },
            self.start as f64 * dt,
            (self.start + self.frames) as f64 * dt
        )
    }
}

/// Cut the longest run of whole cycles from the part of the take where the limbs move (a standing start and a
/// stop left out) whose ends match best, and spread the small remaining difference across the loop so it
/// closes exactly. Horizontal travel is kept (a loop moves forward by its stride). A clip that already loops
/// is returned unchanged.
///
/// # Errors
/// When the moving part of the clip holds less than one whole cycle.
pub fn make_loop(clip: &Clip, analysis: &ClipAnalysis) -> Result<LoopCut, String> {
    make_loop_within(clip, analysis, MAX_LOOP_CYCLES)
}

/// How many whole cycles a loop cut from the moving part of `clip` can hold (0: less than one); a clip that
/// already loops is used whole, so this is its cycles.
pub fn whole_cycles(clip: &Clip, analysis: &ClipAnalysis) -> usize {
    if analysis.loops {
        return (clip.duration() / analysis.period).round().max(1.0) as usize;
    }
    let per = analysis.period / clip.frame_time;
    let (a0, a1) = analysis.active;
    // The seam frame (start + len) must exist, so a window uses len + 1 frames.
    let span = a1.saturating_sub(a0);
    ((span.saturating_sub(1)) as f64 / (per - 2.0).max(1.0)).floor() as usize
}

/// [`make_loop`] with a loop of at most `max_cycles` whole cycles (at least 1; [`MAX_LOOP_CYCLES`] by default).
///
/// # Errors
/// As [`make_loop`].
pub fn make_loop_within(
    clip: &Clip,
    analysis: &ClipAnalysis,
    max_cycles: usize,
) -> Result<LoopCut, String> {
    let n = clip.frames.len();
    if analysis.loops {
        return Ok(LoopCut {
            clip: clip.clone(),
            start: 0,
            frames: n,
            cycles: whole_cycles(clip, analysis),
            seam_error_degrees: 0.0,
            unchanged: true,
        });
    }
    let body = &analysis.body;
    let (a0, a1) = analysis.active;
    let span = a1.saturating_sub(a0);
    let cycles = whole_cycles(clip, analysis).min(max_cycles.max(1));
    if cycles == 0 {
        return Err(format!(
            "the moving part of the clip holds {:.2} s, less than one gait cycle of {:.2} s; nothing to loop",
            span as f64 * clip.frame_time,
            analysis.period
        ));
    }
    let (err, start, len, c) = best_seam(clip, analysis, cycles)?;
    let frames = closed_frames(clip, body, start, len);
    let out = Clip {
        name: format!("{}_loop", clip.name),
        skeleton: clip.skeleton.clone(),
        frame_time: clip.frame_time,
        frames,
        raw_channels: None,
    };
    Ok(LoopCut {
        clip: out,
        start,
        frames: len,
        cycles: c,
        seam_error_degrees: err.to_degrees(),
        unchanged: false,
    })
}

/// The window of whole cycles (the most of them, at most `cycles`) whose seam matches best: its seam
/// distance, start frame, length in frames and cycles. Lengths a little around the exact period are tried too.
fn best_seam(
    clip: &Clip,
    analysis: &ClipAnalysis,
    cycles: usize,
) -> Result<(f64, usize, usize, usize), String> {
    let per = analysis.period / clip.frame_time;
    let (a0, a1) = analysis.active;
    let distance = |a: usize, b: usize| frame_distance(clip, &analysis.body, a, b);
    let mut best: Option<(f64, usize, usize, usize)> = None;
    for c in (1..=cycles).rev() {
        let len = (c as f64 * per).round() as usize;
        for l in len.saturating_sub(2)..=len + 2 {
            if a0 + l >= a1 {
                continue;
            }
            for s in a0..a1 - l {
                let d = distance(s, s + l);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, s, l, c));
                }
            }
        }
        if best.is_some() {
            break;
        }
    }
    best.ok_or_else(|| {
        format!(
            "the clip is too short to cut a loop of whole {:.2} s cycles from",
            analysis.period
        )
    })
}

/// The frames `start..start + len`, with the corrections that take frame `start + len` onto frame `start`
/// spread linearly over them: rotations, and the translations that are not travel (the bob, feet animated by
/// translation), so that the loop closes.
fn closed_frames(clip: &Clip, body: &crate::body::Body, start: usize, len: usize) -> Vec<Pose> {
    let first = &clip.frames[start];
    let after = &clip.frames[start + len];
    let corr: Vec<DQuat> = after
        .rotations
        .iter()
        .zip(&first.rotations)
        .map(|(a, f)| a.conjugate().mul_quat(*f))
        .collect();
    let dt: Vec<[f64; 3]> = first
        .translations
        .iter()
        .zip(&after.translations)
        .enumerate()
        .map(|(j, (f, a))| {
            let mut d = [0.0; 3];
            for k in 0..3 {
                if !body.travel_axes[j][k] {
                    d[k] = f[k] - a[k];
                }
            }
            d
        })
        .collect();
    let mut frames = Vec::with_capacity(len);
    for i in 0..len {
        let s = i as f64 / len as f64;
        let mut p = clip.frames[start + i].clone();
        for (j, r) in p.rotations.iter_mut().enumerate() {
            *r = r
                .mul_quat(DQuat::IDENTITY.slerp(corr[j], s))
                .unit_or_identity();
        }
        for (t, d) in p.translations.iter_mut().zip(&dt) {
            for k in 0..3 {
                t[k] += d[k] * s;
            }
        }
        frames.push(p);
    }
    frames
}
