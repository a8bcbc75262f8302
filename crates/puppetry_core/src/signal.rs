//! Signal analysis of the calibration stage: the paper's normalized autocorrelation, periods, and the tips and
//! pits (maxima and minima) of each cycle.

use serde::{Deserialize, Serialize};

/// The paper's R(k): the correlation between `x(n)` and `x(n - k)` over their overlap, each with its own mean
/// removed. `None` when the overlap is shorter than 3 samples or either part is flat.
pub fn autocorrelation(x: &[f64], k: usize) -> Option<f64> {
    if k >= x.len() || x.len() - k < 3 {
        return None;
    }
    let s1 = &x[k..];
    let s2 = &x[..x.len() - k];
    correlation(s1, s2)
}

/// Pearson correlation of two equal-length series.
pub fn correlation(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 3 {
        return None;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (da, db) = (a[i] - ma, b[i] - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    let d = (saa * sbb).sqrt();
    (d > 1e-18).then(|| sab / d)
}

/// Autocorrelation of a looping signal (the series repeats after its last sample). Both windows are the whole
/// loop, so both means are the loop's mean.
pub fn circular_autocorrelation(x: &[f64], k: usize) -> Option<f64> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa) = (0.0, 0.0);
    let k = k % n;
    for (i, v) in x.iter().enumerate() {
        let a = v - m;
        // x[(i - k) mod n], without a division per sample.
        let b = if i >= k { x[i - k] } else { x[i + n - k] } - m;
        sab += a * b;
        saa += a * a;
    }
    (saa > 1e-18).then(|| sab / saa)
}

/// How periods are found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodSettings {
    /// R(k) must reach this for lag k to count as a period ("close to 1"). Documented default 0.7: motion
    /// capture reaches 0.9 and more; human mimicry with tempo wobble about 0.8.
    pub threshold: f64,
    /// Shortest period considered, seconds.
    pub min_period: f64,
    /// Longest lag examined, as a fraction of the signal length (the overlap must stay meaningful).
    pub max_lag_fraction: f64,
    /// Longest period considered, seconds. Calibration sets it to a few clip periods, which keeps the search
    /// linear in the length of the recording.
    #[serde(default = "unbounded")]
    pub max_period: f64,
}

fn unbounded() -> f64 {
    f64::INFINITY
}

impl Default for PeriodSettings {
    fn default() -> Self {
        PeriodSettings {
            threshold: 0.7,
            min_period: 0.12,
            max_lag_fraction: 0.7,
            max_period: f64::INFINITY,
        }
    }
}

/// A period found by autocorrelation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Period {
    /// Lag in samples, refined between samples by a parabola through the peak.
    pub samples: f64,
    /// R at the peak.
    pub r: f64,
}

/// Relative standard deviation below which a signal counts as flat.
pub fn std_dev(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// The period of `x` sampled every `dt` seconds: the *shortest* lag at which R(k) is a local maximum of at
/// least `settings.threshold`. `None` for a flat or aperiodic signal. With `circular`, the signal is a loop
/// and a signal with no shorter period has the loop's length as its period.
pub fn find_period(
    x: &[f64],
    dt: f64,
    settings: &PeriodSettings,
    circular: bool,
) -> Option<Period> {
    let n = x.len();
    if n < 6 || std_dev(x) < 1e-9 {
        return None;
    }
    let min_lag = ((settings.min_period / dt).floor() as usize).max(2);
    let max_lag = if circular {
        n - 1
    } else {
        ((n as f64) * settings.max_lag_fraction) as usize
    };
    let max_lag = if settings.max_period.is_finite() && settings.max_period > 0.0 {
        max_lag.min((settings.max_period / dt).ceil() as usize + 1)
    } else {
        max_lag
    };
    if min_lag + 2 > max_lag {
        return circular.then_some(Period {
            samples: n as f64,
            r: 1.0,
        });
    }
    let mut values = Correlogram {
        x,
        circular,
        values: Vec::with_capacity(max_lag + 2),
    };
    // Only look past the first dip: right after lag 0 the correlation is high for any smooth signal.
    let mut k = 1;
    while k < max_lag
        && values.at(k).is_finite()
        && values.at(k) >= values.at(k - 1).min(settings.threshold)
        && values.at(k) > 0.0
    {
        k += 1;
        if values.at(k) < values.at(k - 1) && values.at(k) < settings.threshold {
            break;
        }
    }
    let start = k.max(min_lag);
    for k in start..max_lag {
        let (a, b, c) = (values.at(k - 1), values.at(k), values.at(k + 1));
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            continue;
        }
        if b >= settings.threshold && b >= a && b >= c {
            let denom = a - 2.0 * b + c;
            let shift = if denom.abs() > 1e-12 {
                (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            return Some(Period {
                samples: k as f64 + shift,
                r: b,
            });
        }
    }
    circular.then_some(Period {
        samples: n as f64,
        r: 1.0,
    })
}

/// A signal's autocorrelation R(k), each lag computed when first asked for (NaN where undefined): the search
/// for the first period stops at its peak, long before the longest lag.
struct Correlogram<'a> {
    x: &'a [f64],
    circular: bool,
    values: Vec<f64>,
}

impl Correlogram<'_> {
    fn at(&mut self, k: usize) -> f64 {
        while self.values.len() <= k {
            let lag = self.values.len();
            let r = if self.circular {
                circular_autocorrelation(self.x, lag)
            } else {
                autocorrelation(self.x, lag)
            };
            self.values.push(r.unwrap_or(f64::NAN));
        }
        self.values[k]
    }
}

