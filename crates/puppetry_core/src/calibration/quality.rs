//! What a fitted calibration is worth: it must drive the legs, and its quality is the controller replayed on
//! the recording against the clip at the synchronized time.

use super::error::CalibrationError;
use super::model::{Calibration, Category, DriverSignal, Quality};
use super::warp::{ClipPoint, Warp};
use crate::analysis::ClipAnalysis;
use crate::coordinates::Coordinate;
use glove_data::Recording;

/// RMS error on the calibration recording itself above which the report warns that the mapping is poor.
pub const POOR_QUALITY_DEGREES: f64 = 8.0;

/// A calibration that drives none of the legs' coordinates moves nothing: refuse it.
pub(super) fn check_legs_driven(
    cal: &Calibration,
    analysis: &ClipAnalysis,
) -> Result<(), CalibrationError> {
    let sk = &cal.skeleton;
    let pelvis = analysis.body.pelvis;
    let legs: Vec<usize> = analysis
        .leg_effectors()
        .into_iter()
        .map(|e| analysis.effectors[e].joint)
        .collect();
    let on_leg = |j: usize| j != pelvis && legs.iter().any(|&l| sk.is_ancestor(j, l));
    let driven = cal
        .coordinates
        .iter()
        .any(|d| d.category != Category::Exceptional && on_leg(d.kind.joint()));
    // A hop moves the body as a whole: the pelvis's bob counts.
    let hop = cal
        .drivers
        .iter()
        .any(|d| d.signal == DriverSignal::WristHeight);
    let bob = hop
        && cal
            .coordinates
            .iter()
            .any(|d| d.category != Category::Exceptional);
    if driven || bob {
        return Ok(());
    }
    Err(CalibrationError::NothingDriven {
        limbs: legs
            .iter()
            .map(|&l| sk.joints[l].name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        period: cal.clip_period,
    })
}

/// Squared errors of each coordinate, summed, with their counts, from [`replay`].
pub(super) struct Errors {
    /// Per coordinate, the sum of squared errors against the clip (radians or clip units).
    pub(super) squares: Vec<f64>,
    /// Per coordinate, the samples compared.
    pub(super) counts: Vec<usize>,
    /// The controller's root speed at each sample compared.
    pub(super) speeds: Vec<f64>,
    /// Samples compared.
    pub(super) samples: usize,
}

/// Which coordinates a [`replay`] compares with the clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Compared {
    /// Those the controller moves ([`super::model::CoordinateMapping::is_driven`]): the quality.
    Driven,
    /// Those with a delayed driver, held at rest or not: the mapping choice, which weighs rest against the
    /// clip's mean cycle for an exceptional one.
    Followable,
}

/// Replay `recording` through the controller on `cal` and compare the `which` coordinates with the clip at the
/// time the user followed (`warps`), at the samples inside `window` (the controller fed from two clip periods
/// before it) after the first 1.5 clip periods it was fed.
pub(super) fn replay(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
    window: super::cycle::Window,
    which: Compared,
) -> Errors {
    let mut ctl = crate::controller::Controller::new(cal.clone());
    // The controller starts two clip periods before the window (its cycle estimates warm), and compares from
    // 1.5 periods after it starts.
    let first = recording.samples.first().map_or(0.0, |s| s.time);
    let fed = window.map_or(first, |(a, _)| first.max(a - 2.0 * cal.clip_period));
    let start = fed + 1.5 * cal.clip_period;
    let end = window.map_or(f64::INFINITY, |(_, b)| b);
    let n = cal.coordinates.len();
    let mut e = Errors {
        squares: vec![0.0; n],
        counts: vec![0; n],
        speeds: Vec::new(),
        samples: 0,
    };
    // Each compared coordinate with its driver.
    let compared: Vec<(usize, usize)> = cal
        .coordinates
        .iter()
        .enumerate()
        .filter(|(_, d)| which == Compared::Followable || d.is_driven())
        .filter_map(|(k, d)| Some((k, cal.delayed_drivers.get(d.delayed_driver?)?.driver)))
        .filter(|&(_, driver)| driver < warps.len())
        .collect();
    let mut clip_points: Vec<Option<ClipPoint>> = vec![None; warps.len()];
    let frames = analysis.curves.first().map_or(0, Vec::len);
    for s in &recording.samples {
        if s.time < fed {
            continue;
        }
        if s.time >= end {
            break;
        }
        let out = ctl.update(s);
        if s.time < start || !super::cycle::inside(window, s.time) {
            continue;
        }
        e.speeds.push(out.speed);
        // The clip time each driver's user followed, once per sample.
        for (p, warp) in clip_points.iter_mut().zip(warps) {
            *p = warp
                .clip_time_at(s.time)
                .map(|(c, _)| ClipPoint::new(c, frames, analysis.frame_time, cal.clip_loops));
        }
        for &(k, driver) in &compared {
            let Some(p) = clip_points[driver] else {
                continue;
            };
            let want = p.value(&analysis.curves[k]);
            let err = out.coordinates[k] - want;
            e.squares[k] += err * err;
            e.counts[k] += 1;
        }
        e.samples += 1;
    }
    e
}

/// Replay the calibration recording through the controller and compare with the clip at the synchronized time.
pub(super) fn measure_quality(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
) -> Quality {
    let Errors {
        squares: mut sq,
        mut counts,
        speeds,
        samples,
    } = replay(cal, analysis, recording, warps, None, Compared::Driven);
    // The quality is in degrees: the rotations only.
    for (k, d) in cal.coordinates.iter().enumerate() {
        if !matches!(d.kind, Coordinate::Rotation { .. }) {
            (sq[k], counts[k]) = (0.0, 0);
        }
    }
    let (mut total, mut n) = (0.0, 0usize);
    let mut per_coordinate = Vec::new();
    for k in 0..sq.len() {
        if counts[k] == 0 {
            continue;
        }
        total += sq[k];
        n += counts[k];
        let rms = (sq[k] / counts[k] as f64).sqrt().to_degrees();
        per_coordinate.push((cal.coordinates[k].kind.name(&cal.skeleton), rms));
    }
    per_coordinate.sort_by(|a, b| b.1.total_cmp(&a.1));
    let worst = per_coordinate.first().cloned();
    let clip_speed = cal.stride_length / cal.clip_period;
    let mean_speed = speeds.iter().sum::<f64>() / speeds.len().max(1) as f64;
    Quality {
        rms_degrees: if n > 0 {
            (total / n as f64).sqrt().to_degrees()
        } else {
            0.0
        },
        worst,
        speed_error: if clip_speed > 0.0 {
            (mean_speed - clip_speed).abs() / clip_speed
        } else {
            0.0
        },
        per_coordinate,
        samples,
    }
}
