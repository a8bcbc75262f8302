//! Preparing a reference clip from whatever the user brings: a motion-capture take or a loop, Y-up or Z-up,
//! with or without a T-pose reference frame. Everything that shows or analyses a reference clip (calibration,
//! the mimic synthesizers, `apply`, `eval`, the plugin's calibration stage) uses the prepared clip, so the
//! loop the player follows on screen is the loop the calibration was made for.

use crate::analysis::{ClipAnalysis, ClipError, analyse_clip};
use crate::body::{bake_up, detect_up, first_frame_is_reference};
use crate::looping::{LoopCut, MAX_LOOP_CYCLES, make_loop_within};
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
    /// The most whole cycles the loop cut from a raw take holds (`None`:
    /// [`crate::looping::MAX_LOOP_CYCLES`]).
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

/// Prepare a clip as a reference: drop a T-pose reference frame, turn it Y-up, and when it does not loop cut
/// its best loop of whole cycles from the steady part of the take.
///
/// # Errors
/// A clip too short, without periodic limb motion, or with less than one cycle of motion; the message names
/// the clip.
pub fn prepare_reference(
    mut clip: Clip,
    options: PrepareOptions,
    periods: &PeriodSettings,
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
    let name = clip.name.clone();
    let analysis = analyse_clip(&clip, periods)?;
    let most = options.max_loop_cycles.unwrap_or(MAX_LOOP_CYCLES);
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
