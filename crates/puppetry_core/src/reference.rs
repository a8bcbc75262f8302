//! Preparing a reference clip from whatever the user brings: a motion-capture take or a loop, Y-up or Z-up,
//! with or without a T-pose reference frame. Everything that shows or analyses a reference clip (calibration,
//! the mimic synthesizers, `apply`, `eval`, the plugin's calibration stage) uses the prepared clip, so the
//! loop the player follows on screen is the loop the calibration was made for.

use crate::analysis::{ClipAnalysis, ClipError, analyse_clip};
use crate::body::{bake_up, detect_up, first_frame_is_reference};
use crate::looping::{LoopCut, MAX_LOOP_CYCLES, make_loop_within, whole_cycles};
use crate::signal::PeriodSettings;
use crate::skeleton::Clip;

/// How a clip is prepared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct PrepareOptions {
    /// Detect the file's up axis and turn it Y-up. For files without an up convention (BVH); glTF is Y-up and
    /// its armature nodes are baked on import.
    pub detect_up: bool,
    /// Drop the first frame: `Some(true)` always (a known T-pose frame), `Some(false)` never, `None` when it
    /// is detected as a reference pose.
    pub drop_first_frame: Option<bool>,
    /// The most whole cycles the loop cut from a raw take holds. `None`: at most
    /// [`crate::looping::MAX_LOOP_CYCLES`], or, where the take holds more and the preparation is given a judge
    /// ([`crate::prepare_reference`] gives the self-check of the project's mimicry), the longest loop of at most
    /// [`LONGEST_LOOP_CYCLES`] where the shorter one measures worse ([`prepare_reference_judged`]).
    pub max_loop_cycles: Option<usize>,
}

/// A reference clip ready for calibration, with what was done to it.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The looping clip, Y-up.
    pub clip: Clip,
    /// Its analysis.
    pub analysis: ClipAnalysis,
    /// What was done, in words for the report (empty when the clip was used as it came).
    pub notes: Vec<String>,
    /// The loop cut from the take (or the clip passed through).
    pub cut: LoopCut,
}

impl Reference {
    /// One line for the report: what part of the take is used.
    pub fn describe(&self) -> String {
        let mut parts = self.notes.clone();
        parts.push(self.cut.describe());
        parts.join("; ")
    }
}

/// The most whole cycles of a long take the loop may hold when a judge chooses its length: a loop the player
/// follows on screen, not the whole take.
pub const LONGEST_LOOP_CYCLES: usize = 12;

/// How much worse (degrees) the loop of at most [`MAX_LOOP_CYCLES`] may measure than the longest before the
/// longest is taken: the baseline's tolerance on a leg RMS, within which two measures are the same.
pub const LOOP_CHOICE_TOLERANCE_DEGREES: f64 = 0.2;

/// A judge of a loop: how well a calibration on it reproduces cycles it never fitted, in degrees (`None` where
/// it cannot say). [`crate::prepare_reference`] uses the self-check of the project's own mimicry of it.
pub type LoopJudge<'a> = &'a dyn Fn(&Reference) -> Option<f64>;

/// Prepare a clip as a reference, without a judge of the loop's length: a raw take gives its best loop of at
/// most `options.max_loop_cycles` ([`MAX_LOOP_CYCLES`] by default) whole cycles. [`crate::prepare_reference`]
/// is the preparation every tool and the plugin use.
///
/// # Errors
/// As [`prepare_reference_judged`].
pub fn prepare_reference_fixed(
    clip: Clip,
    options: PrepareOptions,
    periods: &PeriodSettings,
) -> Result<Reference, ClipError> {
    prepare_reference_judged(clip, options, periods, None)
}

