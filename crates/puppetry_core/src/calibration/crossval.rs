//! A self-check on cycles the mapping never fitted: the calibration's quality
//! ([`super::model::Quality`]) is measured on the recording it was fitted to, in-sample. Here the recording is
//! cut in two halves at a whole number of the fingers' cycles; a calibration fitted on each half alone drives
//! the other half, and is compared with the clip at the time the user followed there, as that fit reads the
//! user (its limb matching and lag, applied to the other half's tips and pits). The two halves' errors
//! together are the quality on cycles it never fitted.

use super::drivers::read_drivers;
use super::error::CalibrationError;
use super::matching::match_limbs;
use super::model::Quality;
use super::options::CalibrationOptions;
use super::quality::measure_quality;
use super::sync::synchronize;
use crate::reference::Reference;
use glove_data::Recording;

/// The quality of a calibration on cycles it never fitted, beside its in-sample quality.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossValidation {
    /// RMS error over the driven rotation coordinates, degrees, on the recording it was fitted to.
    pub in_sample_degrees: f64,
    /// The same, each half driven by the calibration fitted on the other: both halves' samples together.
    pub held_out_degrees: f64,
    /// Each half's held-out RMS, degrees (first half, second half).
    pub folds: [f64; 2],
    /// Where the recording was cut, seconds from its first sample.
    pub cut: f64,
}

/// Where a recording of `duration` seconds is cut in two: at a whole number of `period`s nearest its middle,
/// seconds from its start.
pub(super) fn cut_at(duration: f64, period: f64) -> f64 {
    let half = duration / 2.0;
    if period > 0.0 {
        (half / period).round().max(1.0) * period
    } else {
        half
    }
}

/// The recording's two halves, cut at a whole number of `period`s nearest its middle.
fn halves(recording: &Recording, period: f64) -> Option<(Recording, Recording, f64)> {
    let start = recording.samples.first()?.time;
    let cut = cut_at(recording.duration(), period);
    let (a, b): (Vec<_>, Vec<_>) = recording.samples.iter().partition(|s| s.time - start < cut);
    Some((Recording { samples: a }, Recording { samples: b }, cut))
}

/// The clip time the user followed at each sample of `test`, as the fit on `train` reads the user: its limb
/// matching (which finger follows which limb, and the user's lag) applied to `test`'s tips and pits. A clip
/// whose limbs can be matched two ways (a trot's diagonal pairs) is then judged by the reading the fit made,
/// not penalized for the other.
fn followed(
    reference: &Reference,
    train: &Recording,
    test: &Recording,
    options: &CalibrationOptions,
) -> Result<Vec<super::warp::Warp>, CalibrationError> {
    let analysis = &reference.analysis;
    let drivers = read_drivers(analysis, train, options)?;
    let matching = match_limbs(analysis, &reference.clip, &drivers, options)?;
    let test_drivers = read_drivers(analysis, test, options)?;
    Ok(synchronize(analysis, &reference.clip, &test_drivers, &matching)?.0)
}

/// `cal`'s quality on `test`, against the clip at the times `warps` say the user followed.
fn quality_on(
    cal: &super::model::Calibration,
    reference: &Reference,
    test: &Recording,
    warps: &[super::warp::Warp],
) -> Result<Quality, CalibrationError> {
    let analysis = &reference.analysis;
    if warps.len() != cal.drivers.len() {
        return Err(CalibrationError::Invalid(format!(
            "the held-out half has {} drivers where the calibration has {}",
            warps.len(),
            cal.drivers.len()
        )));
    }
    Ok(measure_quality(cal, analysis, test, warps))
}

/// Fit on each half of `recording` and measure on the other (see the module docs); `full` is the calibration
/// fitted on the whole of it (its in-sample quality and the fingers' period).
///
/// # Errors
/// When a half cannot be calibrated (too short: each half needs what a calibration needs, at least two clip
/// periods) or synchronized.
pub fn cross_validate(
    reference: &Reference,
    recording: &Recording,
    full: &super::model::Calibration,
    options: &CalibrationOptions,
) -> Result<CrossValidation, CalibrationError> {
    let finger_period = full
        .drivers
        .first()
        .map_or(reference.analysis.period, |d| d.period);
    let Some((a, b, cut)) = halves(recording, finger_period) else {
        return Err(CalibrationError::TooShort {
            seconds: 0.0,
            needed: 4.0 * reference.analysis.period,
        });
    };
    let mut folds = [0.0; 2];
    let (mut squares, mut samples) = (0.0, 0usize);
    for (k, (train, test)) in [(&a, &b), (&b, &a)].into_iter().enumerate() {
        let cal = super::calibrate_reference(reference, train, options)?;
        let warps = followed(reference, train, test, options)?;
        let q = quality_on(&cal, reference, test, &warps)?;
        folds[k] = q.rms_degrees;
        squares += q.rms_degrees.powi(2) * q.samples as f64;
        samples += q.samples;
    }
    Ok(CrossValidation {
        in_sample_degrees: full.quality.rms_degrees,
        held_out_degrees: if samples > 0 {
            (squares / samples as f64).sqrt()
        } else {
            0.0
        },
        folds,
        cut,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_held_out_error_is_measured_on_cycles_the_fit_never_saw() {
        let (reference, take) = super::super::test_support::authored_walk_take();
        let options = CalibrationOptions::default();
        let full =
            super::super::calibrate_reference(&reference, &take.recording, &options).unwrap();
        let cv = cross_validate(&reference, &take.recording, &full, &options).unwrap();
        assert!(cv.held_out_degrees.is_finite() && cv.held_out_degrees > 0.0);
        // Fitting sees its own noise: out of sample the error is not smaller than in sample.
        assert!(cv.held_out_degrees >= 0.9 * cv.in_sample_degrees, "{cv:?}");
        assert!((8.0..12.0).contains(&cv.cut), "{cv:?}");
        // Too short to halve: said, not guessed.
        let short = Recording {
            samples: take.recording.samples[..take.recording.samples.len() / 8].to_vec(),
        };
        assert!(cross_validate(&reference, &short, &full, &options).is_err());
    }
}
