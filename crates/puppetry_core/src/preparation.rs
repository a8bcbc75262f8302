//! The preparation every tool and the plugin use: a clip made into the loop the player follows, its length
//! chosen by measured fidelity where a long take leaves a choice (issue 20, item 2), and calibration against
//! it. Apart from [`crate::reference`] (the cutting) and [`crate::calibration`] (the fit) because the choice
//! runs the calibration, and the calibration's convenience [`calibrate`] prepares the clip.

use crate::analysis::ClipError;
use crate::calibration::{
    Calibration, CalibrationError, CalibrationOptions, calibrate_reference, cross_validate,
};
use crate::reference::{PrepareOptions, Reference, prepare_reference_judged};
use crate::signal::PeriodSettings;
use crate::skeleton::Clip;
use crate::tools::mimic::{MimicSettings, synthesize_mimic};
use glove_data::Recording;

/// Seconds of the mimicry each candidate loop is judged on, the same for every candidate (a longer recording
/// fits better whatever the loop: a steady take's loop of nine cycles judged on 36 s measured 1.18 deg against
/// 1.50 for its four cycles on 20 s): twice the calibration stage's 20 s, so that each half of the self-check
/// sees every cycle of the longest loop at least once.
const JUDGING_SECONDS: f64 = 40.0;

/// How well a calibration reproduces a loop on cycles it never fitted, in degrees: the project's mimicry of the
/// loop (`tools::mimic`, the wrist for a hop), calibrated, then [`cross_validate`]d. `None` where the loop
/// cannot be mimicked or calibrated.
pub fn mimicry_self_check(reference: &Reference) -> Option<f64> {
    let settings = MimicSettings {
        seconds: JUDGING_SECONDS,
        wrist: crate::tools::eval::is_hop(reference),
        ..Default::default()
    };
    let recording = synthesize_mimic(&reference.clip, &reference.analysis, &settings).ok()?;
    let options = CalibrationOptions::default();
    let cal = calibrate_reference(reference, &recording, &options).ok()?;
    let check = cross_validate(reference, &recording, &cal, &options).ok()?;
    Some(check.held_out_degrees).filter(|v| v.is_finite())
}

/// Prepare a clip as a reference (see [`prepare_reference_judged`]): a raw take is cut into its best loop of
/// whole cycles, of at most [`crate::looping::MAX_LOOP_CYCLES`] unless the take holds more and that loop
/// measures worse than the longest by [`mimicry_self_check`] (then the longest, at most
/// [`crate::reference::LONGEST_LOOP_CYCLES`]). Deterministic: the loop shown to the player and the one a
/// recording is calibrated against are the same.
///
/// # Errors
/// A clip too short, without periodic limb motion, or with less than one cycle of motion; the message names
/// the clip.
pub fn prepare_reference(
    clip: Clip,
    options: PrepareOptions,
    periods: &PeriodSettings,
) -> Result<Reference, ClipError> {
    prepare_reference_judged(clip, options, periods, Some(&mimicry_self_check))
}

/// Calibrate: match the recording's mimicry to the clip. A clip that does not loop is first prepared as
/// [`prepare_reference`] does (its best loop of whole cycles cut from the take): the recording must have been
/// made against that loop, as the calibration stage and `puppetry mimic` show it.
///
/// # Errors
/// A [`CalibrationError`] saying what was wrong with the clip or the mimicry and what to do.
pub fn calibrate(
    clip: &Clip,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrationError> {
    let reference = prepare_reference(clip.clone(), options.prepare, &options.periods)?;
    calibrate_reference(&reference, recording, options)
}