/// Samples within this fraction of the signal's range of a tip or pit belong to its plateau; the extremum is
/// the plateau's middle.
pub const PLATEAU: f64 = 0.012;

/// A maximum (tip) or minimum (pit) of a cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Extremum {
    /// A maximum.
    Tip,
    /// A minimum.
    Pit,
}

/// The tips and pits of a periodic signal, alternating, in time order: one tip and one pit per half-cycle
/// between crossings of the middle value (with hysteresis of 10% of the range, so noise is not a crossing).
pub fn tips_and_pits(x: &[f64]) -> Vec<(usize, Extremum)> {
    let n = x.len();
    if n < 3 {
        return Vec::new();
    }
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let lo = sorted[n / 20];
    let hi = sorted[n - 1 - n / 20];
    let mid = 0.5 * (lo + hi);
    let h = 0.1 * (hi - lo);
    if hi - lo < 1e-12 {
        return Vec::new();
    }
    // Segment into runs above / below the middle value.
    let mut out = Vec::new();
    let mut above = x[0] > mid;
    let mut seg_start = 0;
    let flush = |from: usize, to: usize, above: bool, out: &mut Vec<(usize, Extremum)>| {
        if to <= from {
            return;
        }
        let seg = &x[from..to];
        let (i, &m) = if above {
            seg.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
        } else {
            seg.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))
        }
        .unwrap_or((0, &0.0));
        // A flat top (a quantized or resting finger) has its extremum in the middle of the plateau, not at
        // its first sample: the run of samples around the extreme within `PLATEAU` of the range of it.
        let near = |v: f64| (v - m).abs() <= PLATEAU * (hi - lo);
        let (mut a, mut b) = (i, i);
        while a > 0 && near(seg[a - 1]) {
            a -= 1;
        }
        while b + 1 < seg.len() && near(seg[b + 1]) {
            b += 1;
        }
        let at = from + (a + b) / 2;
        // An extremum at the very edge of the record may be cut off; skip those.
        if at == 0 || at == x.len() - 1 {
            return;
        }
        out.push((at, if above { Extremum::Tip } else { Extremum::Pit }));
    };
    for (i, &v) in x.iter().enumerate() {
        if above && v < mid - h {
            flush(seg_start, i, true, &mut out);
            above = false;
            seg_start = i;
        } else if !above && v > mid + h {
            flush(seg_start, i, false, &mut out);
            above = true;
            seg_start = i;
        }
    }
    // The final run is open-ended (it never crossed back past the middle), so its extremum is not kept.
    out
}

/// Where fractional index `f` falls in a series of `n > 0` samples held at its ends (`f` clamped): the sample
/// at or before it, the next one, and the weight of the next.
#[inline]
pub(crate) fn clamped_index(f: f64, n: usize) -> (usize, usize, f64) {
    let f = f.clamp(0.0, (n - 1) as f64);
    // Not negative: truncation is the floor.
    let i = f as usize;
    (i, (i + 1).min(n - 1), f - i as f64)
}

/// Where fractional index `f` falls in a looping series of `n > 0` samples (`f` wrapped): the sample at or
/// before it, the next one (the first after the last), and the weight of the next.
#[inline]
pub(crate) fn circular_index(f: f64, n: usize) -> (usize, usize, f64) {
    let f = wrap(f, n as f64);
    // `f` is in 0..=n, so truncation is the floor (and n itself, a rounding of a value just below 0, is 0).
    let i = f as usize % n;
    let j = if i + 1 == n { 0 } else { i + 1 };
    (i, j, f - (f as usize) as f64)
}

/// Linear interpolation of a uniformly sampled series at fractional index `f` (clamped).
pub fn sample_linear(x: &[f64], f: f64) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let (i, j, w) = clamped_index(f, x.len());
    x[i] + (x[j] - x[i]) * w
}

/// Linear interpolation of a looping series at fractional index `f` (wrapped).
pub fn sample_circular(x: &[f64], f: f64) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let (i, j, w) = circular_index(f, x.len());
    x[i] + (x[j] - x[i]) * w
}

