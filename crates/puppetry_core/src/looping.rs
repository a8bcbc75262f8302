//! Cutting a motion-capture take of several cycles into a seamless loop of whole cycles, so that a user shown
//! the clip looping mimics a walk rather than the jump at the seam.

use crate::analysis::{ClipAnalysis, clip_loops};
use crate::math::Quat;
use crate::skeleton::Clip;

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
}

/// Cut the longest run of whole cycles whose ends match best, and spread the small remaining difference
/// across the loop so it closes exactly. Horizontal root travel is kept (a loop moves forward by its stride).
///
/// # Errors
/// When the clip holds less than one whole cycle.
pub fn make_loop(clip: &Clip, analysis: &ClipAnalysis) -> Result<LoopCut, String> {
    let n = clip.frames.len();
    let per = analysis.period / clip.frame_time;
    let cycles = (n as f64 / per).floor() as usize;
    if cycles == 0 {
        return Err(format!(
            "the clip holds {:.2} s, less than one gait cycle of {:.2} s; nothing to loop",
            clip.duration(),
            analysis.period
        ));
    }
    let distance = |a: usize, b: usize| -> f64 {
        let (fa, fb) = (&clip.frames[a], &clip.frames[b]);
        fa.rotations
            .iter()
            .zip(&fb.rotations)
            .map(|(p, q)| p.conjugate().mul_quat(*q).angle())
            .sum::<f64>()
            + 0.05 * (fa.translations[0][1] - fb.translations[0][1]).abs()
    };
    let mut best: Option<(f64, usize, usize, usize)> = None;
    for c in (1..=cycles).rev() {
        let len = (c as f64 * per).round() as usize;
        if len >= n {
            continue;
        }
        // Search a little around the exact period length too, for the best-matching seam.
        for l in len.saturating_sub(2)..=(len + 2).min(n - 1) {
            for s in 0..n - l {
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
    let (err, start, len, c) = best.ok_or("the clip is too short to cut a loop from")?;
    // Corrections that take frame start+len onto frame start, spread linearly.
    let first = &clip.frames[start];
    let after = &clip.frames[start + len];
    let corr: Vec<Quat> = after
        .rotations
        .iter()
        .zip(&first.rotations)
        .map(|(a, f)| a.conjugate().mul_quat(*f))
        .collect();
    let dy = first.translations[0][1] - after.translations[0][1];
    let mut frames = Vec::with_capacity(len);
    for i in 0..len {
        let s = i as f64 / len as f64;
        let mut p = clip.frames[start + i].clone();
        for (j, r) in p.rotations.iter_mut().enumerate() {
            *r = r.mul_quat(Quat::IDENTITY.slerp(corr[j], s)).normalize();
        }
        p.translations[0][1] += dy * s;
        frames.push(p);
    }
    let out = Clip {
        name: format!("{}_loop", clip.name),
        skeleton: clip.skeleton.clone(),
        frame_time: clip.frame_time,
        frames,
        raw_channels: None,
    };
    debug_assert!(clip_loops(&out) || len < 8);
    Ok(LoopCut {
        clip: out,
        start,
        frames: len,
        cycles: c,
        seam_error_degrees: err.to_degrees(),
    })
}
