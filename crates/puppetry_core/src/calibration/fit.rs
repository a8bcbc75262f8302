//! Stage 6, classification and fitting: each coordinate full cycle, half cycle or exceptional, and for the
//! driven ones the increasing and decreasing mapping functions.

use super::cycle::{Window, coordinate_cycle, driver_cycle, inside};
use super::drivers::Drivers;
use super::model::{CalibratedDriver, Category, CoordinateMapping, DelayedDriver, DriverCycle};
use super::options::CalibrationOptions;
use super::warp::{ClipPoint, Warp};
use crate::analysis::ClipAnalysis;
use crate::coordinates::Coordinate;
use crate::signal::sample_linear;
use crate::skeleton::Clip;
use crate::spline::CubicBSpline;

/// Calibration samples kept per mapping function, for plots.
const PLOT_SAMPLES: usize = 60;

/// A zero-phase Gaussian smoothing of a series, standard deviation `sigma` samples (none below 0.3).
pub(super) fn centred_smooth(x: &[f64], sigma: f64) -> Vec<f64> {
    if sigma.is_nan() || sigma < 0.3 || x.len() < 3 {
        return x.to_vec();
    }
    let r = (3.0 * sigma).ceil() as usize;
    let w: Vec<f64> = (0..=r)
        .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
        .collect();
    (0..x.len())
        .map(|i| {
            let (mut sum, mut norm) = (0.0, 0.0);
            for (k, wk) in w.iter().enumerate() {
                for j in [i.checked_sub(k), (k > 0).then_some(i + k)]
                    .into_iter()
                    .flatten()
                {
                    if let Some(v) = x.get(j) {
                        sum += wk * v;
                        norm += wk;
                    }
                }
            }
            sum / norm
        })
        .collect()
}

/// What the fitting stage reads: the clip, the recording's drivers and their warps, and how each joint reads
/// them; the drivers' values smoothed without delay for the fit.
pub(super) struct FitInputs<'a> {
    pub(super) analysis: &'a ClipAnalysis,
    pub(super) clip: &'a Clip,
    pub(super) drivers: &'a Drivers,
    pub(super) warps: &'a [Warp],
    pub(super) driver_cals: &'a [CalibratedDriver],
    pub(super) delayed_drivers: &'a [DelayedDriver],
    pub(super) joint_delayed_driver: &'a [usize],
    pub(super) options: &'a CalibrationOptions,
    /// The mapping's x samples from the drivers smoothed without delay: the sensor's 6-bit steps hold one
    /// value for several samples while the limb moves on, and a column of poses at one x fits to their mean,
    /// cutting the limb's peaks. Offline, a centred smoothing recovers the value between the steps.
    smoothed: Vec<Vec<f64>>,
}

impl<'a> FitInputs<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        analysis: &'a ClipAnalysis,
        clip: &'a Clip,
        drivers: &'a Drivers,
        warps: &'a [Warp],
        driver_cals: &'a [CalibratedDriver],
        delayed_drivers: &'a [DelayedDriver],
        joint_delayed_driver: &'a [usize],
        options: &'a CalibrationOptions,
    ) -> Self {
        let dt = drivers.u.dt;
        let smoothed = drivers
            .values
            .iter()
            .map(|v| centred_smooth(v, options.fit_smoothing_s / dt))
            .collect();
        FitInputs {
            analysis,
            clip,
            drivers,
            warps,
            driver_cals,
            delayed_drivers,
            joint_delayed_driver,
            options,
            smoothed,
        }
    }

    /// The same inputs under other control settings (`options` differing from these only there): the
    /// smoothed drivers, which depend on the fit's smoothing alone, are kept.
    pub(super) fn with_options(&self, options: &'a CalibrationOptions) -> Self {
        debug_assert_eq!(options.fit_smoothing_s, self.options.fit_smoothing_s);
        FitInputs {
            options,
            smoothed: self.smoothed.clone(),
            ..*self
        }
    }

    /// Each driver's cycle for the phase mapping, from the recording's half cycles inside `window`.
    pub(super) fn driver_cycles(&self, window: Window) -> Vec<Option<DriverCycle>> {
        (0..self.driver_cals.len())
            .map(|d| {
                driver_cycle(
                    &self.warps[d],
                    &self.drivers.u.times,
                    &self.smoothed[d],
                    &self.drivers.values[d],
                    &self.driver_cals[d],
                    self.analysis.period,
                    window,
                    self.options.control.hysteresis,
                )
            })
            .collect()
    }
}

