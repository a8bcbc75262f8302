//! Mapping functions: uniform cubic B-splines `y = f(x)` fitted to scattered samples.
//!
//! Each is the 2D B-spline curve `(x(u), y(u))` whose control points have evenly spaced x-coordinates over the
//! calibrated finger range, so `x(u)` is linear and `y` is a function of `x` that need not be monotonic (a
//! half-cycle joint runs a whole cycle within one finger phase).

use serde::{Deserialize, Serialize};

/// A uniform cubic B-spline `y(x)` over `[lo, hi]`, with tangent extrapolation outside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CubicBSpline {
    /// Start of the domain (the calibrated minimum finger value).
    pub lo: f64,
    /// End of the domain.
    pub hi: f64,
    /// Control point y-values (at least 4).
    pub control: Vec<f64>,
}

impl CubicBSpline {
    /// Check a spline read from a file: 4 to 1024 control points, all finite and plausible, over a finite,
    /// non-empty domain.
    ///
    /// # Errors
    /// The field that is wrong (`control[7]`).
    pub fn validate(&self) -> Result<(), String> {
        use crate::checks::{finite, within};
        if self.control.len() < 4 || self.control.len() > 1024 {
            return Err(format!(
                "control holds {} points (4 to 1024 expected)",
                self.control.len()
            ));
        }
        finite(self.lo, "lo")?;
        finite(self.hi, "hi")?;
        if self.hi <= self.lo {
            return Err(format!(
                "hi is {}, not above lo {}: an empty domain",
                self.hi, self.lo
            ));
        }
        for (c, v) in self.control.iter().enumerate() {
            within(*v, -1e9, 1e9, &format!("control[{c}]"))?;
        }
        Ok(())
    }
}

/// One span of a uniform cubic B-spline at local parameter `u` in `[0, 1]`, from its four control values.
#[inline]
pub(crate) fn cubic(u: f64, c: &[f64]) -> f64 {
    cubic_weighted(&cubic_weights(u), c)
}

/// The four weights of [`cubic`] at `u`, six times the basis: computed once, they serve every spline on the
/// same knots.
#[inline]
pub(crate) fn cubic_weights(u: f64) -> [f64; 4] {
    let v = 1.0 - u;
    let u2 = u * u;
    let u3 = u2 * u;
    [
        v * v * v,
        3.0 * u3 - 6.0 * u2 + 4.0,
        -3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0,
        u3,
    ]
}

/// [`cubic`] from its weights ([`cubic_weights`]).
#[inline]
pub(crate) fn cubic_weighted(w: &[f64; 4], c: &[f64]) -> f64 {
    (w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3]) * (1.0 / 6.0)
}

/// Cubic B-spline basis weights for local parameter `u` in `[0, 1]`.
fn basis(u: f64) -> [f64; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        (1.0 - u).powi(3) / 6.0,
        (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0,
        (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0,
        u3 / 6.0,
    ]
}

fn basis_derivative(u: f64) -> [f64; 4] {
    let u2 = u * u;
    [
        -(1.0 - u).powi(2) / 2.0,
        (9.0 * u2 - 12.0 * u) / 6.0,
        (-9.0 * u2 + 6.0 * u + 3.0) / 6.0,
        u2 / 2.0,
    ]
}

impl CubicBSpline {
    /// Number of spans.
    fn spans(&self) -> usize {
        self.control.len().saturating_sub(3).max(1)
    }

    /// (span index, local u) of `x`, clamped to the domain.
    #[inline]
    fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.spans();
        let s = ((x - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0) * n as f64;
        // `s` is non-negative, so truncation is the floor.
        let i = (s as usize).min(n - 1);
        (i, s - i as f64)
    }

    /// The value at `x` within the domain (clamped at the ends).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, u) = self.locate(x);
        self.control.get(i..i + 4).map_or(0.0, |c| cubic(u, c))
    }

    /// dy/dx at `x` within the domain.
    pub fn slope(&self, x: f64) -> f64 {
        let (i, u) = self.locate(x);
        let b = basis_derivative(u);
        let d: f64 = (0..4).map(|k| b[k] * self.control[i + k]).sum();
        d * self.spans() as f64 / (self.hi - self.lo)
    }

    /// The value at `x`, extrapolating along the end tangent for at most `limit` (a fraction of the domain's
    /// width) beyond either end, and holding beyond that.
    pub fn eval_extrapolated(&self, x: f64, limit: f64) -> f64 {
        let width = self.hi - self.lo;
        let reach = limit.max(0.0) * width;
        if x < self.lo {
            let dx = (x - self.lo).max(-reach);
            self.eval(self.lo) + self.slope(self.lo) * dx
        } else if x > self.hi {
            let dx = (x - self.hi).min(reach);
            self.eval(self.hi) + self.slope(self.hi) * dx
        } else {
            self.eval(x)
        }
    }

    /// Least-squares fit of `control_points` control points to samples `(x, y)` over `[lo, hi]`, with a
    /// second-difference penalty `smoothing` that keeps sparse regions well-behaved. Samples outside the domain
    /// are clamped onto its ends. Returns `None` for an empty or degenerate domain.
    pub fn fit(
        samples: &[(f64, f64)],
        lo: f64,
        hi: f64,
        control_points: usize,
        smoothing: f64,
    ) -> Option<CubicBSpline> {
        let m = control_points.max(4);
        if hi.is_nan() || lo.is_nan() || hi <= lo || samples.is_empty() {
            return None;
        }
        let mut spline = CubicBSpline {
            lo,
            hi,
            control: vec![0.0; m],
        };
        let mut ata = vec![0.0; m * m];
        let mut aty = vec![0.0; m];
        for &(x, y) in samples {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let (i, u) = spline.locate(x);
            let b = basis(u);
            for r in 0..4 {
                aty[i + r] += b[r] * y;
                for c in 0..4 {
                    ata[(i + r) * m + i + c] += b[r] * b[c];
                }
            }
        }
        // Penalty on second differences, scaled to the data count so it is scale-free.
        let lambda = smoothing * samples.len() as f64 / m as f64;
        for k in 0..m - 2 {
            let d = [1.0, -2.0, 1.0];
            for r in 0..3 {
                for c in 0..3 {
                    ata[(k + r) * m + k + c] += lambda * d[r] * d[c];
                }
            }
        }
        // Tiny ridge so control points with no data stay defined.
        let mean_y = samples.iter().map(|s| s.1).sum::<f64>() / samples.len() as f64;
        for k in 0..m {
            ata[k * m + k] += 1e-9;
            aty[k] += 1e-9 * mean_y;
        }
        spline.control = solve(&mut ata, &mut aty, m)?;
        Some(spline)
    }

    /// Move the curve's ends onto `y_lo` at `lo` and `y_hi` at `hi` (how f_inc and f_dec are made to meet at
    /// the ends), changing only the last spans at each end: the three control points that define an end value
    /// move together, so the end slope stays and the middle of the curve is untouched. (A linear blend across the
    /// whole domain, as before, pulled a limb's peak near one end down by half the ends' disagreement.)
    pub fn pin_ends(&mut self, y_lo: f64, y_hi: f64) {
        let (a, b) = (self.eval(self.lo), self.eval(self.hi));
        let m = self.control.len();
        if m < 6 {
            // Too few control points for separate ends: the linear blend.
            let n = self.spans() as f64;
            for (k, c) in self.control.iter_mut().enumerate() {
                let s = (k as f64 - 1.0) / n;
                *c += (y_lo - a) * (1.0 - s) + (y_hi - b) * s;
            }
            return;
        }
        for c in &mut self.control[..3] {
            *c += y_lo - a;
        }
        for c in &mut self.control[m - 3..] {
            *c += y_hi - b;
        }
    }
}

