//! A [`Calibration`] compiled for the per-frame loop: the mapping functions' control points and the phase
//! mapping's curves in one arena, the driven joints listed, the feet and their clocks; shared by every
//! controller made from one calibration.

use super::phase::CompiledCycle;
use super::tables::{CycleTable, PhaseGroup, PhaseGroupBuilder, PhaseTarget};
use crate::calibration::model::{Calibration, Category, Mapping};
use crate::coordinates::Coordinate;
use glam::DVec3;
use std::sync::Arc;

/// A mapping function compiled for the per-frame loop: its control points live in the controller's arena, the
/// span scale is precomputed (no division), and the extrapolation lines are ready.
#[derive(Clone, Copy, Debug)]
pub(super) struct FastSpline {
    lo: f64,
    hi: f64,
    scale: f64,
    spans: usize,
    offset: usize,
    y_lo: f64,
    slope_lo: f64,
    y_hi: f64,
    slope_hi: f64,
    reach: f64,
}

impl FastSpline {
    pub(super) fn new(f: &crate::spline::CubicBSpline, arena: &mut Vec<f64>, limit: f64) -> Self {
        let offset = arena.len();
        arena.extend_from_slice(&f.control);
        let spans = f.control.len().saturating_sub(3).max(1);
        FastSpline {
            lo: f.lo,
            hi: f.hi,
            scale: spans as f64 / (f.hi - f.lo),
            spans,
            offset,
            y_lo: f.eval(f.lo),
            slope_lo: f.slope(f.lo),
            y_hi: f.eval(f.hi),
            slope_hi: f.slope(f.hi),
            reach: limit.max(0.0) * (f.hi - f.lo),
        }
    }

    /// Same result as `CubicBSpline::eval_extrapolated`.
    #[inline]
    pub(super) fn eval(&self, x: f64, arena: &[f64]) -> f64 {
        self.eval_at(&self.knot(x), arena)
    }

    /// Where `x` falls on this function's knots: what [`Self::eval_at`] needs, the same for every function
    /// on the same knots ([`Self::same_knots`]).
    #[inline]
    pub(super) fn knot(&self, x: f64) -> Knot {
        if x < self.lo {
            return Knot::Below((x - self.lo).max(-self.reach));
        }
        if x > self.hi {
            return Knot::Above((x - self.hi).min(self.reach));
        }
        let s = (x - self.lo) * self.scale;
        let i = (s as usize).min(self.spans - 1);
        Knot::Inside(i, crate::spline::cubic_weights(s - i as f64))
    }

    /// [`Self::eval`] at a value whose [`Self::knot`] (of this function or one on the same knots) is `k`: the
    /// same result, bit for bit.
    #[inline]
    pub(super) fn eval_at(&self, k: &Knot, arena: &[f64]) -> f64 {
        match k {
            Knot::Below(d) => self.y_lo + self.slope_lo * d,
            Knot::Above(d) => self.y_hi + self.slope_hi * d,
            Knot::Inside(i, w) => {
                let c = &arena[self.offset + i..self.offset + i + 4];
                crate::spline::cubic_weighted(w, c)
            }
        }
    }

    /// Whether `other` has the same knots and extrapolation reach, so that one [`Knot`] serves both (the span
    /// scale follows from the range and the spans).
    pub(super) fn same_knots(&self, other: &FastSpline) -> bool {
        (self.lo, self.hi, self.spans, self.reach) == (other.lo, other.hi, other.spans, other.reach)
    }
}

/// Where a finger's value falls on a mapping function's knots: below its range by an extrapolation distance
/// (clamped to the reach), above it, or inside span `i` with the span's four weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Knot {
    Below(f64),
    Above(f64),
    Inside(usize, [f64; 4]),
}

/// A set of knots that mapping functions of one delayed driver share: the delayed driver, and a function on
/// them to place its value with.
#[derive(Clone, Copy, Debug)]
pub(super) struct SharedKnots {
    pub(super) delayed_driver: usize,
    pub(super) spline: FastSpline,
}

/// A driven coordinate, compiled.
#[derive(Clone, Copy, Debug)]
pub(super) struct CompiledCoordinate {
    pub(super) index: usize,
    pub(super) delayed_driver: usize,
    pub(super) inc: FastSpline,
    pub(super) dec: FastSpline,
    /// Indices into [`CalibrationTables::knots`] of the knots `inc` and `dec` are on.
    pub(super) knots: [usize; 2],
    pub(super) limits: (f64, f64),
}

