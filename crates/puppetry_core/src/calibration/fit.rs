//! Stage 6, classification and fitting: each coordinate full cycle, half cycle or exceptional, and for the
//! driven ones the increasing and decreasing mapping functions.

use super::mimicry::Mimicry;
use super::model::{CalibratedDriver, Category, CoordinateMapping, DelayedDriver};
use super::options::CalibrationOptions;
use super::warp::{Warp, clip_value};
use crate::analysis::ClipAnalysis;
use crate::dofs::DofKind;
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

/// Stage 6, classification and fitting: each coordinate full cycle, half cycle or exceptional against the
/// gait period, and for the driven ones the increasing and decreasing mapping functions, fitted to (finger value,
/// coordinate at the synchronized clip time) samples and pinned to meet at the ends.
#[allow(clippy::too_many_arguments)]
pub(super) fn fit_coordinates(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Mimicry,
    warps: &[Warp],
    driver_cals: &[CalibratedDriver],
    channels: &[DelayedDriver],
    joint_channel: &[usize],
    options: &CalibrationOptions,
) -> Vec<CoordinateMapping> {
    let (u, dt) = (&m.u, m.u.dt);
    // The mapping's x samples from the drivers smoothed without delay: the sensor's 6-bit steps hold one value
    // for several samples while the limb moves on, and a column of poses at one x fits to their mean, cutting
    // the limb's peaks. Offline, a centred smoothing recovers the value between the steps.
    let smoothed: Vec<Vec<f64>> = m
        .values
        .iter()
        .map(|v| centred_smooth(v, options.fit_smoothing_s / dt))
        .collect();
    let driver_values = &smoothed;
    let (period, cdt) = (analysis.period, clip.frame_time);
    let tol = options.period_tolerance;
    let mut dofs = Vec::with_capacity(analysis.basis.dofs.len());
    for (k, kind) in analysis.basis.dofs.iter().enumerate() {
        let curve = &analysis.curves[k];
        let (cmin, cmax) = (
            curve.iter().cloned().fold(f64::MAX, f64::min),
            curve.iter().cloned().fold(f64::MIN, f64::max),
        );
        let rest = curve.iter().sum::<f64>() / curve.len() as f64;
        let range = cmax - cmin;
        let tiny = match kind {
            DofKind::RootHeight | DofKind::Translation { .. } => range < 1e-3 * analysis.body.size,
            DofKind::Rotation { .. } => range < 0.5f64.to_radians(),
        };
        let p = analysis.dof_periods[k];
        let category = match p {
            _ if tiny => Category::Exceptional,
            None => Category::Exceptional,
            Some(p) if (p - period).abs() / period <= tol => Category::Full,
            Some(p) if (p - period / 2.0).abs() / (period / 2.0) <= tol => Category::Half,
            Some(_) => Category::Exceptional,
        };
        let margin = (0.25 * range).max(match kind {
            DofKind::RootHeight | DofKind::Translation { .. } => 1e-3 * analysis.body.size,
            DofKind::Rotation { .. } => 1f64.to_radians(),
        });
        let mut dof = CoordinateMapping {
            kind: *kind,
            category,
            period: p,
            channel: None,
            rest,
            inc: None,
            dec: None,
            clip_range: (cmin, cmax),
            limits: (cmin - margin, cmax + margin),
            samples_inc: Vec::new(),
            samples_dec: Vec::new(),
        };
        if category != Category::Exceptional {
            let ch = joint_channel[kind.joint()];
            let DelayedDriver { driver, delay } = channels[ch];
            let warp = &warps[driver];
            let (mut inc, mut dec) = (Vec::new(), Vec::new());
            for (i, &t) in u.times.iter().enumerate() {
                let Some((c, _)) = warp.clip_time_at(t) else {
                    continue;
                };
                let (x, rising) = if delay > 0.0 {
                    let Some(t2) = warp.inverse(c - delay) else {
                        continue;
                    };
                    let Some((_, r)) = warp.clip_time_at(t2) else {
                        continue;
                    };
                    (
                        sample_linear(&driver_values[driver], (t2 - u.times[0]) / dt),
                        r,
                    )
                } else {
                    let Some((_, r)) = warp.clip_time_at(t) else {
                        continue;
                    };
                    (driver_values[driver][i], r)
                };
                let y = clip_value(curve, c, cdt, analysis.loops);
                if rising {
                    inc.push((x, y))
                } else {
                    dec.push((x, y))
                }
            }
            let dc = &driver_cals[driver];
            let cps = if category == Category::Half { 16 } else { 10 };
            let fi = CubicBSpline::fit(&inc, dc.lo, dc.hi, cps, 1e-3);
            let fd = CubicBSpline::fit(&dec, dc.lo, dc.hi, cps, 1e-3);
            if let (Some(mut fi), Some(mut fd)) = (fi, fd) {
                let y_lo = 0.5 * (fi.eval(dc.lo) + fd.eval(dc.lo));
                let y_hi = 0.5 * (fi.eval(dc.hi) + fd.eval(dc.hi));
                fi.pin_ends(y_lo, y_hi);
                fd.pin_ends(y_lo, y_hi);
                dof.inc = Some(fi);
                dof.dec = Some(fd);
                dof.channel = Some(ch);
                let thin = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
                    let step = (v.len() / PLOT_SAMPLES).max(1);
                    v.iter().step_by(step).copied().collect()
                };
                dof.samples_inc = thin(&inc);
                dof.samples_dec = thin(&dec);
            } else {
                dof.category = Category::Exceptional;
            }
        }
        dofs.push(dof);
    }
    dofs
}