/// `x` wrapped into `0..period` (`period > 0`), as [`f64::rem_euclid`] computes it, and like it possibly
/// `period` itself where a value just below 0 rounds up. Without the exact remainder's bit loop (`fmod`, a
/// library call of 50 to 100 instructions, which was a fifth of a calibration's instructions): the quotient is
/// truncated and the remainder corrected into range, which differs from the exact remainder by at most a
/// rounding of `x`. Quotients beyond 2^52, infinities and NaN take `rem_euclid` itself.
#[inline]
pub fn wrap(x: f64, period: f64) -> f64 {
    let q = x / period;
    if q.is_nan() || q.abs() >= 4.5e15 {
        return x.rem_euclid(period);
    }
    let r = x - (q as i64) as f64 * period;
    if r < 0.0 {
        r + period
    } else if r >= period {
        r - period
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn wrap_is_the_euclidean_remainder_to_a_rounding() {
        let periods = [1.0, 0.0083, 2.4666666666666663, 96.0, 1234.5];
        let mut x = -5000.0;
        while x < 5000.0 {
            for p in periods {
                let w = wrap(x, p);
                let exact = x.rem_euclid(p);
                assert!((0.0..=p).contains(&w), "wrap({x}, {p}) = {w}");
                // The same point of the cycle: equal, or across the seam by a rounding.
                let d = (w - exact).abs().min(p - (w - exact).abs());
                assert!(
                    d <= 1e-12 * x.abs().max(p),
                    "wrap({x}, {p}) = {w}, rem_euclid {exact}"
                );
            }
            x += 0.7318;
        }
        assert_eq!(wrap(-1e-300, 2.0), (-1e-300f64).rem_euclid(2.0));
        assert_eq!(wrap(1e300, 3.0), 1e300f64.rem_euclid(3.0));
        assert!(wrap(f64::NAN, 1.0).is_nan());
        assert!(wrap(f64::INFINITY, 1.0).is_nan());
        // Just below a whole number of periods: not past the period.
        assert!(wrap(3.0 - 1e-17, 1.0) <= 1.0);
        assert_eq!(sample_circular(&[1.0, 2.0, 3.0], -1e-18), 1.0);
        assert_eq!(sample_circular(&[1.0, 2.0, 3.0], 4.5), 2.5);
    }

    fn wave(n: usize, period: f64, harmonic: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                (TAU * i as f64 / period).sin() + harmonic * (2.0 * TAU * i as f64 / period).sin()
            })
            .collect()
    }

    #[test]
    fn finds_the_shortest_period() {
        let s = PeriodSettings::default();
        let p = find_period(&wave(400, 50.0, 0.3), 1.0 / 60.0, &s, false).unwrap();
        assert!((p.samples - 50.0).abs() < 0.3, "{p:?}");
        // A half-period signal.
        let p = find_period(&wave(400, 25.0, 0.0), 1.0 / 60.0, &s, false).unwrap();
        assert!((p.samples - 25.0).abs() < 0.3, "{p:?}");
        // Fractional periods are refined.
        let p = find_period(&wave(600, 47.3, 0.2), 1.0 / 60.0, &s, false).unwrap();
        assert!((p.samples - 47.3).abs() < 0.5, "{p:?}");
    }

    #[test]
    fn flat_and_random_signals_have_no_period() {
        let s = PeriodSettings::default();
        assert!(find_period(&[0.5; 300], 1.0 / 60.0, &s, false).is_none());
        let mut rng = glove_data::SplitMix64::new(3);
        let noise: Vec<f64> = (0..600).map(|_| rng.normal()).collect();
        assert!(find_period(&noise, 1.0 / 60.0, &s, false).is_none());
    }

    #[test]
    fn circular_signals_are_loops() {
        let s = PeriodSettings::default();
        let one_cycle = wave(43, 43.0, 0.3);
        let p = find_period(&one_cycle, 1.0 / 60.0, &s, true).unwrap();
        assert_eq!(p.samples, 43.0);
        let two = wave(86, 43.0, 0.0);
        let p = find_period(&two, 1.0 / 60.0, &s, true).unwrap();
        assert!((p.samples - 43.0).abs() < 0.5, "{p:?}");
    }

    #[test]
    fn tips_and_pits_alternate() {
        let x = wave(500, 50.0, 0.0);
        let e = tips_and_pits(&x);
        assert!(e.len() >= 18, "{}", e.len());
        for w in e.windows(2) {
            assert_ne!(w[0].1, w[1].1);
        }
        let first_tip = e.iter().find(|(_, k)| *k == Extremum::Tip).unwrap().0;
        assert!(
            (first_tip as i64 - 12).abs() <= 1 || (first_tip as i64 - 62).abs() <= 1,
            "{first_tip}"
        );
    }
}
