//! Stage 7, the mapping of each coordinate, chosen by measured error on cycles it never fitted: the
//! recording cut in two at a whole number of the fingers' cycles, the mapping functions and the drivers'
//! cycles fitted on each half drive the whole recording twice (every coordinate per bend, then every one by
//! phase), and each coordinate's error is measured on the other half. A coordinate maps per bend, the paper's
//! mapping, where that measured better on both halves, and by phase otherwise: the judge is the warp's clip
//! time, which the per-bend mapping was fitted to, so a split verdict is within its noise. An exceptional
//! coordinate (not of the finger's period, held at rest by the paper) is judged on the sum of the halves: at
//! rest, or following the clip's mean cycle by phase where that measured closer. The reading of the user
//! (limb matching, lag, synchronization) is the whole recording's in both, so that only the mapping is judged.

use super::crossval::cut_at;
use super::fit::{FitInputs, fit_coordinates};
use super::model::{Calibration, Category, Mapping};
use super::quality::{Compared, Timing, replay};
use super::report::{choice_measured, rms};
use crate::coordinates::Coordinate;
use glove_data::Recording;

/// What one fold of the choice measured: the calibration fitted on its training half, whether each coordinate
/// has the phase mapping's tables there, and each coordinate's squared errors by phase on the test half with
/// their count. None of it depends on [`crate::calibration::ControlSettings::carry_turns`], which changes the
/// per-bend mapping alone: a second choice under another carry reuses it ([`choose_mappings`]).
#[derive(Clone, Debug)]
pub(super) struct FoldEvidence {
    fold: Calibration,
    ready: Vec<bool>,
    by_phase: Vec<f64>,
    counts: Vec<usize>,
}

/// Choose each driven coordinate's mapping (see the module docs) and record the evidence in
/// [`super::model::CoordinateMapping::held_out`]. A recording too short for the phase mapping's tables on
/// each half keeps every coordinate per bend. `reuse`: the folds of an earlier choice on the same fit (the
/// same inputs and hysteresis, another carry), whose fitted halves and replays by phase are taken as they are.
/// Returns the folds measured, for such a reuse.
pub(super) fn choose_mappings(
    cal: &mut Calibration,
    inputs: &FitInputs,
    recording: &Recording,
    reuse: Option<&[FoldEvidence; 2]>,
) -> Option<[FoldEvidence; 2]> {
    let [first, second] = folds(cal, inputs)?;
    let n = cal.coordinates.len();
    // One fold: fit on `train` (or take the earlier fit), replay per bend and by phase, each coordinate's
    // squared errors on `test`.
    let fold = |train: (f64, f64), test: (f64, f64), earlier: Option<&FoldEvidence>| {
        let (mut fold, ready, by_phase) = match earlier {
            Some(e) => (
                e.fold.clone(),
                e.ready.clone(),
                Some((&e.by_phase, &e.counts)),
            ),
            None => {
                let fold = fitted_on(cal, inputs, train);
                // A half too short for the phase mapping's tables drives it per bend: that is no measure of it.
                let ready: Vec<bool> = (0..n).map(|k| phase_ready(&fold, k)).collect();
                (fold, ready, None)
            }
        };
        fold.settings = cal.settings.clone();
        let mut replayed = |mapping: Mapping| {
            for d in &mut fold.coordinates {
                d.mapping = mapping;
            }
            on_test(&fold, inputs, recording, test, Timing::AtWarp)
        };
        let per_bend = replayed(Mapping::PerBend);
        let (by_phase, counts) = match by_phase {
            Some((squares, counts)) => (squares.clone(), counts.clone()),
            None => (replayed(Mapping::Phase).squares, per_bend.counts.clone()),
        };
        let squares: Vec<[f64; 2]> = (0..n).map(|k| [per_bend.squares[k], by_phase[k]]).collect();
        let evidence = FoldEvidence {
            fold,
            ready,
            by_phase,
            counts,
        };
        (squares, evidence)
    };
    // The two folds at once, one on another thread: the choice costs one fold's time on two cores.
    let [e1, e2] = reuse.map_or([None, None], |[a, b]| [Some(a), Some(b)]);
    let ((mut squares, one), (s2, two)) = std::thread::scope(|scope| {
        let other = scope.spawn(|| fold(second.0, second.1, e2));
        let mine = fold(first.0, first.1, e1);
        // A panic on the other thread is a bug of this crate: passed on as it is.
        let theirs = other
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e));
        (mine, theirs)
    });
    let halves: Vec<[[f64; 2]; 2]> = (0..n).map(|k| [squares[k], s2[k]]).collect();
    let mut counts = one.counts.clone();
    let mut ready = one.ready.clone();
    for k in 0..n {
        squares[k][0] += s2[k][0];
        squares[k][1] += s2[k][1];
        counts[k] += two.counts[k];
        ready[k] &= two.ready[k];
    }
    for k in 0..n {
        if counts[k] == 0 {
            continue;
        }
        let to_unit = |v: f64| match cal.coordinates[k].kind {
            Coordinate::Rotation { .. } => v.to_degrees(),
            _ => v,
        };
        let rms = |m: usize| to_unit((squares[k][m] / counts[k] as f64).sqrt());
        let (per_bend, by_phase) = (rms(0), rms(1));
        if !ready[k] {
            continue;
        }
        let ready = phase_ready(cal, k);
        let d = &mut cal.coordinates[k];
        d.held_out = Some((per_bend, by_phase));
        d.mapping = if ready && by_phase_wins(d.category, halves[k]) {
            Mapping::Phase
        } else {
            Mapping::PerBend
        };
    }
    Some([one, two])
}

