//! What a fitted calibration is worth: it must drive the legs, and its quality is the controller replayed on
//! the recording against the clip at the synchronized time.

use super::error::CalibrationError;
use super::model::{Calibration, Category, DriverSignal, Quality};
use super::warp::{Warp, clip_value};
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

/// Replay the calibration recording through the controller and compare with the clip at the synchronized time.
pub(super) fn measure_quality(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
) -> Quality {
    let mut ctl = crate::controller::Controller::new(cal.clone());
    let start = recording.samples.first().map_or(0.0, |s| s.time) + 1.5 * cal.clip_period;
    let mut sq = vec![0.0; cal.coordinates.len()];
    let mut counts = vec![0usize; cal.coordinates.len()];
    let mut speeds = Vec::new();
    let mut samples = 0;
    for s in &recording.samples {
        let out = ctl.update(s);
        if s.time < start {
            continue;
        }
        speeds.push(out.speed);
        for (k, d) in cal.coordinates.iter().enumerate() {
            if d.category == Category::Exceptional || !matches!(d.kind, Coordinate::Rotation { .. })
            {
                continue;
            }
            let Some(ch) = d.delayed_driver else { continue };
            let warp = &warps[cal.delayed_drivers[ch].driver];
            let Some((c, _)) = warp.clip_time_at(s.time) else {
                continue;
            };
            let want = clip_value(&analysis.curves[k], c, analysis.frame_time, cal.clip_loops);
            let e = out.coordinates[k] - want;
            sq[k] += e * e;
            counts[k] += 1;
        }
        samples += 1;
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
