//! Stage 6b, the phase mapping's tables (beyond the paper): each driver's cycle (where in the clip its pits and
//! tips fall, and the finger's shape between them, from the recording through its warp) and each driven
//! coordinate's curve over one clip period (from the clip).

use super::model::{CYCLE_SAMPLES, CalibratedDriver, DriverCycle, SHAPE_SAMPLES};
use super::warp::{Warp, clip_value};
use crate::controller::{natural_swing, timing_spread};

/// The standard deviation of the Gaussian that smooths each coordinate's mean cycle, seconds: half the amplitude
/// at 16 Hz, 93% at 5 Hz, so a gait's motion passes and the capture's frame-to-frame jitter does not. In the
/// clip that jitter cancels between the pelvis and the legs (the feet stay on the ground); the controller reads
/// the pelvis and each leg at their own clocks, so it no longer cancels and shakes the feet (docs/fidelity.md,
/// "The clip's jitter is not the feet's": the walks' tremble 0.32% -> 0.18% of the body's height).
pub(super) const CYCLE_SMOOTHING: f64 = 0.012;

/// Valid half cycles of each direction a driver's cycle needs.
const MIN_HALVES: usize = 2;

/// A time window of the recording, seconds (start inclusive, end exclusive); `None` for all of it.
pub(super) type Window = Option<(f64, f64)>;

/// Whether `t` is inside `window`.
pub(super) fn inside(window: Window, t: f64) -> bool {
    window.is_none_or(|(a, b)| t >= a && t < b)
}

/// The largest not-decreasing sequence nearest `v` in least squares (pool adjacent violators).
fn monotone(v: &[f64]) -> Vec<f64> {
    let mut blocks: Vec<(f64, usize)> = Vec::with_capacity(v.len());
    for &x in v {
        blocks.push((x, 1));
        while blocks.len() > 1 {
            let (b, nb) = blocks[blocks.len() - 1];
            let (a, na) = blocks[blocks.len() - 2];
            if a <= b {
                break;
            }
            blocks.pop();
            let n = na + nb;
            *blocks.last_mut().expect("two blocks") =
                ((a * na as f64 + b * nb as f64) / n as f64, n);
        }
    }
    blocks
        .into_iter()
        .flat_map(|(x, n)| std::iter::repeat_n(x, n))
        .collect()
}

/// Accumulates a half cycle's normalized bend against its time share, on [`SHAPE_SAMPLES`] knots.
struct Shape {
    sum: [f64; SHAPE_SAMPLES],
    weight: [f64; SHAPE_SAMPLES],
    durations: Vec<f64>,
}

impl Shape {
    fn new() -> Self {
        Shape {
            sum: [0.0; SHAPE_SAMPLES],
            weight: [0.0; SHAPE_SAMPLES],
            durations: Vec::new(),
        }
    }

    fn add(&mut self, s: f64, u: f64) {
        let f = s.clamp(0.0, 1.0) * (SHAPE_SAMPLES - 1) as f64;
        let i = (f as usize).min(SHAPE_SAMPLES - 2);
        let g = f - i as f64;
        self.sum[i] += (1.0 - g) * u;
        self.weight[i] += 1.0 - g;
        self.sum[i + 1] += g * u;
        self.weight[i + 1] += g;
    }

    /// The mean shape, knots without samples filled from their neighbours; `None` with too few halves.
    fn mean(&self, rising: bool) -> Option<Vec<f64>> {
        if self.durations.len() < MIN_HALVES {
            return None;
        }
        let known: Vec<(usize, f64)> = (0..SHAPE_SAMPLES)
            .filter(|&i| self.weight[i] > 1e-9)
            .map(|i| (i, self.sum[i] / self.weight[i]))
            .collect();
        if known.len() < 2 {
            return None;
        }
        let v: Vec<f64> = (0..SHAPE_SAMPLES)
            .map(|i| {
                let after = known.iter().position(|k| k.0 >= i);
                match after {
                    Some(0) => known[0].1,
                    None => known[known.len() - 1].1,
                    Some(j) => {
                        let (a, b) = (known[j - 1], known[j]);
                        a.1 + (b.1 - a.1) * (i - a.0) as f64 / (b.0 - a.0) as f64
                    }
                }
            })
            .collect();
        Some(if rising {
            monotone(&v)
        } else {
            let neg: Vec<f64> = v.iter().map(|x| -x).collect();
            monotone(&neg).into_iter().map(|x| -x).collect()
        })
    }

    fn mean_duration(&self) -> f64 {
        self.durations.iter().sum::<f64>() / self.durations.len().max(1) as f64
    }
}