/// The index in `knots` of the knots `spline` is on, read at `delayed_driver`'s value; added if new.
fn knots_of(knots: &mut Vec<SharedKnots>, delayed_driver: usize, spline: FastSpline) -> usize {
    let found = knots
        .iter()
        .position(|k| k.delayed_driver == delayed_driver && k.spline.same_knots(&spline));
    found.unwrap_or_else(|| {
        knots.push(SharedKnots {
            delayed_driver,
            spline,
        });
        knots.len() - 1
    })
}

/// A [`Calibration`] compiled for the per-frame loop: the mapping functions' control points in one arena, the
/// driven joints listed. Immutable and cheap to clone (shared), so that every controller made from one
/// calibration reads the same memory: a thousand puppets of one calibration keep one copy in the cache, as a
/// thousand animation players of one clip do.
#[derive(Clone, Debug)]
pub struct CompiledCalibration(pub(super) Arc<CalibrationTables>);

#[derive(Debug)]
pub(super) struct CalibrationTables {
    pub(super) cal: Calibration,
    pub(super) fast: Vec<CompiledCoordinate>,
    /// The distinct knots of the mapping functions in `fast`, each placed once per frame at its delayed
    /// driver's value (most calibrations: one or two per delayed driver).
    pub(super) knots: Vec<SharedKnots>,
    /// The coordinates mapped by phase ([`Mapping::Phase`]), grouped by the delayed driver whose clock they
    /// read.
    pub(super) by_phase: Vec<PhaseGroup>,
    /// Per delayed driver, its compiled cycle when a coordinate mapped by phase or a planted foot reads it,
    /// and whether a coordinate mapped by phase does (else it is tracked only while the feet are planted).
    pub(super) cycles: Vec<Option<CompiledCycle>>,
    pub(super) for_phase: Vec<bool>,
    /// The feet held on the ground ([`Calibration::feet`] whose legs' cycles are tracked), and the turn's
    /// sign in the skeleton's frame (1 when the heading's left is up x forward).
    pub(super) feet: Vec<crate::feet::FootContact>,
    pub(super) turn_sign: f64,
    pub(super) arena: Vec<f64>,
    /// Joints with at least one driven rotation coordinate, with the indices of their x, y, z coordinates.
    pub(super) driven_joints: Vec<(usize, [usize; 3])>,
    /// Translation coordinates: (coordinate, joint, component).
    pub(super) translations: Vec<(usize, usize, usize)>,
    pub(super) rest: Vec<f64>,
}

