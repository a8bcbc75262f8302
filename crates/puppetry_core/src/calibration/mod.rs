//! The calibration stage (the paper's section 4): from a reference clip and a glove recording of the user
//! mimicking it, find the periods, classify every generalized coordinate (full cycle, half cycle,
//! exceptional), match end effectors to fingers by velocity direction, synchronize by tips and pits, measure
//! phase shifts, and fit the increasing and decreasing mapping functions.
//!
//! The stages, one file each: `drivers` (drivers and periods), `matching` (topology matching), `sync`
//! (synchronization by tips and pits, over the `warp`), `phase` (phase shifts and each joint's delayed driver), `fit`
//! (classification and the mapping functions), then `quality`. The result is the [`model`], which is all the
//! controller depends on; `file` reads and writes it, `validate` checks it, `report` says it.

mod choice;
mod crossval;
mod cycle;
mod drivers;
mod error;
mod file;
mod fit;
mod matching;
pub mod model;
mod options;
mod phase;
mod quality;
mod report;
mod sync;
mod validate;
mod warp;

pub use crossval::{CrossValidation, cross_validate};
pub use error::CalibrationError;
pub use file::CalibrationFileError;
pub(crate) use file::read_version;
pub use model::{
    CALIBRATION_VERSION, CalibratedDriver, Calibration, Category, ControlSettings,
    CoordinateMapping, DelayedDriver, DriverCycle, DriverSignal, EffectorMatch, Mapping, Quality,
};
pub use options::{CalibrationOptions, MAX_CHOSEN_HYSTERESIS, MIN_MATCH_SCORE, WIDER_TURN};
pub use quality::POOR_QUALITY_DEGREES;

use crate::reference::Reference;
use drivers::read_drivers;
use fit::{FitInputs, fit_coordinates};
use glove_data::Recording;
use matching::match_limbs;
use phase::{joint_delayed_drivers, phase_shifts};
use quality::{check_legs_driven, measure_quality};
use sync::synchronize;

