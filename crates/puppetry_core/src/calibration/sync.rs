//! Stage 3, synchronization: per driver, a warp through matched tips and pits, and the driver's calibrated
//! range and period.

use super::drivers::Drivers;
use super::error::CalibrationError;
use super::matching::Matching;
use super::model::{CalibratedDriver, DriverSignal};
use super::warp::{Warp, build_warp, clip_extrema};
use crate::analysis::ClipAnalysis;
use crate::signal::{Extremum, find_period, tips_and_pits};
use crate::skeleton::Clip;
use glove_data::Finger;

/// The clip-side reference of each driver, and the clip's tips and pits of it.
pub(super) fn clip_reference(
    analysis: &ClipAnalysis,
    primary: &[Option<usize>],
    signal: &DriverSignal,
    fingers: &[Finger],
) -> Vec<f64> {
    let fwd = |e: usize| -> Vec<f64> {
        analysis.effectors[e]
            .relative
            .iter()
            .map(|p| -p.z)
            .collect()
    };
    let idx = |f: &Finger| fingers.iter().position(|x| x == f).and_then(|i| primary[i]);
    match signal {
        DriverSignal::Finger(f) => idx(f).map(fwd).unwrap_or_default(),
        DriverSignal::Difference(a, b) => match (idx(a), idx(b)) {
            (Some(ea), Some(eb)) => fwd(ea).iter().zip(fwd(eb)).map(|(x, y)| x - y).collect(),
            _ => Vec::new(),
        },
        DriverSignal::WristHeight => analysis.height.clone(),
    }
}

/// How far either side of a tip or pit the warp's pace is fitted ([`Warp::smoothed`]), in the driver's
/// periods: two turns of the finger either side. Measured (docs/fidelity.md): on RobotExpressive's run the warp's
/// clip time was 50-61 ms RMS off the time the realistic player followed, 37-42 ms after; leg RMS on another
/// take 8.92 -> 4.59 deg. 0.6 periods changed little (8.91), 2.5 gave 4.91.
const SMOOTHING_CYCLES: f64 = 1.0;

/// Stage 3, synchronization: per driver, a warp from recording time to clip time through matched tips and
/// pits (which removes the user's reaction lag), its pace fitted over a few turns of the finger, and the
/// driver's calibrated range and period.
pub(super) fn synchronize(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Drivers,
    matching: &Matching,
) -> Result<(Vec<Warp>, Vec<CalibratedDriver>), CalibrationError> {
    let (u, dt, fingers, finger_period) = (&m.u, m.u.dt, &m.fingers, m.finger_period);
    let (drivers, driver_values, rec_periods) = (&m.drivers, &m.values, &m.periods);
    let (primary, user_lag) = (&matching.primary, matching.user_lag);
    let (period, duration, cdt) = (analysis.period, clip.duration(), clip.frame_time);
    let mut warps = Vec::with_capacity(drivers.len());
    let mut driver_cals = Vec::with_capacity(drivers.len());
    for (d, signal) in drivers.iter().enumerate() {
        let clip_signal = clip_reference(analysis, primary, signal, fingers);
        let events = clip_extrema(&clip_signal, cdt, analysis.loops);
        let warp = build_warp(
            &driver_values[d],
            &u.times,
            &events,
            duration,
            period,
            user_lag,
            analysis.loops,
        );
        if warp.events.iter().filter(|e| e.valid).count() < 3 {
            return Err(CalibrationError::NoSync);
        }
        let ext = tips_and_pits(&driver_values[d]);
        let mean_of = |kind: Extremum| {
            let v: Vec<f64> = ext
                .iter()
                .filter(|e| e.1 == kind)
                .map(|e| driver_values[d][e.0])
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let (lo, hi) = (mean_of(Extremum::Pit), mean_of(Extremum::Tip));
        let p = find_period(&driver_values[d], dt, rec_periods, false)
            .map_or(finger_period, |p| p.samples * dt);
        driver_cals.push(CalibratedDriver {
            signal: *signal,
            lo,
            hi: if hi > lo { hi } else { lo + 1e-3 },
            period: p,
            cycle: None,
        });
        warps.push(warp.smoothed(SMOOTHING_CYCLES * p));
    }
    Ok((warps, driver_cals))
}
