//! Stage 1, drivers and periods: the recording resampled on a uniform grid, which signals move, their
//! periods against the clip's gait cycle, and the drivers they make.

use super::error::CalibrationError;
use super::model::DriverSignal;
use super::options::CalibrationOptions;
use crate::analysis::ClipAnalysis;
use crate::signal::{PeriodSettings, find_period, std_dev};
use glove_data::{Finger, Recording};

/// The recording resampled on a uniform grid.
pub(super) struct Uniform {
    pub(super) dt: f64,
    pub(super) times: Vec<f64>,
    pub(super) bends: [Vec<f64>; 5],
    pub(super) wrist_y: Vec<f64>,
    pub(super) yaw: Vec<f64>,
}

pub(super) fn resample(rec: &Recording) -> Uniform {
    let s = &rec.samples;
    let dt = rec.mean_interval().max(1e-4);
    let n = ((rec.duration() / dt).floor() as usize + 1).max(1);
    let t0 = s.first().map_or(0.0, |x| x.time);
    let mut out = Uniform {
        dt,
        times: Vec::with_capacity(n),
        bends: Default::default(),
        wrist_y: Vec::with_capacity(n),
        yaw: Vec::with_capacity(n),
    };
    let mut j = 0;
    let (mut wy, mut yaw) = (0.0, 0.0);
    for i in 0..n {
        let t = t0 + i as f64 * dt;
        while j + 1 < s.len() && s[j + 1].time <= t {
            j += 1;
        }
        let a = &s[j];
        let b = &s[(j + 1).min(s.len() - 1)];
        let u = if b.time > a.time {
            ((t - a.time) / (b.time - a.time)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for f in 0..5 {
            out.bends[f]
                .push(f64::from(a.bends[f]) + (f64::from(b.bends[f]) - f64::from(a.bends[f])) * u);
        }
        if let (Some(wa), Some(wb)) = (a.wrist, b.wrist) {
            wy = f64::from(wa.position[1]) + f64::from(wb.position[1] - wa.position[1]) * u;
            if let (Some(oa), Some(ob)) = (wa.orientation, wb.orientation) {
                yaw = f64::from(oa.yaw) + f64::from(ob.yaw - oa.yaw) * u;
            }
        }
        out.wrist_y.push(wy);
        out.yaw.push(yaw);
        out.times.push(t);
    }
    out
}

/// What the recording shows: the signals that drive (two fingers and their difference, or the wrist for a hop),
/// on a uniform time grid.
pub(super) struct Drivers {
    pub(super) u: Uniform,
    pub(super) hop: bool,
    pub(super) fingers: Vec<Finger>,
    pub(super) finger_period: f64,
    pub(super) drivers: Vec<DriverSignal>,
    pub(super) values: Vec<Vec<f64>>,
    /// Period search over the recording (bounded by a few clip periods).
    pub(super) periods: PeriodSettings,
}

/// Stage 1, drivers and periods: which signals move, their periods against the clip's gait cycle, and the
/// drivers they make.
pub(super) fn read_drivers(
    analysis: &ClipAnalysis,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Drivers, CalibrationError> {
    let period = analysis.period;
    let needed = 2.0 * period;
    if recording.duration() < needed {
        return Err(CalibrationError::TooShort {
            seconds: recording.duration(),
            needed,
        });
    }
    let u = resample(recording);
    // Periods of the recording are looked for up to a few clip periods: a longer one fails the period check
    // anyway, and the bound keeps the search linear in the recording's length.
    let rec_periods = PeriodSettings {
        max_period: 3.0 * period,
        ..options.periods
    };

    let (hop, fingers, finger_period) = moving_signals(&u, &rec_periods, options)?;
    let rel = (finger_period - period).abs() / period;
    if rel > options.period_tolerance {
        return Err(CalibrationError::PeriodMismatch {
            finger: finger_period,
            clip: period,
        });
    }
    let cycles = recording.duration() / finger_period;
    if cycles < 2.0 {
        return Err(CalibrationError::TooFewCycles { cycles });
    }

    // Drivers.
    let mut drivers: Vec<DriverSignal> = Vec::new();
    if hop {
        drivers.push(DriverSignal::WristHeight);
    } else {
        drivers.push(DriverSignal::Finger(fingers[0]));
        drivers.push(DriverSignal::Finger(fingers[1]));
        drivers.push(DriverSignal::Difference(fingers[0], fingers[1]));
    }
    let driver_values: Vec<Vec<f64>> = drivers
        .iter()
        .map(|d| match d {
            DriverSignal::Finger(f) => u.bends[f.index()].clone(),
            DriverSignal::Difference(a, b) => u.bends[a.index()]
                .iter()
                .zip(&u.bends[b.index()])
                .map(|(x, y)| x - y)
                .collect(),
            DriverSignal::WristHeight => u.wrist_y.clone(),
        })
        .collect();

    Ok(Drivers {
        u,
        hop,
        fingers,
        finger_period,
        drivers,
        values: driver_values,
        periods: rec_periods,
    })
}

/// Which signals move and with what period: two fingers that cycle (their periods' mean), or for a hop the
/// wrist's height. Returns whether it is a hop, the two fingers (none for a hop) and the period.
fn moving_signals(
    u: &Uniform,
    rec_periods: &PeriodSettings,
    options: &CalibrationOptions,
) -> Result<(bool, Vec<Finger>, f64), CalibrationError> {
    let dt = u.dt;
    let ranges: Vec<f64> = u
        .bends
        .iter()
        .map(|b| {
            let mut s = b.clone();
            s.sort_by(f64::total_cmp);
            s[s.len() * 97 / 100] - s[s.len() * 3 / 100]
        })
        .collect();
    let wrist_range = {
        let mut s = u.wrist_y.clone();
        s.sort_by(f64::total_cmp);
        s[s.len() * 97 / 100] - s[s.len() * 3 / 100]
    };
    let moving: Vec<Finger> = Finger::ALL
        .into_iter()
        .filter(|f| ranges[f.index()] >= options.min_finger_swing)
        .collect();
    let wrist_moves = wrist_range >= options.min_wrist_swing;
    if moving.is_empty() && !wrist_moves {
        return Err(CalibrationError::FlatSignal {
            finger_range: ranges.iter().cloned().fold(0.0, f64::max) * 63.0,
            wrist_mm: wrist_range * 1000.0,
        });
    }
    let mut periodic: Vec<(Finger, f64, f64)> = moving
        .iter()
        .filter_map(|f| {
            let x = &u.bends[f.index()];
            find_period(x, dt, rec_periods, false).map(|p| (*f, p.samples * dt, std_dev(x)))
        })
        .collect();
    periodic.sort_by(|a, b| b.2.total_cmp(&a.2));
    let wrist_period = if wrist_moves {
        find_period(&u.wrist_y, dt, rec_periods, false).map(|p| p.samples * dt)
    } else {
        None
    };
    let hop = periodic.len() < 2 && wrist_period.is_some();
    let (fingers, finger_period): (Vec<Finger>, f64) = if hop {
        (Vec::new(), wrist_period.unwrap_or(0.0))
    } else if periodic.len() >= 2 {
        let mut two = vec![periodic[0].0, periodic[1].0];
        two.sort();
        (two, 0.5 * (periodic[0].1 + periodic[1].1))
    } else if periodic.len() == 1 {
        return Err(CalibrationError::OneFingerOnly(periodic[0].0));
    } else if moving.len() == 1 {
        return Err(CalibrationError::OneFingerOnly(moving[0]));
    } else {
        return Err(CalibrationError::NoPeriod);
    };
    Ok((hop, fingers, finger_period))
}