impl CompiledCalibration {
    /// Compile a calibration.
    pub fn new(cal: Calibration) -> Self {
        let rest: Vec<f64> = cal.coordinates.iter().map(|d| d.rest).collect();
        let mut arena = Vec::new();
        let mut groups: Vec<Option<PhaseGroupBuilder>> = vec![None; cal.delayed_drivers.len()];
        let mut mapped_by_phase = vec![false; cal.coordinates.len()];
        // The feet's legs read their delayed drivers' clip time: their cycles are tracked too while the feet
        // are planted.
        let mut feet = Vec::new();
        // Each delayed driver's cycle compiled once (its inverse shape tables), for every coordinate and foot
        // that reads it.
        let compiled: Vec<Option<CompiledCycle>> = (0..cal.delayed_drivers.len())
            .map(|ch| compile_cycle(&cal, ch))
            .collect();
        let has_cycle = |ch: usize| matches!(compiled.get(ch), Some(Some(_)));
        // Which of them the controller tracks: those a foot or a coordinate mapped by phase reads.
        let mut tracked = vec![false; compiled.len()];
        for (i, f) in cal.feet.iter().enumerate() {
            if has_cycle(f.delayed_driver) {
                tracked[f.delayed_driver] = true;
                feet.push(i);
            }
        }
        let mut for_phase = vec![false; cal.delayed_drivers.len()];
        for (index, d) in cal.coordinates.iter().enumerate() {
            // By phase: a driven coordinate so mapped, or an exceptional one following its mean cycle.
            if d.mapping != Mapping::Phase || !d.is_driven() {
                continue;
            }
            let Some(ch) = d.delayed_driver else { continue };
            if !has_cycle(ch) {
                continue;
            }
            if groups[ch].is_none() {
                groups[ch] = PhaseGroupBuilder::new(ch, cal.clip_period);
            }
            let Some(group) = groups[ch].as_mut() else {
                continue;
            };
            let target = PhaseTarget {
                index,
                rest: d.rest,
                limits: d.limits,
            };
            if !group.push(target, &d.cycle) {
                continue;
            }
            tracked[ch] = true;
            for_phase[ch] = true;
            mapped_by_phase[index] = true;
        }
        let by_phase: Vec<PhaseGroup> = groups
            .into_iter()
            .flatten()
            .filter(|group| !group.is_empty())
            .map(|group| {
                // The clock's swing scales a curve about its mean by at most this much.
                let most = compiled
                    .get(group.delayed_driver())
                    .and_then(Option::as_ref)
                    .map_or(f64::INFINITY, |c| c.max_amplitude);
                group.build(&mut arena, most)
            })
            .collect();
        let mut knots = Vec::new();
        let fast = cal
            .coordinates
            .iter()
            .enumerate()
            .filter(|(_, d)| d.category != Category::Exceptional)
            .filter(|(index, _)| !mapped_by_phase[*index])
            .filter_map(|(index, d)| {
                let (delayed_driver, inc, dec) =
                    (d.delayed_driver?, d.inc.as_ref()?, d.dec.as_ref()?);
                let inc = FastSpline::new(inc, &mut arena, cal.settings.extrapolation);
                let dec = FastSpline::new(dec, &mut arena, cal.settings.extrapolation);
                Some(CompiledCoordinate {
                    index,
                    delayed_driver,
                    knots: [
                        knots_of(&mut knots, delayed_driver, inc),
                        knots_of(&mut knots, delayed_driver, dec),
                    ],
                    inc,
                    dec,
                    limits: d.limits,
                })
            })
            .collect::<Vec<_>>();
        let mut driven_joints: Vec<(usize, [usize; 3])> = Vec::new();
        for (k, d) in cal.basis.coordinates.iter().enumerate() {
            if let Coordinate::Rotation { joint, axis } = *d {
                match driven_joints.iter_mut().find(|(j, _)| *j == joint) {
                    Some((_, idx)) => idx[axis] = k,
                    None => {
                        let mut idx = [usize::MAX; 3];
                        idx[axis] = k;
                        driven_joints.push((joint, idx));
                    }
                }
            }
        }
        // A planted leg's joints are rewritten every frame too (the planter turns them), driven or not.
        let planted = |j: usize| {
            feet.iter()
                .any(|&i| [cal.feet[i].hip, cal.feet[i].knee, cal.feet[i].ankle].contains(&j))
        };
        driven_joints.retain(|(j, idx)| {
            (planted(*j) && idx.iter().all(|k| *k != usize::MAX))
                || idx.iter().any(|k| {
                    fast.iter().any(|f| f.index == *k) || mapped_by_phase.get(*k) == Some(&true)
                })
        });
        let translations = cal
            .basis
            .coordinates
            .iter()
            .enumerate()
            .filter_map(|(k, d)| d.translation().map(|(j, a)| (k, j, a)))
            .collect();
        let feet: Vec<crate::feet::FootContact> =
            feet.into_iter().map(|i| cal.feet[i].clone()).collect();
        let (forward, left) = (
            DVec3::from(cal.heading.forward),
            DVec3::from(cal.heading.left),
        );
        let turn_sign = if DVec3::Y.cross(forward).dot(left) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let cycles: Vec<Option<CompiledCycle>> = compiled
            .into_iter()
            .zip(tracked)
            .map(|(cycle, tracked)| cycle.filter(|_| tracked))
            .collect();
        CompiledCalibration(Arc::new(CalibrationTables {
            cal,
            fast,
            knots,
            by_phase,
            cycles,
            for_phase,
            feet,
            turn_sign,
            arena,
            driven_joints,
            translations,
            rest,
        }))
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.0.cal
    }

    /// Bytes of the compiled mapping on the heap, not counting the calibration it was compiled from.
    pub fn heap_bytes(&self) -> usize {
        let c = &self.0;
        std::mem::size_of_val(c.fast.as_slice())
            + std::mem::size_of_val(c.knots.as_slice())
            + c.by_phase
                .iter()
                .map(|g| std::mem::size_of_val(g) + std::mem::size_of_val(g.targets.as_slice()))
                .sum::<usize>()
            + std::mem::size_of_val(c.cycles.as_slice())
            + std::mem::size_of_val(c.arena.as_slice())
            + std::mem::size_of_val(c.driven_joints.as_slice())
            + std::mem::size_of_val(c.translations.as_slice())
            + std::mem::size_of_val(c.rest.as_slice())
    }