/// Calibrate against a prepared reference clip (see [`crate::calibrate`]). The paper's stages, in order: drivers and
/// periods (`read_drivers`), topology matching (`match_limbs`), synchronization (`synchronize`), phase shifts
/// (`phase_shifts`), the delayed driver of each joint (`joint_delayed_drivers`), classification and fitting
/// (`fit_coordinates`), then the checks and the quality measured on the recording.
///
/// # Errors
/// As [`crate::calibrate`].
pub fn calibrate_reference(
    reference: &Reference,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrationError> {
    let clip = &reference.clip;
    let analysis = &reference.analysis;
    let drivers = read_drivers(analysis, recording, options)?;
    let mut matching = match_limbs(analysis, clip, &drivers, options)?;
    let (warps, driver_cals) = synchronize(analysis, clip, &drivers, &matching)?;
    let effector_delay = phase_shifts(analysis, clip, drivers.hop, &mut matching);
    let (delayed_drivers, joint_delayed_driver) =
        joint_delayed_drivers(analysis, clip, drivers.hop, &matching, &effector_delay);
    let wider = wider_turn(options);
    let carried = carried_turns(options);
    let carried_wider = wider.as_ref().and_then(carried_turns);
    let mut inputs = FitInputs::new(
        analysis,
        clip,
        &drivers,
        &warps,
        &driver_cals,
        &delayed_drivers,
        &joint_delayed_driver,
        options,
    );
    let (u, user_lag, assignment) = (&drivers.u, matching.user_lag, &matching.assignment);
    let (period, warnings, sk) = (analysis.period, Vec::new(), &clip.skeleton);
    let n_eff = analysis.effectors.len();
    let leaves: Vec<usize> = analysis.effectors.iter().map(|e| e.joint).collect();
    let effectors = (0..n_eff)
        .map(|e| EffectorMatch {
            joint: leaves[e],
            name: sk.joints[leaves[e]].name.clone(),
            driver: assignment[e].0,
            score: assignment[e].1,
            delay: effector_delay[e],
        })
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut cal = Calibration {
        version: CALIBRATION_VERSION,
        clip_name: clip.name.clone(),
        reference: reference.describe(),
        skeleton: clip.skeleton.clone(),
        basis: analysis.basis.clone(),
        clip_period: period,
        clip_loops: analysis.loops,
        stride_length: analysis.stride_length,
        stride_measured: analysis.stride_measured,
        heading: analysis.heading,
        travel_joint: analysis.body.travel_joint,
        drivers: driver_cals.clone(),
        delayed_drivers: delayed_drivers.clone(),
        coordinates: Vec::new(),
        effectors,
        feet: crate::feet::find_feet(analysis, clip, &joint_delayed_driver),
        user_lag,
        wrist_yaw: mean(&u.yaw),
        wrist_height: mean(&u.wrist_y),
        settings: options.control.clone(),
        quality: Quality::default(),
        warnings,
    };
    fit_whole(&mut cal, &inputs);
    check_legs_driven(&cal, analysis)?;
    let mut evidence = choice::choose_mappings(&mut cal, &inputs, recording, None);
    let turn_chosen = keep_if_closer(
        &mut cal,
        (&mut inputs, &mut evidence),
        wider.as_ref(),
        recording,
    );
    let carry = if turn_chosen {
        carried_wider.as_ref()
    } else {
        carried.as_ref()
    };
    keep_if_closer(&mut cal, (&mut inputs, &mut evidence), carry, recording);
    cal.validate().map_err(CalibrationError::Invalid)?;
    cal.quality = measure_quality(&cal, analysis, recording, &warps);
    // Judged as the quality is, allowing for the warp's timing; measured only where the choice's own figure (at
    // the warp's time, which reads no lower) says the mimicry may have changed.
    let held_out = cal
        .held_out_degrees()
        .filter(|&at_warp| {
            at_warp > POOR_QUALITY_DEGREES && cal.quality.rms_degrees <= POOR_QUALITY_DEGREES
        })
        .and_then(|_| choice::held_out_within_spread(&cal, &inputs, recording));
    if let Some(held_out) = held_out
        && held_out > POOR_QUALITY_DEGREES
    {
        cal.warnings.push(format!(
            "the mapping fits this recording (RMS {:.1} deg) but not the cycles of it each half's fit never saw \
             ({held_out:.1} deg): the mimicry changed within the recording (the fingers followed the clip one way, \
             then another); calibrate again following one limb per finger the whole time",
            cal.quality.rms_degrees
        ));
    }
    if cal.quality.rms_degrees > POOR_QUALITY_DEGREES {
        cal.warnings.push(format!(
            "the mapping reproduces clip {:?} poorly even on this recording (RMS {:.1} deg, worst {}): the \
             fingers may not follow one limb each (a two-footed hop, where the legs move together, is mimicked \
             better with the wrist); calibrate again following one leg per finger",
            cal.clip_name,
            cal.quality.rms_degrees,
            cal.quality.worst.as_ref().map_or("-", |w| w.0.as_str())
        ));
    }
    Ok(cal)
}

/// The options with the wider soft turn the calibration also tries ([`CalibrationOptions::choose_hysteresis`]),
/// or `None` where it tries none (the choice off, or the given turn already as wide as the choice goes).
fn wider_turn(options: &CalibrationOptions) -> Option<CalibrationOptions> {
    let h = options.control.hysteresis;
    let wide = (h * options::WIDER_TURN).min(options::MAX_CHOSEN_HYSTERESIS);
    (options.choose_hysteresis && wide > h).then(|| {
        let mut wider = options.clone();
        wider.control.hysteresis = wide;
        wider
    })
}

/// The options with the limb carried through the fingers' turns, which the calibration also tries
/// ([`CalibrationOptions::choose_carry`]), or `None` where it tries none (the choice off, or the carry given).
fn carried_turns(options: &CalibrationOptions) -> Option<CalibrationOptions> {
    (options.choose_carry && !options.control.carry_turns).then(|| {
        let mut carried = options.clone();
        carried.control.carry_turns = true;
        carried
    })
}

/// `cal` fitted and chosen again under the `candidate` options (differing in the control settings), kept with
/// its inputs and its choice's folds where its mappings as chosen measure closer on cycles each fit never saw.
/// Returns whether it was kept.
fn keep_if_closer<'a>(
    cal: &mut Calibration,
    (inputs, evidence): (&mut FitInputs<'a>, &mut Option<[choice::FoldEvidence; 2]>),
    candidate: Option<&'a CalibrationOptions>,
    recording: &Recording,
) -> bool {
    let Some(candidate) = candidate else {
        return false;
    };
    let candidate_inputs = inputs.with_options(candidate);
    let (fitted, folds) = refitted(cal, &candidate_inputs, recording, evidence.as_ref());
    let closer = matches!(
        (fitted.held_out_degrees(), cal.held_out_degrees()),
        (Some(c), Some(b)) if c < b
    );
    if closer {
        *cal = fitted;
        *inputs = candidate_inputs;
        *evidence = folds;
    }
    closer
}

/// Stage 6 on the whole recording: `cal`'s mapping functions and drivers' cycles fitted on `inputs`, with the
/// control settings they were fitted under.
fn fit_whole(cal: &mut Calibration, inputs: &FitInputs) {
    cal.coordinates = fit_coordinates(inputs, None);
    for (dc, cycle) in cal.drivers.iter_mut().zip(inputs.driver_cycles(None)) {
        dc.cycle = cycle;
    }
    cal.settings = inputs.options.control.clone();
}

/// `cal` fitted again on `inputs` (whose options differ in the control settings), and each coordinate's
/// mapping chosen again on cycles each fit never saw, with the choice's folds. The fit reads the hysteresis
/// alone of the control settings: where that is the same, the fitted mapping functions and cycles are kept, and
/// the choice takes the folds `earlier` measured on them (`cal`'s own) and replays only the per-bend mapping.
fn refitted(
    cal: &Calibration,
    inputs: &FitInputs,
    recording: &Recording,
    earlier: Option<&[choice::FoldEvidence; 2]>,
) -> (Calibration, Option<[choice::FoldEvidence; 2]>) {
    let mut fitted = cal.clone();
    let reuse = if inputs.options.control.hysteresis == cal.settings.hysteresis {
        fitted.settings = inputs.options.control.clone();
        earlier
    } else {
        fit_whole(&mut fitted, inputs);
        None
    };
    let folds = choice::choose_mappings(&mut fitted, inputs, recording, reuse);
    (fitted, folds)
}

/// What the calibration's unit tests share.
#[cfg(test)]
pub(super) mod test_support {
    /// The authored biped walk prepared as a reference, and the default realistic player's 20 s take of it.
    pub(crate) fn authored_walk_take() -> (
        crate::reference::Reference,
        crate::tools::player::PlayerTake,
    ) {
        authored_take(crate::tools::author::biped_walk(60.0), false)
    }

    /// A clip that loops prepared as a reference, and the default realistic player's 20 s take of it, with two
    /// fingers or with the `wrist`.
    pub(crate) fn authored_take(
        clip: crate::Clip,
        wrist: bool,
    ) -> (
        crate::reference::Reference,
        crate::tools::player::PlayerTake,
    ) {
        let reference = crate::reference::prepare_reference_fixed(
            clip,
            Default::default(),
            &Default::default(),
        )
        .unwrap();
        let player = crate::tools::player::PlayerSettings {
            seconds: 20.0,
            wrist,
            ..Default::default()
        };
        let take =
            crate::tools::player::play(&reference.clip, &reference.analysis, &player).unwrap();
        (reference, take)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wider_turn_is_kept_only_where_it_measures_closer_on_cycles_never_fitted() {
        let (reference, take) = test_support::authored_walk_take();
        let pinned = |h: f64| {
            let mut o = CalibrationOptions {
                choose_hysteresis: false,
                choose_carry: false,
                ..Default::default()
            };
            o.control.hysteresis = h;
            calibrate_reference(&reference, &take.recording, &o).unwrap()
        };
        let (narrow, wide) = (pinned(0.1), pinned(0.2));
        assert_eq!(narrow.settings.hysteresis, 0.1);
        assert_eq!(wide.settings.hysteresis, 0.2);
        let o = CalibrationOptions {
            choose_carry: false,
            ..Default::default()
        };
        let chosen = calibrate_reference(&reference, &take.recording, &o).unwrap();
        let (n, w) = (
            narrow.held_out_degrees().unwrap(),
            wide.held_out_degrees().unwrap(),
        );
        let expected = if w < n { 0.2 } else { 0.1 };
        assert_eq!(
            chosen.settings.hysteresis, expected,
            "held out {n} at 0.1, {w} at 0.2"
        );
        assert_eq!(chosen.held_out_degrees().unwrap(), n.min(w));
        // The report says the width it chose.
        let line = chosen.mapping_choice().unwrap();
        assert!(
            line.ends_with(&format!(
                "blended over {:.0}% of its range",
                100.0 * expected
            )),
            "{line}"
        );
        // A given turn as wide as the choice goes is not widened further.
        let mut o = CalibrationOptions::default();
        o.control.hysteresis = options::MAX_CHOSEN_HYSTERESIS;
        assert!(wider_turn(&o).is_none());
        o.control.hysteresis = 0.2;
        assert_eq!(
            wider_turn(&o).map(|w| w.control.hysteresis),
            Some(options::MAX_CHOSEN_HYSTERESIS)
        );
    }

    #[test]
    fn the_carry_through_turns_is_kept_only_where_it_measures_closer_on_cycles_never_fitted() {
        // RobotExpressive's jump: an IK rig's hop, mimicked with the wrist, whose turns the carry changes.
        let Some(path) = puppetry_testdata::mocap("RobotExpressive.glb") else {
            return;
        };
        let selector = crate::ClipSelector::parse("Jump");
        let clip = crate::load_gltf_clip(path, &selector, 60.0).unwrap();
        let (reference, take) = test_support::authored_take(clip, true);
        let calibrated = |choose_carry: bool, carry_turns: bool| {
            let mut o = CalibrationOptions {
                choose_carry,
                ..Default::default()
            };
            o.control.carry_turns = carry_turns;
            calibrate_reference(&reference, &take.recording, &o).unwrap()
        };
        let (plain, carried, chosen) = (
            calibrated(false, false),
            calibrated(false, true),
            calibrated(true, false),
        );
        assert!(!plain.settings.carry_turns && carried.settings.carry_turns);
        // The carry changes no fit, only the control: the same mapping functions.
        assert_eq!(plain.settings.hysteresis, carried.settings.hysteresis);
        let (p, c) = (
            plain.held_out_degrees().unwrap(),
            carried.held_out_degrees().unwrap(),
        );
        assert_ne!(p, c, "the hop's turns are carried: the measure must see it");
        assert_eq!(
            chosen.settings.carry_turns,
            c < p,
            "held out {p} plain, {c} carried"
        );
        assert_eq!(chosen.held_out_degrees().unwrap(), p.min(c));
        let line = chosen.mapping_choice().unwrap();
        assert_eq!(
            line.ends_with(", the limb carried on from where a finger turns"),
            c < p,
            "{line}"
        );
        // A given carry is not tried again.
        let mut o = CalibrationOptions::default();
        assert!(carried_turns(&o).is_some());
        o.control.carry_turns = true;
        assert!(carried_turns(&o).is_none());
    }
}