/// Prepare a clip as a reference: drop a T-pose reference frame, turn it Y-up, and when it does not loop cut
/// its best loop of whole cycles from the steady part of the take. The loop holds at most
/// `options.max_loop_cycles` cycles; left unset, at most [`MAX_LOOP_CYCLES`], unless the take holds more and
/// `judge` measures that loop worse than the longest (at most [`LONGEST_LOOP_CYCLES`]) by more than
/// [`LOOP_CHOICE_TOLERANCE_DEGREES`]: never a shorter loop where that loses fidelity. The choice and both
/// figures are in the reference's notes.
///
/// # Errors
/// A clip too short, without periodic limb motion, or with less than one cycle of motion; the message names
/// the clip.
pub fn prepare_reference_judged(
    mut clip: Clip,
    options: PrepareOptions,
    periods: &PeriodSettings,
    judge: Option<LoopJudge>,
) -> Result<Reference, ClipError> {
    let mut notes = Vec::new();
    let drop = options
        .drop_first_frame
        .unwrap_or_else(|| first_frame_is_reference(&clip));
    if drop && clip.frames.len() > 1 {
        clip.frames.remove(0);
        if let Some(raw) = &mut clip.raw_channels {
            raw.remove(0);
        }
        if options.drop_first_frame.is_none() {
            notes.push("dropped frame 0 (a reference pose)".into());
        }
    }
    if options.detect_up {
        let up = detect_up(&clip);
        if bake_up(&mut clip, up) {
            let axis = if up.x.abs() > 0.5 {
                "X"
            } else if up.y.abs() > 0.5 {
                "Y"
            } else {
                "Z"
            };
            let sign = if up.x + up.y + up.z < 0.0 { "-" } else { "+" };
            notes.push(format!("the file is {sign}{axis}-up; turned Y-up"));
        }
    }
    let analysis = analyse_clip(&clip, periods)?;
    let holds = whole_cycles(&clip, &analysis);
    let Some(judge) = judge.filter(|_| {
        options.max_loop_cycles.is_none() && !analysis.loops && holds > MAX_LOOP_CYCLES
    }) else {
        let most = options.max_loop_cycles.unwrap_or(MAX_LOOP_CYCLES);
        return looped(clip, analysis, most, periods, notes);
    };
    let short = looped(
        clip.clone(),
        analysis.clone(),
        MAX_LOOP_CYCLES,
        periods,
        notes.clone(),
    )?;
    let long = looped(
        clip,
        analysis,
        holds.min(LONGEST_LOOP_CYCLES),
        periods,
        notes,
    )?;
    let (s, l) = (judge(&short), judge(&long));
    let take_long = match (s, l) {
        (Some(s), Some(l)) => s > l + LOOP_CHOICE_TOLERANCE_DEGREES,
        (None, Some(_)) => true,
        _ => false,
    };
    let figure = |v: Option<f64>| v.map_or("not measured".to_string(), |v| format!("{v:.2} deg"));
    let mut chosen = if take_long { long } else { short };
    chosen.notes.push(format!(
        "the take holds {holds} whole cycles; the loop's length chosen by a self-check on cycles each fit never \
         saw: at most {MAX_LOOP_CYCLES} cycles {}, {} cycles {}",
        figure(s),
        holds.min(LONGEST_LOOP_CYCLES),
        figure(l)
    ));
    Ok(chosen)
}

/// The reference of `clip` (analysed as `analysis`) cut to its best loop of at most `most` whole cycles.
fn looped(
    clip: Clip,
    analysis: ClipAnalysis,
    most: usize,
    periods: &PeriodSettings,
    notes: Vec<String>,
) -> Result<Reference, ClipError> {
    let name = clip.name.clone();
    let cut = make_loop_within(&clip, &analysis, most).map_err(|message| ClipError::NoLoop {
        clip: name.clone(),
        message,
    })?;
    let (clip, analysis) = if cut.unchanged {
        (clip, analysis)
    } else {
        let mut looped = cut.clip.clone();
        looped.name = name.clone();
        let a = analyse_clip(&looped, periods)?;
        (looped, a)
    };
    Ok(Reference {
        clip,
        analysis,
        notes,
        cut,
    })
}
