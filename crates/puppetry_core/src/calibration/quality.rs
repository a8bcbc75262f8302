//! What a fitted calibration is worth: it must drive the legs, and its quality is the controller replayed on
//! the recording against the clip at the synchronized time, allowing for the synchronization's own timing
//! ([`replay`]).

use super::error::CalibrationError;
use super::model::{Calibration, Category, DriverSignal, Quality};
use super::warp::{ClipPoint, Warp};
use crate::analysis::ClipAnalysis;
use crate::coordinates::Coordinate;
use glove_data::Recording;

/// RMS error on the calibration recording itself above which the report warns that the mapping is poor.
pub const POOR_QUALITY_DEGREES: f64 = 8.0;

/// A calibration that drives none of the legs' coordinates moves nothing: refuse it.
pub(super) fn check_legs_driven(
    cal: &Calibration,
    analysis: &ClipAnalysis,
) -> Result<(), CalibrationError> {
    let sk = &cal.skeleton;
    let pelvis = analysis.body.pelvis;
    let legs: Vec<usize> = analysis
        .leg_effectors()
        .into_iter()
        .map(|e| analysis.effectors[e].joint)
        .collect();
    let on_leg = |j: usize| j != pelvis && legs.iter().any(|&l| sk.is_ancestor(j, l));
    let driven = cal
        .coordinates
        .iter()
        .any(|d| d.category != Category::Exceptional && on_leg(d.kind.joint()));
    // A hop moves the body as a whole: the pelvis's bob counts.
    let hop = cal
        .drivers
        .iter()
        .any(|d| d.signal == DriverSignal::WristHeight);
    let bob = hop
        && cal
            .coordinates
            .iter()
            .any(|d| d.category != Category::Exceptional);
    if driven || bob {
        return Ok(());
    }
    Err(CalibrationError::NothingDriven {
        limbs: legs
            .iter()
            .map(|&l| sk.joints[l].name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        period: cal.clip_period,
    })
}

/// Squared errors of each coordinate, summed, with their counts, from [`replay`].
pub(super) struct Errors {
    /// Per coordinate, the sum of squared errors against the clip (radians or clip units), at the clip time
    /// the [`Timing`] says.
    pub(super) squares: Vec<f64>,
    /// Per coordinate, the samples compared.
    pub(super) counts: Vec<usize>,
    /// The controller's root speed at each sample compared.
    pub(super) speeds: Vec<f64>,
    /// Samples compared.
    pub(super) samples: usize,
}

/// Which coordinates a [`replay`] compares with the clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Compared {
    /// Those the controller moves ([`super::model::CoordinateMapping::is_driven`]): the quality.
    Driven,
    /// Those with a delayed driver, held at rest or not: the mapping choice, which weighs rest against the
    /// clip's mean cycle for an exceptional one.
    Followable,
}

/// At which clip time a [`replay`] compares a sample with the clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Timing {
    /// The warp's: the mapping choice, which the per-bend mapping's fit to the same warp is judged by.
    AtWarp,
    /// Each half cycle of a driver (a warp segment) at the clip time shifted by up to its warp's timing spread
    /// ([`SHIFTS`]) that fits its rotations best: the quality and the self-check. The warp reads the time the
    /// user followed from the finger's turns, and a turn read a few hundredths of a second off (a flat tip, a
    /// bend step of noise) counts at the warp's time as the mapping's error where the limb moves fast; a pose
    /// off the clip's path is no nearer it at any shift. Only the rotations the figure is read from are
    /// shifted (all of them for [`Compared::Driven`], those of the finger's period for
    /// [`Compared::Followable`]); the others count at the warp's time.
    WithinSpread,
}

/// The clip times a half cycle of the quality's comparison may be shifted by, in multiples of its warp's
/// timing spread ([`Warp::timing_spread`]).
const SHIFTS: [f64; 7] = [-1.0, -2.0 / 3.0, -1.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];

/// The largest shift, as a share of the clip period: a player whose turns scatter more than this is judged
/// as though they scattered this much.
const MAX_SHIFT_CYCLES: f64 = 0.1;

/// One driver's comparison in a [`replay`] that allows for the warp's timing: the squared errors of the
/// current half cycle (warp segment) at each shift, until the segment ends and the best shift's are kept.
struct TimedSegment {
    segment: Option<usize>,
    shifts: Vec<f64>,
    /// The driver's compared coordinates that count at the warp's time.
    plain: Vec<usize>,
    /// Those compared at the shifts: the rotations the timed figure is read from (the quality's, or the
    /// driven ones of the choice's).
    shifted: Vec<usize>,
    /// Squared errors of the shifted ones, `[shift * shifted.len() + slot]`.
    sums: Vec<f64>,
}

