//! The clip curves of the coordinates mapped by phase, compiled for the per-frame loop: one curve as a table
//! over the clip period ([`CycleTable`], for plots), and the curves that one delayed driver's clock reads
//! interleaved into rows ([`PhaseGroup`]), so that a frame finds its place in the period once per clock and
//! reads two contiguous rows.

use crate::calibration::model::{CYCLE_SAMPLES, sample_cycle};

/// A coordinate's clip curve over one clip period, compiled: [`CYCLE_SAMPLES`] values in the controller's
/// arena, linearly interpolated, wrapping.
#[derive(Clone, Copy, Debug)]
pub(super) struct CycleTable {
    offset: usize,
    scale: f64,
}

impl CycleTable {
    /// Put the table in the arena; `None` unless it has [`CYCLE_SAMPLES`] values.
    pub(super) fn new(values: &[f64], period: f64, arena: &mut Vec<f64>) -> Option<Self> {
        if values.len() != CYCLE_SAMPLES || period <= 0.0 {
            return None;
        }
        let offset = arena.len();
        arena.extend_from_slice(values);
        Some(CycleTable {
            offset,
            scale: CYCLE_SAMPLES as f64 / period,
        })
    }

    /// The curve at clip time `t`, seconds within one period (outside it, the nearest end's sample).
    #[inline]
    pub(super) fn eval(&self, t: f64, arena: &[f64]) -> f64 {
        sample_cycle(
            &arena[self.offset..self.offset + CYCLE_SAMPLES],
            t * self.scale,
        )
    }
}

/// A coordinate mapped by phase, compiled: where its value goes, the clip's mean it is scaled about, and its
/// joint limits.
#[derive(Clone, Copy, Debug)]
pub(super) struct PhaseTarget {
    pub(super) index: usize,
    pub(super) rest: f64,
    pub(super) limits: (f64, f64),
}

/// The coordinates mapped by phase that one delayed driver's clock reads: their clip curves over one period as
/// [`CYCLE_SAMPLES`] + 1 rows in the arena (the row of a clip time holds every coordinate's value there; the
/// last row repeats the first, so the interpolation across the period's end needs no test).
#[derive(Clone, Debug)]
pub(super) struct PhaseGroup {
    pub(super) delayed_driver: usize,
    /// The coordinates, those that stay within their joint limits at any swing first.
    pub(super) targets: Vec<PhaseTarget>,
    /// How many of the first targets stay within their joint limits at any swing the clock makes (their
    /// curves scaled about the rest value by up to the largest amplitude): no limit to test each frame.
    pub(super) bounded: usize,
    offset: usize,
    scale: f64,
}

/// A [`PhaseGroup`] being gathered: its coordinates and their curves, laid into the arena as rows once all
/// are in ([`PhaseGroupBuilder::build`]).
#[derive(Clone, Debug)]
pub(super) struct PhaseGroupBuilder {
    group: PhaseGroup,
    curves: Vec<Vec<f64>>,
}

impl PhaseGroupBuilder {
    /// An empty group for a clock over a clip period of `period` seconds (`None` unless positive).
    pub(super) fn new(delayed_driver: usize, period: f64) -> Option<Self> {
        (period > 0.0).then(|| PhaseGroupBuilder {
            group: PhaseGroup {
                delayed_driver,
                targets: Vec::new(),
                bounded: 0,
                offset: 0,
                scale: CYCLE_SAMPLES as f64 / period,
            },
            curves: Vec::new(),
        })
    }

    /// Add a coordinate whose curve has [`CYCLE_SAMPLES`] values; `false` (and nothing added) otherwise.
    pub(super) fn push(&mut self, target: PhaseTarget, curve: &[f64]) -> bool {
        if curve.len() != CYCLE_SAMPLES {
            return false;
        }
        self.group.targets.push(target);
        self.curves.push(curve.to_vec());
        true
    }

    /// Whether no coordinate was added.
    pub(super) fn is_empty(&self) -> bool {
        self.curves.is_empty()
    }

    /// The delayed driver whose clock the group reads.
    pub(super) fn delayed_driver(&self) -> usize {
        self.group.delayed_driver
    }