/// Solve the symmetric positive definite system `a x = b` (row-major `n x n`) by Gaussian elimination with
/// partial pivoting.
fn solve(a: &mut [f64], b: &mut [f64], n: usize) -> Option<Vec<f64>> {
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        if a[pivot * n + col].abs() < 1e-300 {
            return None;
        }
        if pivot != col {
            for k in 0..n {
                a.swap(col * n + k, pivot * n + k);
            }
            b.swap(col, pivot);
        }
        for row in col + 1..n {
            let f = a[row * n + col] / a[col * n + col];
            if f == 0.0 {
                continue;
            }
            for k in col..n {
                a[row * n + k] -= f * a[col * n + k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row * n + k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row * n + row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_non_monotonic_curve() {
        let samples: Vec<(f64, f64)> = (0..400)
            .map(|i| {
                let x = i as f64 / 399.0;
                (x, (2.0 * std::f64::consts::PI * x).sin())
            })
            .collect();
        let s = CubicBSpline::fit(&samples, 0.0, 1.0, 14, 1e-4).unwrap();
        for &(x, y) in samples.iter().step_by(20) {
            assert!((s.eval(x) - y).abs() < 0.02, "{x}: {} vs {y}", s.eval(x));
        }
        assert!(
            (s.slope(0.0) - 2.0 * std::f64::consts::PI).abs() < 0.6,
            "{}",
            s.slope(0.0)
        );
    }

    #[test]
    fn extrapolates_along_the_tangent_with_a_limit() {
        let samples: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64 / 49.0, 3.0 * i as f64 / 49.0 + 1.0))
            .collect();
        let s = CubicBSpline::fit(&samples, 0.0, 1.0, 6, 1e-6).unwrap();
        assert!((s.eval_extrapolated(1.1, 0.15) - 4.3).abs() < 1e-3);
        assert!((s.eval_extrapolated(1.3, 0.15) - 4.45).abs() < 1e-3);
        assert!((s.eval_extrapolated(-0.5, 0.15) - 0.55).abs() < 1e-3);
    }

    #[test]
    fn pinned_ends_meet() {
        let samples: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64 / 49.0, (i as f64 / 49.0).powi(2)))
            .collect();
        let mut s = CubicBSpline::fit(&samples, 0.0, 1.0, 8, 1e-4).unwrap();
        s.pin_ends(0.5, -1.0);
        assert!((s.eval(0.0) - 0.5).abs() < 1e-9);
        assert!((s.eval(1.0) + 1.0).abs() < 1e-9);
        assert!(CubicBSpline::fit(&[], 0.0, 1.0, 8, 0.0).is_none());
        assert!(CubicBSpline::fit(&samples, 1.0, 1.0, 8, 0.0).is_none());
    }
}