impl TimedSegment {
    /// Keep the best shift's squared errors of the segment that ended, and start anew.
    fn flush(&mut self, squares: &mut [f64]) {
        let n = self.shifted.len();
        if n == 0 {
            return;
        }
        let scores: Vec<f64> = self.sums.chunks(n).map(|c| c.iter().sum()).collect();
        // Ties go to the unshifted comparison (the middle shift).
        let middle = self.shifts.len() / 2;
        let best = (0..scores.len()).fold(
            middle,
            |best, j| {
                if scores[j] < scores[best] { j } else { best }
            },
        );
        for (&k, e) in self
            .shifted
            .iter()
            .zip(&self.sums[best * n..(best + 1) * n])
        {
            squares[k] += e;
        }
        self.sums.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// Replay `recording` through the controller on `cal` and compare the `which` coordinates with the clip at the
/// time the user followed (`warps`), at the samples inside `window` (the controller fed from two clip periods
/// before it) after the first 1.5 clip periods it was fed, at the clip time `timing` says.
pub(super) fn replay(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
    window: super::cycle::Window,
    which: Compared,
    timing: Timing,
) -> Errors {
    let mut ctl = crate::controller::Controller::new(cal.clone());
    // The controller starts two clip periods before the window (its cycle estimates warm), and compares from
    // 1.5 periods after it starts.
    let first = recording.samples.first().map_or(0.0, |s| s.time);
    let fed = window.map_or(first, |(a, _)| first.max(a - 2.0 * cal.clip_period));
    let start = fed + 1.5 * cal.clip_period;
    let end = window.map_or(f64::INFINITY, |(_, b)| b);
    let n = cal.coordinates.len();
    let mut e = Errors {
        squares: vec![0.0; n],
        counts: vec![0; n],
        speeds: Vec::new(),
        samples: 0,
    };
    // Each compared coordinate with its driver.
    let compared: Vec<(usize, usize)> = cal
        .coordinates
        .iter()
        .enumerate()
        .filter(|(_, d)| which == Compared::Followable || d.is_driven())
        .filter_map(|(k, d)| Some((k, cal.delayed_drivers.get(d.delayed_driver?)?.driver)))
        .filter(|&(_, driver)| driver < warps.len())
        .collect();
    let mut timed: Vec<TimedSegment> = warps
        .iter()
        .enumerate()
        .map(|(driver, warp)| {
            let spread = warp
                .timing_spread
                .min(MAX_SHIFT_CYCLES * cal.clip_period)
                .max(0.0);
            let shifts: Vec<f64> = if timing == Timing::WithinSpread && spread > 0.0 {
                SHIFTS.iter().map(|f| f * spread).collect()
            } else {
                vec![0.0]
            };
            let (shifted, plain): (Vec<usize>, Vec<usize>) = compared
                .iter()
                .filter(|&&(_, d)| d == driver)
                .map(|&(k, _)| k)
                .partition(|&k| {
                    let d = &cal.coordinates[k];
                    let rotation = matches!(d.kind, Coordinate::Rotation { .. });
                    let read = which == Compared::Driven || d.category != Category::Exceptional;
                    shifts.len() > 1 && rotation && read
                });
            let sums = vec![0.0; shifts.len() * shifted.len()];
            TimedSegment {
                segment: None,
                shifts,
                plain,
                shifted,
                sums,
            }
        })
        .collect();
    let frames = analysis.curves.first().map_or(0, Vec::len);
    let point = |c: f64| ClipPoint::new(c, frames, analysis.frame_time, cal.clip_loops);
    for s in &recording.samples {
        if s.time < fed {
            continue;
        }
        if s.time >= end {
            break;
        }
        let out = ctl.update(s);
        if s.time < start || !super::cycle::inside(window, s.time) {
            continue;
        }
        e.speeds.push(out.speed);
        for (warp, seg) in warps.iter().zip(&mut timed) {
            // The clip time this driver's user followed, once per sample (and per shift).
            let Some((c, _)) = warp.clip_time_at(s.time) else {
                continue;
            };
            let p = point(c);
            for &k in &seg.plain {
                let err = out.coordinates[k] - p.value(&analysis.curves[k]);
                e.squares[k] += err * err;
                e.counts[k] += 1;
            }
            if seg.shifted.is_empty() {
                continue;
            }
            let segment = warp.segment(s.time);
            if seg.segment != segment {
                seg.flush(&mut e.squares);
                seg.segment = segment;
            }
            let m = seg.shifted.len();
            for (j, shift) in seg.shifts.iter().enumerate() {
                let p = point(c + shift);
                for (slot, &k) in seg.shifted.iter().enumerate() {
                    let err = out.coordinates[k] - p.value(&analysis.curves[k]);
                    seg.sums[j * m + slot] += err * err;
                }
            }
            for &k in &seg.shifted {
                e.counts[k] += 1;
            }
        }
        e.samples += 1;
    }
    for seg in &mut timed {
        seg.flush(&mut e.squares);
    }
    e
}

/// Replay the calibration recording through the controller and compare with the clip at the synchronized time.
pub(super) fn measure_quality(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
) -> Quality {
    let Errors {
        squares: mut sq,
        mut counts,
        speeds,
        samples,
    } = replay(
        cal,
        analysis,
        recording,
        warps,
        None,
        Compared::Driven,
        Timing::WithinSpread,
    );
    // The quality is in degrees: the rotations only.
    for (k, d) in cal.coordinates.iter().enumerate() {
        if !matches!(d.kind, Coordinate::Rotation { .. }) {
            (sq[k], counts[k]) = (0.0, 0);
        }
    }
    let (mut total, mut n) = (0.0, 0usize);
    let mut per_coordinate = Vec::new();
    for k in 0..sq.len() {
        if counts[k] == 0 {
            continue;
        }
        total += sq[k];
        n += counts[k];
        let rms = (sq[k] / counts[k] as f64).sqrt().to_degrees();
        per_coordinate.push((cal.coordinates[k].kind.name(&cal.skeleton), rms));
    }
    per_coordinate.sort_by(|a, b| b.1.total_cmp(&a.1));
    let worst = per_coordinate.first().cloned();
    let clip_speed = cal.stride_length / cal.clip_period;
    let mean_speed = speeds.iter().sum::<f64>() / speeds.len().max(1) as f64;
    Quality {
        rms_degrees: if n > 0 {
            (total / n as f64).sqrt().to_degrees()
        } else {
            0.0
        },
        worst,
        speed_error: if clip_speed > 0.0 {
            (mean_speed - clip_speed).abs() / clip_speed
        } else {
            0.0
        },
        per_coordinate,
        samples,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::drivers::read_drivers;
    use crate::calibration::matching::match_limbs;
    use crate::calibration::sync::synchronize;

    /// The warps shifted by `shift` seconds of clip time (the judge believing the user followed later).
    fn shifted(warps: &[Warp], shift: f64) -> Vec<Warp> {
        let mut out = warps.to_vec();
        for w in &mut out {
            for e in &mut w.events {
                e.clip_time += shift;
            }
        }
        out
    }

    #[test]
    fn the_quality_allows_for_the_warps_timing_and_no_more() {
        let (reference, take) = super::super::test_support::authored_walk_take();
        let (clip, analysis) = (&reference.clip, &reference.analysis);
        let options = Default::default();
        let cal = super::super::calibrate_reference(&reference, &take.recording, &options).unwrap();
        let drivers = read_drivers(analysis, &take.recording, &options).unwrap();
        let matching = match_limbs(analysis, clip, &drivers, &options).unwrap();
        let (warps, _) = synchronize(analysis, clip, &drivers, &matching).unwrap();
        let spread = warps.iter().map(|w| w.timing_spread).fold(0.0, f64::max);
        assert!(
            spread > 0.0 && spread < MAX_SHIFT_CYCLES * cal.clip_period,
            "{spread}"
        );
        let q = |w: &[Warp]| measure_quality(&cal, analysis, &take.recording, w).rms_degrees;
        let at_warp = |w: &[Warp]| {
            let e = replay(
                &cal,
                analysis,
                &take.recording,
                w,
                None,
                Compared::Driven,
                Timing::AtWarp,
            );
            let rotations = cal
                .coordinates
                .iter()
                .enumerate()
                .filter(|(_, d)| matches!(d.kind, Coordinate::Rotation { .. }));
            let (s, n) = rotations.fold((0.0, 0), |(s, n), (k, _)| {
                (s + e.squares[k], n + e.counts[k])
            });
            (s / n as f64).sqrt().to_degrees()
        };
        let (good, good_at_warp) = (q(&warps), at_warp(&warps));
        // The best time within the spread is never worse than the warp's own.
        assert!(good <= good_at_warp + 1e-9, "{good} against {good_at_warp}");
        // A judge off by half the spread costs little; one off by a quarter of a cycle, far past any spread,
        // costs as much as it does at the warp's time less what the spread allows.
        let near = q(&shifted(&warps, 0.5 * spread));
        assert!(
            near < good + 0.5 * (at_warp(&shifted(&warps, 0.5 * spread)) - good),
            "{near}"
        );
        let quarter = 0.25 * cal.clip_period;
        let far = q(&shifted(&warps, quarter));
        let far_at_warp = at_warp(&shifted(&warps, quarter));
        assert!(
            far > 3.0 * good && far > 0.6 * far_at_warp,
            "{far} against {far_at_warp} ({good})"
        );
    }
}