    /// The group, its curves laid into the arena as rows: first those that stay within their joint limits
    /// when scaled about their rest value by any amplitude up to `most_amplitude` (the clock's largest).
    pub(super) fn build(self, arena: &mut Vec<f64>, most_amplitude: f64) -> PhaseGroup {
        let PhaseGroupBuilder { mut group, curves } = self;
        let within = |t: &PhaseTarget, curve: &[f64]| {
            let (lo, hi) = t.limits;
            let scaled = |v: f64| t.rest + (v - t.rest) * most_amplitude;
            most_amplitude.is_finite()
                && (lo..=hi).contains(&t.rest)
                && curve.iter().all(|&v| (lo..=hi).contains(&scaled(v)))
        };
        let (mut inside, mut rest): (Vec<_>, Vec<_>) = group
            .targets
            .iter()
            .copied()
            .zip(curves)
            .partition(|(t, c)| within(t, c));
        group.bounded = inside.len();
        inside.append(&mut rest);
        let (targets, curves): (Vec<PhaseTarget>, Vec<Vec<f64>>) = inside.into_iter().unzip();
        group.targets = targets;
        group.offset = arena.len();
        for row in 0..=CYCLE_SAMPLES {
            arena.extend(curves.iter().map(|c| c[row % CYCLE_SAMPLES]));
        }
        group
    }
}

impl PhaseGroup {
    /// The two rows around clip time `t` (seconds within one period; outside it, the nearest end's row) and
    /// the weight of the second: coordinate `k`'s value is `a[k] + (b[k] - a[k]) * w`, exactly as
    /// [`CycleTable::eval`] gives it.
    #[inline]
    pub(super) fn rows<'a>(&self, t: f64, arena: &'a [f64]) -> (&'a [f64], &'a [f64], f64) {
        let f = (t * self.scale).clamp(0.0, CYCLE_SAMPLES as f64);
        let i = (f as usize).min(CYCLE_SAMPLES - 1);
        let n = self.targets.len();
        let a = self.offset + i * n;
        (&arena[a..a + n], &arena[a + n..a + 2 * n], f - i as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cycle_table_interpolates_round_the_period() {
        let values: Vec<f64> = (0..CYCLE_SAMPLES).map(|i| i as f64).collect();
        let mut arena = vec![7.0];
        let t = CycleTable::new(&values, 2.0, &mut arena).unwrap();
        assert_eq!(t.eval(0.0, &arena), 0.0);
        assert!((t.eval(1.0, &arena) - 48.0).abs() < 1e-9);
        assert!((t.eval(1.5, &arena) - 72.0).abs() < 1e-9);
        assert_eq!(t.eval(-1.0, &arena), 0.0);
        // Between the last sample and the first.
        let last = 2.0 * (CYCLE_SAMPLES as f64 - 0.5) / CYCLE_SAMPLES as f64;
        assert!((t.eval(last, &arena) - 0.5 * (CYCLE_SAMPLES as f64 - 1.0)).abs() < 1e-9);
        assert!(CycleTable::new(&values[1..], 2.0, &mut arena).is_none());
    }

    #[test]
    fn a_group_reads_each_curve_as_its_own_table_does() {
        let curves: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                (0..CYCLE_SAMPLES)
                    .map(|i| ((i * (k + 1)) as f64 * 0.21).sin() * (k + 1) as f64)
                    .collect()
            })
            .collect();
        let mut arena = vec![3.0];
        let tables: Vec<CycleTable> = curves
            .iter()
            .map(|c| CycleTable::new(c, 1.3, &mut arena).unwrap())
            .collect();
        let mut builder = PhaseGroupBuilder::new(2, 1.3).unwrap();
        // The first curve (a swing of 1) leaves limits of 1.5 when scaled by 2; the others stay within 9.
        let target = |index| PhaseTarget {
            index,
            rest: 0.0,
            limits: if index == 0 { (-1.5, 1.5) } else { (-9.0, 9.0) },
        };
        for (k, c) in curves.iter().enumerate() {
            assert!(builder.push(target(k), c));
        }
        assert!(!builder.push(target(3), &curves[0][1..]));
        let group = builder.build(&mut arena, 2.0);
        // Those that stay within their limits come first.
        let order: Vec<usize> = group.targets.iter().map(|t| t.index).collect();
        assert_eq!((order, group.bounded), (vec![1, 2, 0], 2));
        let mut t = -0.2;
        while t < 1.5 {
            let (a, b, w) = group.rows(t, &arena);
            for (slot, target) in group.targets.iter().enumerate() {
                assert_eq!(
                    a[slot] + (b[slot] - a[slot]) * w,
                    tables[target.index].eval(t, &arena),
                    "{} at {t}",
                    target.index
                );
            }
            t += 0.0031;
        }
        assert!(PhaseGroupBuilder::new(0, 0.0).is_none());
    }
}