/// The circular mean of clip times within one `period`.
fn circular_mean(times: &[f64], period: f64) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    for t in times {
        let a = std::f64::consts::TAU * t / period;
        c += a.cos();
        s += a.sin();
    }
    (s.atan2(c) / std::f64::consts::TAU * period).rem_euclid(period)
}

/// A driver's cycle from the recording's half cycles inside `window` (each between two matched events of its
/// warp; `x` the driver's smoothed values); `None` with fewer than [`MIN_HALVES`] valid halves of each
/// direction. The swing the controller's clock will see is measured on the driver's `raw` values inside the
/// window, with the controller's `hysteresis`.
#[allow(clippy::too_many_arguments)]
pub(super) fn driver_cycle(
    warp: &Warp,
    times: &[f64],
    x: &[f64],
    raw: &[f64],
    dc: &CalibratedDriver,
    period: f64,
    window: Window,
    hysteresis: f64,
) -> Option<DriverCycle> {
    let (mut rising, mut falling) = (Shape::new(), Shape::new());
    let (mut pits, mut tips) = (Vec::new(), Vec::new());
    let range = (dc.hi - dc.lo).max(1e-9);
    let (t0, dt) = (
        times.first().copied()?,
        (times.len() > 1).then(|| times[1] - times[0])?,
    );
    for pair in warp.events.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if !a.valid || !inside(window, a.time) || !inside(window, b.time) {
            continue;
        }
        let duration = b.time - a.time;
        if duration <= 0.0 {
            continue;
        }
        let (shape, starts, ends) = if a.rising {
            (&mut rising, &mut pits, &mut tips)
        } else {
            (&mut falling, &mut tips, &mut pits)
        };
        starts.push(a.clip_time);
        ends.push(b.clip_time);
        shape.durations.push(duration);
        let first = ((a.time - t0) / dt).ceil().max(0.0) as usize;
        let last = (((b.time - t0) / dt).floor().max(0.0) as usize).min(x.len().saturating_sub(1));
        for i in first..=last {
            shape.add((times[i] - a.time) / duration, (x[i] - dc.lo) / range);
        }
    }
    let (up, down) = (rising.mean(true)?, falling.mean(false)?);
    let (tr, tf) = (rising.mean_duration(), falling.mean_duration());
    let (within_t, within): (Vec<f64>, Vec<f64>) = times
        .iter()
        .zip(raw)
        .filter(|(t, _)| inside(window, **t))
        .map(|(t, v)| (*t, *v))
        .unzip();
    let (swing, swing_spread) =
        natural_swing(&within, dc.lo, dc.hi, hysteresis).unwrap_or((0.0, 0.0));
    let timing_spread = timing_spread(&within_t, &within, dc.lo, dc.hi).unwrap_or(0.0);
    Some(DriverCycle {
        pit: circular_mean(&pits, period),
        tip: circular_mean(&tips, period),
        rising_share: tr / (tr + tf),
        rising: up,
        falling: down,
        swing,
        swing_spread,
        timing_spread,
    })
}

/// A coordinate's curve over one clip period from clip time 0, [`CYCLE_SAMPLES`] values, the mean over the
/// whole periods of the reference (a loop of two strides gives their average stride).
pub(super) fn coordinate_cycle(
    curve: &[f64],
    frame_time: f64,
    loops: bool,
    period: f64,
) -> Vec<f64> {
    let duration = curve.len() as f64 * frame_time;
    let cycles = ((duration / period) + 0.05).floor().max(1.0) as usize;
    let mean: Vec<f64> = (0..CYCLE_SAMPLES)
        .map(|j| {
            let c = j as f64 * period / CYCLE_SAMPLES as f64;
            (0..cycles)
                .map(|m| clip_value(curve, c + m as f64 * period, frame_time, loops))
                .sum::<f64>()
                / cycles as f64
        })
        .collect();
    smooth_cycle(&mean, CYCLE_SMOOTHING * CYCLE_SAMPLES as f64 / period)
}