/// Replay `recording` through `fold` and compare the followable coordinates with the clip on the `test`
/// window, at the clip time `timing` says.
fn on_test(
    fold: &Calibration,
    inputs: &FitInputs,
    recording: &Recording,
    test: Span,
    timing: Timing,
) -> super::quality::Errors {
    replay(
        fold,
        inputs.analysis,
        recording,
        inputs.warps,
        Some(test),
        Compared::Followable,
        timing,
    )
}

/// A window of recording time, seconds (from, to).
type Span = (f64, f64);

/// The recording's two folds, each (train, test) windows of recording time: cut at a whole number of the
/// fingers' cycles nearest its middle, the first half trained and the second tested, then the other way round.
fn folds(cal: &Calibration, inputs: &FitInputs) -> Option<[(Span, Span); 2]> {
    let times = &inputs.drivers.u.times;
    let (&t0, &t1) = (times.first()?, times.last()?);
    let period = cal.drivers.first().map_or(cal.clip_period, |d| d.period);
    let cut = t0 + cut_at(t1 - t0, period);
    Some([
        ((t0, cut), (cut, f64::INFINITY)),
        ((cut, f64::INFINITY), (f64::NEG_INFINITY, cut)),
    ])
}

/// `cal` with its mapping functions and its drivers' cycles fitted on the recording's `train` window alone (the
/// mapping of each coordinate kept).
fn fitted_on(cal: &Calibration, inputs: &FitInputs, train: Span) -> Calibration {
    let mut fold = cal.clone();
    let mappings: Vec<Mapping> = cal.coordinates.iter().map(|d| d.mapping).collect();
    fold.coordinates = fit_coordinates(inputs, Some(train));
    for (d, m) in fold.coordinates.iter_mut().zip(mappings) {
        d.mapping = m;
    }
    for (dc, cycle) in fold
        .drivers
        .iter_mut()
        .zip(inputs.driver_cycles(Some(train)))
    {
        dc.cycle = cycle;
    }
    fold
}

/// The held-out error of `cal`'s mappings as chosen, over the rotations of the finger's period whose choice was
/// measured (RMS of their RMS, degrees), each half cycle compared at the clip time within the warp's timing
/// spread that fits best, as the quality is ([`Timing::WithinSpread`]): the figure the warning that the mimicry
/// changed within the recording weighs against the quality. Each half is driven by the fit on the other, with
/// the mappings the choice made; `None` when no such rotation was measured.
pub(super) fn held_out_within_spread(
    cal: &Calibration,
    inputs: &FitInputs,
    recording: &Recording,
) -> Option<f64> {
    let n = cal.coordinates.len();
    let (mut squares, mut counts) = (vec![0.0; n], vec![0usize; n]);
    for (train, test) in folds(cal, inputs)? {
        let fold = fitted_on(cal, inputs, train);
        let e = on_test(&fold, inputs, recording, test, Timing::WithinSpread);
        for k in 0..n {
            squares[k] += e.squares[k];
            counts[k] += e.counts[k];
        }
    }
    let held_out = cal
        .coordinates
        .iter()
        .enumerate()
        .filter(|&(k, d)| choice_measured(d, false) && counts[k] > 0)
        .map(|(k, _)| (squares[k] / counts[k] as f64).sqrt().to_degrees());
    rms(held_out)
}

/// Whether a coordinate of `category` maps by phase, from its held-out squared errors `[per bend, by phase]`
/// on each half. A driven coordinate maps by phase unless the paper's mapping measured better on both halves:
/// the judge is the warp's clip time, a reading of the user that the per-bend mapping was fitted to and the
/// phase mapping was not, so a win on one half and a loss on the other is within its noise (docs/fidelity.md).
/// An exceptional coordinate follows its mean cycle only where that measured closer than rest over both.
fn by_phase_wins(category: Category, halves: [[f64; 2]; 2]) -> bool {
    let [a, b] = halves;
    if category == Category::Exceptional {
        a[1] + b[1] < a[0] + b[0]
    } else {
        !(a[0] < a[1] && b[0] < b[1])
    }
}

/// Whether coordinate `k` of `cal` has the phase mapping's tables: its curve and its driver's cycle.
fn phase_ready(cal: &Calibration, k: usize) -> bool {
    let d = &cal.coordinates[k];
    !d.cycle.is_empty()
        && d.delayed_driver
            .and_then(|ch| cal.delayed_drivers.get(ch))
            .and_then(|dd| cal.drivers.get(dd.driver))
            .is_some_and(|dc| dc.cycle.is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_mapping_is_kept_where_it_wins_on_both_halves() {
        // [per bend, by phase] squared errors on each half.
        assert!(!by_phase_wins(Category::Full, [[1.0, 2.0], [1.0, 1.5]]));
        assert!(by_phase_wins(Category::Full, [[2.0, 1.0], [2.0, 1.5]]));
        // A split verdict goes to the phase mapping, even where the sum favours the paper's.
        assert!(by_phase_wins(Category::Half, [[1.0, 3.0], [2.0, 1.9]]));
        // An exceptional coordinate: its mean cycle against rest over both halves.
        assert!(!by_phase_wins(
            Category::Exceptional,
            [[1.0, 3.0], [2.0, 1.9]]
        ));
        assert!(by_phase_wins(
            Category::Exceptional,
            [[2.0, 1.0], [1.0, 1.5]]
        ));
    }
}