    /// Whether two values share one compiled copy.
    pub fn ptr_eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// The cycle of delayed driver `ch` compiled for the phase mapping, when its driver has one.
pub(super) fn compile_cycle(cal: &Calibration, ch: usize) -> Option<CompiledCycle> {
    let dd = cal.delayed_drivers.get(ch)?;
    let dc = cal.drivers.get(dd.driver)?;
    CompiledCycle::new(
        dc.cycle.as_ref()?,
        dc.lo,
        dc.hi,
        cal.clip_period,
        dd.delay,
        cal.settings.hysteresis,
        cal.settings.extrapolation,
    )
}

/// What the phase mapping of coordinate `k` gives against its driver's value for a steady finger at the
/// calibrated swing, rising and falling (`(driver value, coordinate)`, 41 points each over the calibrated
/// range): the phase mapping drawn as the paper's mapping functions are, for plots. `None` for a coordinate
/// without the phase mapping's tables.
pub fn phase_mapping_by_bend(cal: &Calibration, k: usize) -> Option<[Vec<(f64, f64)>; 2]> {
    let d = cal.coordinates.get(k)?;
    let ch = d.delayed_driver?;
    let cycle = compile_cycle(cal, ch)?;
    let mut arena = Vec::new();
    let table = CycleTable::new(&d.cycle, cal.clip_period, &mut arena)?;
    let dc = &cal.drivers[cal.delayed_drivers[ch].driver];
    let half = |rising: bool| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|i| {
                let u = f64::from(i) / 40.0;
                let t = cycle.steady_clip_time(u, rising);
                (dc.lo + u * (dc.hi - dc.lo), table.eval(t, &arena))
            })
            .collect()
    };
    Some([half(true), half(false)])
}

impl From<Calibration> for CompiledCalibration {
    fn from(cal: Calibration) -> Self {
        CompiledCalibration::new(cal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compiled_splines_match_the_reference() {
        let samples: Vec<(f64, f64)> = (0..200)
            .map(|i| (i as f64 / 199.0, (i as f64 / 30.0).sin()))
            .collect();
        let f = crate::spline::CubicBSpline::fit(&samples, 0.0, 1.0, 12, 1e-4).unwrap();
        let mut arena = Vec::new();
        let fast = FastSpline::new(&f, &mut arena, 0.15);
        for i in -60..=260 {
            let x = f64::from(i) / 200.0;
            assert!(
                (fast.eval(x, &arena) - f.eval_extrapolated(x, 0.15)).abs() < 1e-12,
                "{x}"
            );
        }
    }

    #[test]
    fn functions_on_the_same_knots_share_one_placement_bit_for_bit() {
        let fit = |phase: f64, spans: usize, hi: f64| {
            let samples: Vec<(f64, f64)> = (0..200)
                .map(|i| (hi * i as f64 / 199.0, (i as f64 / 30.0 + phase).sin()))
                .collect();
            crate::spline::CubicBSpline::fit(&samples, 0.0, hi, spans, 1e-4).unwrap()
        };
        let mut arena = Vec::new();
        let a = FastSpline::new(&fit(0.0, 10, 1.0), &mut arena, 0.15);
        let b = FastSpline::new(&fit(1.3, 10, 1.0), &mut arena, 0.15);
        let (finer, wider) = (
            FastSpline::new(&fit(0.0, 16, 1.0), &mut arena, 0.15),
            FastSpline::new(&fit(0.0, 10, 1.2), &mut arena, 0.15),
        );
        assert!(a.same_knots(&b) && !a.same_knots(&finer) && !a.same_knots(&wider));
        let mut knots = Vec::new();
        let found: Vec<usize> = [(0, a), (0, b), (0, finer), (1, a), (0, wider)]
            .into_iter()
            .map(|(d, f)| knots_of(&mut knots, d, f))
            .collect();
        assert_eq!(
            found,
            [0, 0, 1, 2, 3],
            "one set per delayed driver and knots"
        );
        // Below, inside (each span and its ends) and above the range, and past the reach.
        for i in -100..=300 {
            let x = f64::from(i) / 200.0;
            let k = a.knot(x);
            assert_eq!(
                a.eval_at(&k, &arena).to_bits(),
                a.eval(x, &arena).to_bits(),
                "{x}"
            );
            assert_eq!(
                b.eval_at(&k, &arena).to_bits(),
                b.eval(x, &arena).to_bits(),
                "{x}"
            );
        }
        assert!(matches!(a.knot(-1.0), Knot::Below(d) if d == -0.15));
        assert!(matches!(a.knot(1.0), Knot::Inside(i, _) if i == a.spans - 1));
    }
}