/// A cycle's table smoothed by a circular Gaussian of `sigma` samples (as it is for none).
fn smooth_cycle(values: &[f64], sigma: f64) -> Vec<f64> {
    let n = values.len();
    if sigma.is_nan() || sigma <= 0.0 || n == 0 {
        return values.to_vec();
    }
    let reach = ((3.0 * sigma).ceil() as usize).min(n / 2);
    let weights: Vec<f64> = (0..=reach)
        .map(|d| (-0.5 * (d as f64 / sigma).powi(2)).exp())
        .collect();
    let total = weights[0] + 2.0 * weights[1..].iter().sum::<f64>();
    (0..n)
        .map(|i| {
            let mut sum = weights[0] * values[i];
            for (d, w) in weights.iter().enumerate().skip(1) {
                sum += w * (values[(i + d) % n] + values[(i + n - d) % n]);
            }
            sum / total
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotone_pools_what_goes_the_wrong_way() {
        assert_eq!(monotone(&[0.0, 1.0, 2.0]), vec![0.0, 1.0, 2.0]);
        assert_eq!(monotone(&[0.0, 2.0, 1.0, 3.0]), vec![0.0, 1.5, 1.5, 3.0]);
        assert_eq!(monotone(&[3.0, 2.0, 1.0]), vec![2.0, 2.0, 2.0]);
    }

    #[test]
    fn the_circular_mean_sees_across_the_seam() {
        let m = circular_mean(&[0.95, 0.05, 1.95, 3.05], 1.0);
        assert!(!(0.01..=0.99).contains(&m), "{m}");
        assert!((circular_mean(&[0.3, 1.3, 2.3], 1.0) - 0.3).abs() < 1e-9);
    }

    #[test]
    fn a_loop_of_two_strides_gives_their_mean_stride() {
        // Two strides of 1 s at 100 frames a second, the second 10% bigger.
        let curve: Vec<f64> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.01;
                let a = if t < 1.0 { 1.0 } else { 1.1 };
                a * (std::f64::consts::TAU * t).sin()
            })
            .collect();
        let c = coordinate_cycle(&curve, 0.01, true, 1.0);
        assert_eq!(c.len(), CYCLE_SAMPLES);
        // The mean stride, less what the smoothing takes from a 1 Hz swing (0.3%).
        let gain = (-0.5 * (std::f64::consts::TAU * CYCLE_SMOOTHING).powi(2)).exp();
        let quarter = c[CYCLE_SAMPLES / 4];
        assert!((quarter - 1.05 * gain).abs() < 1e-4, "{quarter}");
    }

    #[test]
    fn the_mean_cycle_keeps_the_gait_and_drops_the_captures_jitter() {
        // A 1 s stride with a fast feature (a 6 Hz dip, as at a heel strike) and frame-to-frame jitter of a
        // 120 Hz capture, over two strides.
        let gait = |t: f64| {
            (std::f64::consts::TAU * t).sin() + 0.2 * (std::f64::consts::TAU * 6.0 * t).sin()
        };
        let curve: Vec<f64> = (0..240)
            .map(|i| {
                let t = i as f64 / 120.0;
                gait(t) + if i % 2 == 0 { 0.01 } else { -0.01 }
            })
            .collect();
        let c = coordinate_cycle(&curve, 1.0 / 120.0, true, 1.0);
        let raw: Vec<f64> = (0..CYCLE_SAMPLES)
            .map(|j| clip_value(&curve, j as f64 / CYCLE_SAMPLES as f64, 1.0 / 120.0, true))
            .collect();
        let n = CYCLE_SAMPLES as f64;
        let wave = |j: usize, hz: f64| (std::f64::consts::TAU * hz * j as f64 / n).sin();
        // Each table's size of the stride and of the dip, and what is left besides them.
        let sizes = |v: &[f64]| {
            let size = |hz: f64| {
                2.0 / n
                    * v.iter()
                        .enumerate()
                        .map(|(j, x)| x * wave(j, hz))
                        .sum::<f64>()
            };
            let (a1, a6) = (size(1.0), size(6.0));
            let left = v
                .iter()
                .enumerate()
                .map(|(j, x)| (x - a1 * wave(j, 1.0) - a6 * wave(j, 6.0)).powi(2))
                .sum::<f64>();
            (a1, a6, (left / n).sqrt())
        };
        let (a1, a6, left) = sizes(&c);
        let (_, _, raw_left) = sizes(&raw);
        // The stride and the dip are kept (the dip to 90% of its size); the jitter (read at 96 samples a period,
        // it beats down to 24 Hz) to under a fifth.
        assert!(a1 > 0.99 && a6 > 0.85 * 0.2, "{a1} {a6}");
        assert!(
            raw_left > 0.005 && left < 0.2 * raw_left,
            "{left} against {raw_left}"
        );
        // Round the period's end as anywhere else: a constant stays itself, and the seam is smooth.
        let flat = smooth_cycle(&[2.0; CYCLE_SAMPLES], 1.5);
        assert!(flat.iter().all(|v| (v - 2.0).abs() < 1e-12));
        let mut step = vec![0.0; CYCLE_SAMPLES];
        step[0] = 1.0;
        let spread = smooth_cycle(&step, 1.5);
        assert!((spread[1] - spread[CYCLE_SAMPLES - 1]).abs() < 1e-12 && spread[0] < 0.5);
        assert!((spread.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(smooth_cycle(&step, 0.0), step);
        assert_eq!(smooth_cycle(&step, f64::NAN), step);
    }
}
