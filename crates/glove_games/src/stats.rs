//! Paired statistics of a two-condition session (per participant: the mean of a measure in each condition):
//! the mean difference with its 95% confidence interval, the paired t-test, the Wilcoxon signed-rank test and
//! the effect size. Student's t distribution comes from `statrs` (docs/evaluation.md says why); the signed-rank
//! test's exact distribution is counted here.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Above this many non-zero differences the signed-rank test uses the normal approximation.
const EXACT_UP_TO: usize = 30;

/// The comparison of paired values: `differences[i]` is participant `i`'s second condition minus the first.
#[derive(Clone, Debug, PartialEq)]
pub struct Paired {
    /// Participants with both conditions.
    pub n: usize,
    /// Mean difference.
    pub mean: f64,
    /// Standard deviation of the differences.
    pub sd: f64,
    /// 95% confidence interval of the mean difference (Student's t, n - 1 degrees of freedom).
    pub ci95: (f64, f64),
    /// The paired t statistic (infinite when every difference is the same and not zero).
    pub t: f64,
    /// Its two-sided p value.
    pub p_t: f64,
    /// The Wilcoxon signed-rank statistic W+ (the sum of the ranks of the positive differences; zeros dropped,
    /// ties given their mean rank).
    pub w_plus: f64,
    /// Its two-sided p value (exact up to 30 non-zero differences, else the normal approximation).
    pub p_w: f64,
    /// Cohen's d_z: the mean difference over the differences' standard deviation.
    pub dz: f64,
}

/// The paired comparison of `differences` (`None` for fewer than two, or a value that is not finite).
pub fn paired(differences: &[f64]) -> Option<Paired> {
    let n = differences.len();
    if n < 2 || differences.iter().any(|d| !d.is_finite()) {
        return None;
    }
    let nf = n as f64;
    let mean = differences.iter().sum::<f64>() / nf;
    let sd = (differences.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
    let df = nf - 1.0;
    let student = StudentsT::new(0.0, 1.0, df).ok()?;
    let se = sd / nf.sqrt();
    let half = student.inverse_cdf(0.975) * se;
    let (t, p_t) = if se > 0.0 {
        let t = mean / se;
        (t, (2.0 * (1.0 - student.cdf(t.abs()))).clamp(0.0, 1.0))
    } else if mean == 0.0 {
        (0.0, 1.0)
    } else {
        (f64::INFINITY.copysign(mean), 0.0)
    };
    let (w_plus, p_w) = signed_rank(differences);
    Some(Paired {
        n,
        mean,
        sd,
        ci95: (mean - half, mean + half),
        t,
        p_t,
        w_plus,
        p_w,
        dz: if sd > 0.0 { mean / sd } else { f64::NAN },
    })
}

/// W+ and its two-sided p value.
fn signed_rank(differences: &[f64]) -> (f64, f64) {
    let mut nonzero: Vec<f64> = differences.iter().copied().filter(|d| *d != 0.0).collect();
    if nonzero.is_empty() {
        return (0.0, 1.0);
    }
    nonzero.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Mean ranks of ties, doubled so that they are whole numbers.
    let mut doubled = vec![0usize; nonzero.len()];
    let mut i = 0;
    while i < nonzero.len() {
        let mut j = i;
        while j + 1 < nonzero.len() && nonzero[j + 1].abs() == nonzero[i].abs() {
            j += 1;
        }
        for r in &mut doubled[i..=j] {
            *r = i + j + 2;
        }
        i = j + 1;
    }
    let w2: usize = nonzero
        .iter()
        .zip(&doubled)
        .filter(|(d, _)| **d > 0.0)
        .map(|(_, r)| *r)
        .sum();
    let w_plus = w2 as f64 / 2.0;
    let m = nonzero.len();
    if m > EXACT_UP_TO {
        let mf = m as f64;
        let mean = mf * (mf + 1.0) / 4.0;
        let ties: f64 = tie_sizes(&doubled)
            .map(|t| (t.powi(3) - t) / 48.0)
            .sum::<f64>();
        let sd = (mf * (mf + 1.0) * (2.0 * mf + 1.0) / 24.0 - ties).sqrt();
        let z = (w_plus - mean) / sd;
        let p = Normal::new(0.0, 1.0).map_or(1.0, |n| 2.0 * (1.0 - n.cdf(z.abs())));
        return (w_plus, p.clamp(0.0, 1.0));
    }
    // Under no difference each sign is equally likely: count the ways to reach each doubled sum.
    let total: usize = doubled.iter().sum();
    let mut ways = vec![0f64; total + 1];
    ways[0] = 1.0;
    for &r in &doubled {
        for s in (r..=total).rev() {
            ways[s] += ways[s - r];
        }
    }
    let all = 2f64.powi(m as i32);
    let low: f64 = ways[..=w2].iter().sum::<f64>() / all;
    let high: f64 = ways[w2..].iter().sum::<f64>() / all;
    (w_plus, (2.0 * low.min(high)).min(1.0))
}

/// The sizes of the groups of tied (doubled) ranks.
fn tie_sizes(doubled: &[usize]) -> impl Iterator<Item = f64> + '_ {
    let mut k = 0;
    std::iter::from_fn(move || {
        if k >= doubled.len() {
            return None;
        }
        let start = k;
        while k < doubled.len() && doubled[k] == doubled[start] {
            k += 1;
        }
        Some((k - start) as f64)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_comparison_matches_the_textbook() {
        // R: t.test(c(1,2,3,4,5)) gives t = 4.2426, df = 4, p = 0.01324, CI 1.036757 .. 4.963243;
        // wilcox.test(c(1,2,3,4,5)) gives V = 15, p = 0.0625.
        let p = paired(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert!((p.t - 4.242_640_7).abs() < 1e-6, "{p:?}");
        assert!((p.p_t - 0.013_24).abs() < 1e-4, "{p:?}");
        assert!((p.ci95.0 - 1.036_757).abs() < 1e-5 && (p.ci95.1 - 4.963_243).abs() < 1e-5);
        assert_eq!(p.w_plus, 15.0);
        assert!((p.p_w - 0.0625).abs() < 1e-12);
        assert!((p.dz - 3.0 / 2.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn zeros_are_dropped_and_ties_share_their_rank() {
        // |1| and |-1| share ranks 1 and 2 (1.5 each), the two 2s ranks 3 and 4 (3.5): W+ = 8.5; of the 16
        // sign patterns, 3 reach 8.5 or more.
        let p = paired(&[0.0, 1.0, -1.0, 2.0, 2.0]).unwrap();
        assert_eq!(p.w_plus, 8.5);
        assert!((p.p_w - 0.375).abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn degenerate_inputs_give_no_nan_p_values() {
        assert!(paired(&[1.0]).is_none());
        assert!(paired(&[1.0, f64::NAN]).is_none());
        let same = paired(&[2.0, 2.0, 2.0]).unwrap();
        assert_eq!((same.p_t, same.t), (0.0, f64::INFINITY));
        let none = paired(&[0.0, 0.0]).unwrap();
        assert_eq!((none.p_t, none.p_w), (1.0, 1.0));
        // Many differences: the normal approximation, close to the exact count at the boundary.
        let many: Vec<f64> = (1..=40).map(|i| f64::from(i % 7) - 2.5).collect();
        let p = paired(&many).unwrap();
        assert!(p.p_w > 0.0 && p.p_w <= 1.0, "{p:?}");
    }
}