/// Stage 6, classification and fitting: each coordinate full cycle, half cycle or exceptional against the
/// gait period, and for the driven ones the increasing and decreasing mapping functions, fitted to (finger value,
/// coordinate at the synchronized clip time) samples of the recording inside `window` and pinned to meet at
/// the ends, and the clip's curve over one period for the phase mapping.
pub(super) fn fit_coordinates(inputs: &FitInputs, window: Window) -> Vec<CoordinateMapping> {
    let (analysis, m) = (inputs.analysis, inputs.drivers);
    let mut coordinates = Vec::with_capacity(analysis.basis.coordinates.len());
    // Per delayed driver, its samples' finger values and clip points: the same for each coordinate it drives.
    let mut points: Vec<Option<Vec<PhasePoint>>> = vec![None; inputs.delayed_drivers.len()];
    let frames = analysis.curves.first().map_or(0, Vec::len);
    for (k, kind) in analysis.basis.coordinates.iter().enumerate() {
        let mut mapping = classify(analysis, k, inputs.options.period_tolerance);
        if mapping.category != Category::Exceptional {
            let ch = inputs.joint_delayed_driver[kind.joint()];
            let DelayedDriver { driver, delay } = inputs.delayed_drivers[ch];
            let points = points[ch].get_or_insert_with(|| {
                PhaseSamples {
                    times: &m.u.times,
                    dt: m.u.dt,
                    warp: &inputs.warps[driver],
                    x: &inputs.smoothed[driver],
                    frames,
                    frame_time: inputs.clip.frame_time,
                    loops: analysis.loops,
                    window,
                }
                .points(delay)
            });
            let (inc, dec) = split(points, &analysis.curves[k]);
            fit_pair(&mut mapping, &inc, &dec, &inputs.driver_cals[driver], ch);
        }
        // Every coordinate that moves gets the clip's curve over one period: a driven one for the phase
        // mapping, an exceptional one (held at rest by the paper) to follow its mean cycle where the choice
        // measures that closer to the clip, with its joint's delayed driver.
        if !barely_moves(analysis, *kind, mapping.clip_range) {
            if mapping.category == Category::Exceptional {
                mapping.delayed_driver = Some(inputs.joint_delayed_driver[kind.joint()]);
            }
            mapping.cycle = coordinate_cycle(
                &analysis.curves[k],
                inputs.clip.frame_time,
                analysis.loops,
                analysis.period,
            );
        }
        coordinates.push(mapping);
    }
    coordinates
}

/// Coordinate `k` classified against the gait period (within `tol`), with its rest value, clip range and
/// joint limits; no mapping yet.
fn classify(analysis: &ClipAnalysis, k: usize, tol: f64) -> CoordinateMapping {
    let (kind, curve, period) = (
        analysis.basis.coordinates[k],
        &analysis.curves[k],
        analysis.period,
    );
    let (cmin, cmax) = (
        curve.iter().cloned().fold(f64::MAX, f64::min),
        curve.iter().cloned().fold(f64::MIN, f64::max),
    );
    let rest = curve.iter().sum::<f64>() / curve.len() as f64;
    let range = cmax - cmin;
    let tiny = barely_moves(analysis, kind, (cmin, cmax));
    let p = analysis.coordinate_periods[k];
    let category = match p {
        _ if tiny => Category::Exceptional,
        None => Category::Exceptional,
        Some(p) if (p - period).abs() / period <= tol => Category::Full,
        Some(p) if (p - period / 2.0).abs() / (period / 2.0) <= tol => Category::Half,
        Some(_) => Category::Exceptional,
    };
    let margin = (0.25 * range).max(match kind {
        Coordinate::RootHeight | Coordinate::Translation { .. } => 1e-3 * analysis.body.size,
        Coordinate::Rotation { .. } => 1f64.to_radians(),
    });
    CoordinateMapping {
        kind,
        category,
        period: p,
        delayed_driver: None,
        rest,
        inc: None,
        dec: None,
        clip_range: (cmin, cmax),
        limits: (cmin - margin, cmax + margin),
        samples_inc: Vec::new(),
        samples_dec: Vec::new(),
        mapping: Default::default(),
        cycle: Vec::new(),
        held_out: None,
    }
}

/// Whether a coordinate's clip range is too small to follow: under half a degree, or a thousandth of the
/// body's size for a translation.
fn barely_moves(analysis: &ClipAnalysis, kind: Coordinate, (lo, hi): (f64, f64)) -> bool {
    let range = hi - lo;
    match kind {
        Coordinate::RootHeight | Coordinate::Translation { .. } => {
            range < 1e-3 * analysis.body.size
        }
        Coordinate::Rotation { .. } => range < 0.5f64.to_radians(),
    }
}

/// (driver value, coordinate value) samples of one phase.
type Samples = Vec<(f64, f64)>;

/// One sample of the recording's grid through a delayed driver's warp: the finger value it reads, where in
/// the clip the user was, and whether the finger was rising.
#[derive(Clone, Copy, Debug)]
struct PhasePoint {
    x: f64,
    clip: ClipPoint,
    rising: bool,
}

/// The recording's grid read through one driver's warp.
struct PhaseSamples<'a> {
    times: &'a [f64],
    dt: f64,
    warp: &'a Warp,
    x: &'a [f64],
    frames: usize,
    frame_time: f64,
    loops: bool,
    window: Window,
}

impl PhaseSamples<'_> {
    /// The grid's samples inside the window for a delayed driver that takes the driver's value (and
    /// direction) from `delay` seconds of clip time earlier.
    fn points(&self, delay: f64) -> Vec<PhasePoint> {
        let mut out = Vec::new();
        for (i, &t) in self.times.iter().enumerate() {
            if !inside(self.window, t) {
                continue;
            }
            let Some((c, rising_now)) = self.warp.clip_time_at(t) else {
                continue;
            };
            let (x, rising) = if delay > 0.0 {
                let Some(t2) = self.warp.inverse(c - delay) else {
                    continue;
                };
                let Some((_, r)) = self.warp.clip_time_at(t2) else {
                    continue;
                };
                (sample_linear(self.x, (t2 - self.times[0]) / self.dt), r)
            } else {
                (self.x[i], rising_now)
            };
            out.push(PhasePoint {
                x,
                clip: ClipPoint::new(c, self.frames, self.frame_time, self.loops),
                rising,
            });
        }
        out
    }
}

/// One coordinate's (driver value, coordinate value) samples of the increasing and of the decreasing phase.
fn split(points: &[PhasePoint], curve: &[f64]) -> (Samples, Samples) {
    let (mut inc, mut dec) = (Vec::new(), Vec::new());
    for p in points {
        let sample = (p.x, p.clip.value(curve));
        if p.rising {
            inc.push(sample)
        } else {
            dec.push(sample)
        }
    }
    (inc, dec)
}

/// Fit the increasing and decreasing mapping functions over the driver's calibrated range, pinned to meet at
/// both ends, and keep a few samples for plots; a coordinate whose functions cannot be fitted is exceptional.
fn fit_pair(
    mapping: &mut CoordinateMapping,
    inc: &[(f64, f64)],
    dec: &[(f64, f64)],
    dc: &CalibratedDriver,
    delayed_driver: usize,
) {
    let cps = if mapping.category == Category::Half {
        16
    } else {
        10
    };
    let fi = CubicBSpline::fit(inc, dc.lo, dc.hi, cps, 1e-3);
    let fd = CubicBSpline::fit(dec, dc.lo, dc.hi, cps, 1e-3);
    let (Some(mut fi), Some(mut fd)) = (fi, fd) else {
        mapping.category = Category::Exceptional;
        return;
    };
    let y_lo = 0.5 * (fi.eval(dc.lo) + fd.eval(dc.lo));
    let y_hi = 0.5 * (fi.eval(dc.hi) + fd.eval(dc.hi));
    fi.pin_ends(y_lo, y_hi);
    fd.pin_ends(y_lo, y_hi);
    mapping.inc = Some(fi);
    mapping.dec = Some(fd);
    mapping.delayed_driver = Some(delayed_driver);
    let thin = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        let step = (v.len() / PLOT_SAMPLES).max(1);
        v.iter().step_by(step).copied().collect()
    };
    mapping.samples_inc = thin(inc);
    mapping.samples_dec = thin(dec);
}
