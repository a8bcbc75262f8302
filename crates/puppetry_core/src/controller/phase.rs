//! The phase mapping's clock (beyond the paper): each delayed driver's position in its cycle, read from the
//! finger's bend where the bend moves and carried on by the cadence where it is flat (near tips and pits, and
//! through a plateau), and the clip time that position stands for. A coordinate mapped by phase is then the
//! clip's own curve at that clip time (`tables.rs`), scaled about the clip's mean by the swing.

use crate::calibration::model::{DriverCycle, SHAPE_SAMPLES};

/// Entries of the inverse shape tables (phase and weight against the normalized bend).
const INVERSE: usize = 33;

/// How far the cadence may carry the phase past the half cycle the finger is still in, as a share of the
/// cycle: the finger's turn is seen only once it has come back by the hysteresis, and the phase goes on
/// through that; a finger held at its tip holds the limb there, not walking on.
const CARRY: f64 = 0.12;

/// The noise of the normalized bend against the drift of the cadence's prediction, in phase per unit of bend:
/// where the finger moves faster than this through its half cycle the bend decides the phase, where it moves
/// slower (near tips and pits) the cadence does. For a calibration that did not measure the player's timing
/// (files written before [`DriverCycle::timing_spread`]): the bend's sensor steps (1/63 of the full bend,
/// about 3% of a mimicking finger's range) against a cadence a few percent off over a half cycle.
const BEND_NOISE: f64 = 0.5;

/// How far the bend's reading of the phase strays, as a share of the finger's range: a bend step of noise,
/// the swing that differs from one step to the next (a tenth of the range for the project's realistic
/// player), and halves that are not all of one shape. Weighed against the cadence's error as the calibration
/// measured it on the player ([`reading_noise`]).
const BEND_SPREAD: f64 = 0.1;

/// The bounds of that ratio: never all cadence (a finger that speeds up still moves the limb in the sample it
/// arrives) nor all bend.
const READING_NOISE: (f64, f64) = (0.25, 4.0);

/// The bend's reading noise against the cadence's for a player whose cycles change by `timing_spread` (the
/// relative change from one cycle's duration to the next, as measured on the player while they play,
/// [`TimingTracker`]): a player who keeps time is followed more by the cadence, one whose steps come early and
/// late more by the bend. [`BEND_NOISE`] when not measured (0).
pub(crate) fn reading_noise(timing_spread: f64) -> f64 {
    if timing_spread > 0.0 {
        (BEND_SPREAD / timing_spread).clamp(READING_NOISE.0, READING_NOISE.1)
    } else {
        BEND_NOISE
    }
}

/// Weight of each completed half cycle's swing in the swing the amplitude follows: a swing made bigger (or
/// smaller) on purpose is followed within two or three half cycles, one half cycle's wobble moves it a third.
const SWING_WEIGHT: f64 = 1.0 / 3.0;

/// A driver's cycle compiled for the per-frame loop.
#[derive(Clone, Debug)]
pub(super) struct CompiledCycle {
    lo: f64,
    range: f64,
    pit: f64,
    tip: f64,
    span_rising: f64,
    span_falling: f64,
    period: f64,
    rising_share: f64,
    /// Clip time the joints read ahead of the driver (the delayed driver's phase shift), seconds.
    delay: f64,
    /// The phase within the rising half (0..1) at each normalized bend `k / (INVERSE - 1)`, and the square of
    /// the shape's slope there (how well the bend tells the phase); the same for the falling half (by
    /// `1 - bend`).
    rising: [(f64, f64); INVERSE],
    falling: [(f64, f64); INVERSE],
    /// The player's timing spread measured at calibration ([`DriverCycle::timing_spread`]; 0: not measured,
    /// the fixed [`BEND_NOISE`]).
    timing_spread: f64,
    hysteresis: f64,
    max_amplitude: f64,
    /// The swing the clock saw at calibration, in the driver's units, and how far it strayed
    /// ([`DriverCycle::swing`], [`DriverCycle::swing_spread`]).
    swing: f64,
    swing_spread: f64,
}

/// The weight of the bend's reading of the phase against the cadence's, where the shape's slope squared is
/// `slope2` and the bend's reading noise against the cadence's is `noise`: the Kalman gain
/// `slope^2 / (slope^2 + noise^2)`.
#[inline]
fn bend_weight(slope2: f64, noise: f64) -> f64 {
    slope2 / (slope2 + noise * noise)
}

/// Weight of each cycle-to-cycle change in the timing spread the clock follows while the player plays: a player
/// who starts to hurry or stumble is seen within two or three cycles.
const TIMING_WEIGHT: f64 = 0.25;

/// A gap between two crossings longer than this many clip periods is a stop, not a slow cycle.
const TIMING_GAP: f64 = 3.0;

/// A finger's crossings of the middle of its calibrated range, each direction once it has been
/// [`CROSSING_BAND`] of the range on the other side (where it moves fastest, so a bend step of noise moves a
/// crossing least), and the cycle between two crossings of one direction. Both the calibration's measure of the
/// player's timing ([`timing_spread`]) and the clock's as they play ([`TimingTracker`]) are made of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MidCrossings {
    last_x: f64,
    last_t: f64,
    /// Per direction (rising, falling): whether it has been on the other side, the last crossing's time, the
    /// last cycle (0: none yet).
    armed: [bool; 2],
    crossed: [Option<f64>; 2],
    cycle: [f64; 2],
}

/// How far on the other side of the middle a finger must have been for its next crossing to count, as a share
/// of the calibrated range.
const CROSSING_BAND: f64 = 0.1;

impl MidCrossings {
    fn new(x: f64, t: f64) -> Self {
        MidCrossings {
            last_x: x,
            last_t: t,
            armed: [false; 2],
            crossed: [None; 2],
            cycle: [0.0; 2],
        }
    }

    /// Take the bend `x` at time `t` (`lo`, `range`: the calibrated range); each completed cycle's relative
    /// change from the one before goes to `change`. A cycle longer than `gap` seconds is a stop, not a slow
    /// cycle: the next change is measured from the cycle after it.
    #[inline]
    fn update(
        &mut self,
        x: f64,
        t: f64,
        lo: f64,
        range: f64,
        gap: f64,
        mut change: impl FnMut(f64),
    ) {
        let (mid, h) = (lo + 0.5 * range, CROSSING_BAND * range);
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            let (a, b) = (sign * (self.last_x - mid), sign * (x - mid));
            if b < -h {
                self.armed[k] = true;
            }
            if !(self.armed[k] && a < 0.0 && b >= 0.0) {
                continue;
            }
            self.armed[k] = false;
            let f = if b > a { -a / (b - a) } else { 0.0 };
            let at = self.last_t + (t - self.last_t) * f;
            if let Some(before) = self.crossed[k] {
                let d = at - before;
                if d > gap {
                    self.cycle[k] = 0.0;
                } else {
                    if self.cycle[k] > 0.0 {
                        change(d / self.cycle[k] - 1.0);
                    }
                    self.cycle[k] = d;
                }
            }
            self.crossed[k] = Some(at);
        }
        self.last_x = x;
        self.last_t = t;
    }
}

/// Fewer cycle-to-cycle changes than this and a recording has no measured timing.
const MIN_CHANGES: usize = 6;

/// How well a player's last cycle foretells the next on a recording (`times`, the driver's values `x`, its
/// calibrated `lo` and `hi`): the RMS of the relative change from one cycle's duration to the next, the cycles
/// timed between the finger's crossings of the middle of its range, rising and falling ([`MidCrossings`]).
/// `None` with fewer than [`MIN_CHANGES`] changes.
pub(crate) fn timing_spread(times: &[f64], x: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let n = x.len().min(times.len());
    if n == 0 {
        return None;
    }
    let mut crossings = MidCrossings::new(x[0], times[0]);
    let (mut sum, mut count) = (0.0, 0usize);
    for i in 1..n {
        crossings.update(x[i], times[i], lo, hi - lo, f64::INFINITY, |e| {
            sum += e * e;
            count += 1;
        });
    }
    (count >= MIN_CHANGES).then(|| (sum / count as f64).sqrt())
}

/// The player's timing as they play: the finger's crossings of the middle of its calibrated range
/// ([`MidCrossings`]) and an exponential average of the squared relative change from one cycle to the next.
/// Starts at the calibration's measure ([`DriverCycle::timing_spread`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TimingTracker {
    crossings: MidCrossings,
    /// The mean squared relative change from one cycle to the next.
    variance: f64,
}

impl TimingTracker {
    fn new(x: f64, t: f64, spread: f64) -> Self {
        TimingTracker {
            crossings: MidCrossings::new(x, t),
            variance: spread * spread,
        }
    }

    /// Take the bend `x` at time `t`; `lo` and `range` the calibrated range, `period` the clip period.
    #[inline]
    fn update(&mut self, x: f64, t: f64, lo: f64, range: f64, period: f64) {
        let variance = &mut self.variance;
        self.crossings
            .update(x, t, lo, range, TIMING_GAP * period, |e| {
                *variance += (e * e - *variance) * TIMING_WEIGHT;
            });
    }

    /// The spread the clock weighs the bend by now.
    fn spread(&self) -> f64 {
        self.variance.max(0.0).sqrt()
    }
}

/// The inverse of a finger's shape over a half cycle (`shape`: the bend, not decreasing, at evenly spaced times
/// from 0 to 1): at each of [`INVERSE`] bends, the time the finger is there (the middle of a flat stretch) and
/// the square of the shape's slope there, from which the weight of that reading against the cadence's is
/// made ([`bend_weight`]).
fn invert(shape: &[f64]) -> [(f64, f64); INVERSE] {
    let n = shape.len();
    let mut out = [(0.0, 0.0); INVERSE];
    if n < 2 {
        return out;
    }
    let step = 1.0 / (n - 1) as f64;
    for (k, entry) in out.iter_mut().enumerate() {
        let u = k as f64 / (INVERSE - 1) as f64;
        // The first and last times the shape reaches u: a flat stretch gives its middle.
        let cross = |i: usize| -> Option<f64> {
            let (a, b) = (shape[i], shape[i + 1]);
            ((a <= u && u <= b) || (b <= u && u <= a)).then(|| {
                let f = if (b - a).abs() > 1e-12 {
                    (u - a) / (b - a)
                } else {
                    0.5
                };
                (i as f64 + f) * step
            })
        };
        let outside = if u <= shape[0] { 0.0 } else { 1.0 };
        let first = (0..n - 1).find_map(cross).unwrap_or(outside);
        let last = (0..n - 1).rev().find_map(cross).unwrap_or(outside);
        let s = 0.5 * (first + last);
        let i = ((s / step) as usize).min(n - 2);
        let slope = (shape[i + 1] - shape[i]) / step;
        *entry = (s, slope * slope);
    }
    out
}

impl CompiledCycle {
    /// Compile a driver's cycle for a delayed driver reading it `delay` seconds of clip time behind; `None`
    /// when the cycle is unusable (a hand-edited file's tables of the wrong size).
    pub(super) fn new(
        cycle: &DriverCycle,
        lo: f64,
        hi: f64,
        period: f64,
        delay: f64,
        hysteresis: f64,
        extrapolation: f64,
    ) -> Option<Self> {
        if cycle.rising.len() != SHAPE_SAMPLES || cycle.falling.len() != SHAPE_SAMPLES {
            return None;
        }
        let span_rising = (cycle.tip - cycle.pit).rem_euclid(period);
        let falling: Vec<f64> = cycle.falling.iter().map(|u| 1.0 - u).collect();
        Some(CompiledCycle {
            lo,
            range: (hi - lo).max(1e-9),
            pit: cycle.pit,
            tip: cycle.tip,
            span_rising,
            span_falling: period - span_rising,
            period,
            rising_share: cycle.rising_share.clamp(0.05, 0.95),
            delay,
            rising: invert(&cycle.rising),
            falling: invert(&falling),
            timing_spread: cycle.timing_spread.max(0.0),
            hysteresis: hysteresis.max(0.0),
            max_amplitude: 1.0 + 2.0 * extrapolation.max(0.0),
            swing: if cycle.swing > 0.0 {
                cycle.swing
            } else {
                hi - lo
            }
            .max(1e-9),
            swing_spread: cycle.swing_spread,
        })
    }

    /// The clip time the joints are at for a steady finger at normalized bend `u`, rising or falling (the
    /// bend's reading alone), seconds within the clip period.
    pub(super) fn steady_clip_time(&self, u: f64, rising: bool) -> f64 {
        let (s, _) = self.read(u, rising);
        let clip = if rising {
            self.pit + s * self.span_rising
        } else {
            self.tip + s * self.span_falling
        };
        crate::signal::wrap(clip + self.delay, self.period)
    }

    /// The bend's reading of the phase within the half (0..1) and the shape's slope squared there.
    #[inline]
    fn read(&self, u: f64, rising: bool) -> (f64, f64) {
        let (table, v) = if rising {
            (&self.rising, u)
        } else {
            (&self.falling, 1.0 - u)
        };
        let f = v.clamp(0.0, 1.0) * (INVERSE - 1) as f64;
        let i = (f as usize).min(INVERSE - 2);
        let g = f - i as f64;
        let (a, b) = (table[i], table[i + 1]);
        (a.0 + (b.0 - a.0) * g, a.1 + (b.1 - a.1) * g)
    }
}

/// A finger's turns and its swing, as the phase clock sees them: the half it is in (a turn once it has come
/// back from this half's extreme by the hysteresis), that half's start and running extreme, and the swing of
/// the last halves (an exponential average). The calibration runs the same tracker over its recording to
/// measure the swing the clock will see ([`natural_swing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct SwingTracker {
    rising: bool,
    /// The bend where this half began, and the running extreme of this half.
    start: f64,
    extreme: f64,
    /// The swing of the last half cycles, in the driver's units.
    swing: f64,
}

impl SwingTracker {
    /// A tracker starting at bend `x`, rising or not, expecting `swing`.
    fn new(x: f64, rising: bool, swing: f64) -> Self {
        SwingTracker {
            rising,
            start: x,
            extreme: x,
            swing,
        }
    }

    /// Take the next bend; `true` when the finger turned (the half changed). `h`: the hysteresis, `lo` and
    /// `range` the calibrated pit and swing, all in the driver's units. As the paper's mapping's drivers do, a
    /// finger turns with the hysteresis near the end it turns at ([`super::TURN_BAND`] of the range), and
    /// elsewhere only once it has come back [`super::FORCED_TURN`] times that: a pause in mid-swing with a
    /// little noise on it is not a turn.
    #[inline]
    fn update(&mut self, x: f64, h: f64, lo: f64, range: f64) -> bool {
        let turned = if self.rising {
            let near_end = self.extreme > lo + (1.0 - super::TURN_BAND) * range;
            x < self.extreme - if near_end { h } else { super::FORCED_TURN * h }
        } else {
            let near_end = self.extreme < lo + super::TURN_BAND * range;
            x > self.extreme + if near_end { h } else { super::FORCED_TURN * h }
        };
        if turned {
            let swing = (self.extreme - self.start).abs();
            self.swing += (swing - self.swing) * SWING_WEIGHT;
            self.start = self.extreme;
            self.rising = !self.rising;
            self.extreme = x;
        } else if (self.rising && x > self.extreme) || (!self.rising && x < self.extreme) {
            self.extreme = x;
        }
        turned
    }
}

/// Fewer turns than this and a recording has no measured natural swing.
const MIN_TURNS: usize = 8;

/// The swing the phase clock sees on a recording of a player mimicking the clip at its one size (the driver's
/// values `x`, its calibrated `lo` and `hi`, the hysteresis as a fraction of that range), and how far it
/// strays from that: the median of the tracked swing over the recording's turns, and the 95th percentile of
/// its relative distance from the median. `None` with fewer than [`MIN_TURNS`] turns after the first few.
pub(crate) fn natural_swing(x: &[f64], lo: f64, hi: f64, hysteresis: f64) -> Option<(f64, f64)> {
    let range = (hi - lo).max(1e-9);
    let first = *x.first()?;
    let mut tracker = SwingTracker::new(first, (first - lo) / range < 0.5, range);
    let h = hysteresis.max(0.0) * range;
    let mut swings = Vec::new();
    let mut turns = 0;
    for &v in x {
        if tracker.update(v, h, lo, range) {
            turns += 1;
            // The first turns measure from wherever the recording began, and the average still holds the
            // calibrated range's guess.
            if turns > 4 {
                swings.push(tracker.swing);
            }
        }
    }
    if swings.len() < MIN_TURNS {
        return None;
    }
    swings.sort_by(f64::total_cmp);
    let median = swings[swings.len() / 2];
    if median <= 1e-9 {
        return None;
    }
    let mut off: Vec<f64> = swings.iter().map(|s| (s / median - 1.0).abs()).collect();
    off.sort_by(f64::total_cmp);
    let spread = off[(off.len() * 95 / 100).min(off.len() - 1)];
    Some((median, spread))
}

/// The step's size against the clip's for a tracked swing `r` times the natural one, when the player's own
/// swing strays by up to `spread` while mimicking the clip at its one size: within that band the clip's
/// step (1); beyond it, bigger by the excess; below it, smaller in proportion down to 0 at rest.
#[inline]
fn step_size(r: f64, spread: f64) -> f64 {
    let band = spread.clamp(0.0, 0.9);
    if r > 1.0 + band {
        r - band
    } else if r < 1.0 - band {
        r.max(0.0) / (1.0 - band)
    } else {
        1.0
    }
}

/// Where a delayed driver is in its cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PhaseState {
    /// The cycle's phase, unwrapped: whole cycles plus 0..rising share (rising) or rising share..1 (falling).
    phase: f64,
    /// The finger's half, turns and swing (the natural swing before the first turn).
    turns: SwingTracker,
    /// The player's timing as they play.
    timing: TimingTracker,
    last_time: f64,
    started: bool,
    /// Clip time the driven joints are at, seconds, within one clip period.
    pub(super) clip_time: f64,
    /// This swing against the calibrated one (0 at rest .. 1 + twice the extrapolation).
    pub(super) amplitude: f64,
}

impl Default for PhaseState {
    fn default() -> Self {
        PhaseState {
            phase: 0.0,
            turns: SwingTracker::new(0.0, true, 0.0),
            timing: TimingTracker::new(0.0, 0.0, 0.0),
            last_time: 0.0,
            started: false,
            clip_time: 0.0,
            amplitude: 0.0,
        }
    }
}

impl PhaseState {
    /// Take the delayed driver's value `x` at time `t`, the driver's current cycle C1 `cycle` seconds.
    #[inline]
    pub(super) fn track(&mut self, x: f64, t: f64, cycle: f64, c: &CompiledCycle) {
        let u = (x - c.lo) / c.range;
        let h = c.hysteresis * c.range;
        let r = c.rising_share;
        if !self.started {
            let rising = u < 0.5;
            let (s, _) = c.read(u, rising);
            *self = PhaseState {
                phase: if rising { s * r } else { r + s * (1.0 - r) },
                turns: SwingTracker::new(x, rising, c.swing),
                timing: TimingTracker::new(x, t, c.timing_spread),
                last_time: t,
                started: true,
                clip_time: 0.0,
                amplitude: 0.0,
            };
        }
        let dt = (t - self.last_time).max(0.0);
        self.last_time = t;
        // The turn, with hysteresis: the finger has come back from this half's extreme.
        self.turns.update(x, h, c.lo, c.range);
        let (rising, extreme) = (self.turns.rising, self.turns.extreme);
        // A calibration that measured the player's timing follows it as they play; one that did not keeps
        // the fixed weighing.
        let noise = if c.timing_spread > 0.0 {
            self.timing.update(x, t, c.lo, c.range, c.period);
            reading_noise(self.timing.spread())
        } else {
            BEND_NOISE
        };
        // The half the finger is in, in the unwrapped phase: [base, base + r) rising, [base + r, base + 1)
        // falling, with base the whole cycles so far (the half nearest the phase carried on).
        let whole = self.phase.floor();
        let (half_start, half_len) = if rising {
            let b = if self.phase - whole >= r + 0.5 * (1.0 - r) {
                whole + 1.0
            } else {
                whole
            };
            (b, r)
        } else {
            let b = if self.phase - whole < 0.5 * r {
                whole - 1.0
            } else {
                whole
            };
            (b + r, 1.0 - r)
        };
        let by_cadence = self.phase + dt / cycle.max(1e-3);
        let (s, slope2) = c.read(u, rising);
        let mut w = bend_weight(slope2, noise);
        let mut by_bend = half_start + s * half_len;
        // Come back from this half's extreme but not yet by the hysteresis, the finger may be turning: its
        // bend reads as well in the next half, and the reading nearer the cadence's is taken.
        let back = if rising { x < extreme } else { x > extreme };
        if back {
            let (s2, slope2) = c.read(u, !rising);
            let next = half_start + half_len + s2 * (1.0 - half_len);
            if (next - by_cadence).abs() < (by_bend - by_cadence).abs() {
                (by_bend, w) = (next, bend_weight(slope2, noise));
            }
        }
        let fused = by_cadence + w * (by_bend - by_cadence);
        // Never back (a limb does not walk backwards), and carried at most a little past the finger's half.
        let limit = half_start + half_len + CARRY;
        self.phase = fused.min(limit).max(self.phase);
        let p = self.phase - self.phase.floor();
        let clip = if p < r {
            c.pit + p / r * c.span_rising
        } else {
            c.tip + (p - r) / (1.0 - r) * c.span_falling
        };
        self.clip_time = crate::signal::wrap(clip + c.delay, c.period);
        self.amplitude = step_size(self.turns.swing / c.swing, c.swing_spread).min(c.max_amplitude);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::model::DriverCycle;

    #[test]
    fn the_inverse_shape_reads_a_flat_stretch_as_its_middle_and_trusts_the_slope() {
        // A finger that moves in the middle of its half and rests at both ends.
        let shape: Vec<f64> = (0..SHAPE_SAMPLES)
            .map(|i| {
                let s = i as f64 / (SHAPE_SAMPLES - 1) as f64;
                0.5 - 0.5 * (std::f64::consts::PI * s).cos()
            })
            .collect();
        let inv = invert(&shape);
        assert!(
            (inv[INVERSE / 2].0 - 0.5).abs() < 0.02,
            "{:?}",
            inv[INVERSE / 2]
        );
        let weight = |e: (f64, f64)| bend_weight(e.1, BEND_NOISE);
        assert!(weight(inv[INVERSE / 2]) > 0.8, "mid swing trusts the bend");
        assert!(
            weight(inv[0]) < 0.3 && weight(inv[INVERSE - 1]) < 0.3,
            "the ends trust the cadence"
        );
        // A plateau: the bend at the plateau reads its middle.
        let plateau: Vec<f64> = (0..SHAPE_SAMPLES)
            .map(|i| match i {
                0..=4 => i as f64 / 8.0,
                5..=11 => 0.5,
                _ => 0.5 + (i - 11) as f64 / 10.0,
            })
            .collect();
        let inv = invert(&plateau);
        let mid = inv[INVERSE / 2];
        assert!((mid.0 - 0.5).abs() < 0.05 && weight(mid) < 0.05, "{mid:?}");
    }

    /// A finger cycle of 1 s rising half the time, its bend a raised cosine (flat at the tip and the pit), pits
    /// at clip time 0.2 and tips at 0.7 of a 1 s clip period.
    fn cosine_cycle() -> CompiledCycle {
        timed_cosine_cycle(0.0)
    }

    /// [`cosine_cycle`] for a player whose cycles change by `timing_spread` from one to the next.
    fn timed_cosine_cycle(timing_spread: f64) -> CompiledCycle {
        let shape = |rising: bool| -> Vec<f64> {
            (0..SHAPE_SAMPLES)
                .map(|i| {
                    let s = i as f64 / (SHAPE_SAMPLES - 1) as f64;
                    let u = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
                    if rising { u } else { 1.0 - u }
                })
                .collect()
        };
        let cycle = DriverCycle {
            pit: 0.2,
            tip: 0.7,
            rising_share: 0.5,
            rising: shape(true),
            falling: shape(false),
            swing: 0.0,
            swing_spread: 0.0,
            timing_spread,
        };
        CompiledCycle::new(&cycle, 0.2, 0.8, 1.0, 0.0, 0.1, 0.15).unwrap()
    }

    /// The bend of [`cosine_cycle`]'s finger at time `t` with swing `a` (1: the calibrated one).
    fn bend(t: f64, a: f64) -> f64 {
        0.5 - 0.3 * a * (std::f64::consts::TAU * t).cos()
    }

    /// Clip time within the 1 s period.
    fn wrapped(t: f64) -> f64 {
        t.rem_euclid(1.0)
    }

    /// The distance between two clip times on the 1 s circle.
    fn apart(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(1.0);
        d.min(1.0 - d)
    }

    #[test]
    fn the_clock_follows_a_steady_finger_and_stays_put_when_it_holds() {
        let c = cosine_cycle();
        let mut p = PhaseState::default();
        let mut worst: f64 = 0.0;
        for i in 0..600 {
            let t = f64::from(i) / 120.0;
            p.track(bend(t, 1.0), t, 1.0, &c);
            if t > 1.0 {
                // The finger's pit at t = 0, 1, ... is clip time 0.2.
                worst = worst.max(apart(wrapped(p.clip_time), wrapped(t + 0.2)));
                assert!((p.amplitude - 1.0).abs() < 0.02, "{}", p.amplitude);
            }
        }
        assert!(worst < 0.03, "off the clip by {worst} s of a 1 s cycle");
        // From its pit at t = 5 (clip time 0.2), then held at its tip from t = 5.5: the clock goes to the tip
        // (clip time 0.7) and at most a little past it, not round the cycle.
        let held = p.clip_time;
        for i in 0..120 {
            let t = 5.0 + f64::from(i) / 120.0;
            p.track(bend(t.min(5.5), 1.0), t, 1.0, &c);
        }
        let went = p.clip_time - held;
        assert!(
            (0.45..0.5 + CARRY + 0.01).contains(&went),
            "{held} -> {}",
            p.clip_time
        );
        let at = p.clip_time;
        for i in 0..120 {
            let t = 6.0 + f64::from(i) / 120.0;
            p.track(bend(5.5, 1.0), t, 1.0, &c);
        }
        // Held on, the limb holds (the cadence's push and the bend's reading balance a little past the tip),
        // never past what the cadence may carry it.
        assert!(
            p.clip_time - held <= 0.5 + CARRY + 1e-9,
            "{held} -> {}",
            p.clip_time
        );
        assert!(p.clip_time - at < 0.01, "{at} -> {}", p.clip_time);
    }

    #[test]
    fn an_early_turn_turns_the_limb_and_a_bigger_swing_reaches_further() {
        let c = cosine_cycle();
        let mut p = PhaseState::default();
        for i in 0..240 {
            let t = f64::from(i) / 120.0;
            p.track(bend(t, 1.0), t, 1.0, &c);
        }
        // From the pit at t = 2, the finger turns back at 60% of its rise (t = 2.3) instead of at its tip.
        let mut before = 0.0;
        for i in 0..=60 {
            let t = 2.0 + f64::from(i) / 120.0;
            let x = if t <= 2.3 {
                bend(t, 1.0)
            } else {
                bend(4.6 - t, 1.0)
            };
            p.track(x, t, 1.0, &c);
            if (t - 2.3).abs() < 1e-9 {
                before = p.clip_time;
            }
        }
        // Rising, the clip goes from 0.2 to 0.7; a turn puts it in the falling half (0.7 to 1.2).
        assert!(wrapped(before) < 0.7, "{before}");
        let after = wrapped(p.clip_time);
        assert!(!(0.2..0.7).contains(&after), "still rising: {after}");
        // A swing 20% bigger than the calibrated one, for a few cycles: the amplitude follows.
        for i in 0..600 {
            let t = 3.0 + f64::from(i) / 120.0;
            p.track(bend(t, 1.2), t, 1.0, &c);
        }
        assert!((p.amplitude - 1.2).abs() < 0.03, "{}", p.amplitude);
        // And no further than the extrapolation allows (1 + 2 x 0.15).
        for i in 0..600 {
            let t = 8.0 + f64::from(i) / 120.0;
            p.track(bend(t, 2.0), t, 1.0, &c);
        }
        assert!((p.amplitude - 1.3).abs() < 1e-9, "{}", p.amplitude);
    }

    #[test]
    fn a_pause_in_mid_swing_is_not_a_turn_and_a_short_swing_still_turns() {
        // Calibrated pit 0.2, swing 0.6, hysteresis 0.06: a rise that pauses at the middle with noise that dips
        // 1.5 hysteresis widths below the pause's highest bend, then goes on to the tip and turns there.
        let (lo, range, h) = (0.2, 0.6, 0.06);
        let mut t = SwingTracker::new(0.2, true, range);
        let mut turns = 0;
        let rise = (0..=50).map(|i| 0.2 + 0.3 * f64::from(i) / 50.0);
        let pause = (0..40).map(|i| if i % 2 == 0 { 0.5 } else { 0.5 - 1.5 * h });
        let on = (0..=50).map(|i| 0.5 + 0.3 * f64::from(i) / 50.0);
        for x in rise.chain(pause).chain(on) {
            turns += usize::from(t.update(x, h, lo, range));
        }
        assert_eq!(turns, 0, "a pause in mid-swing turned");
        assert!(t.update(0.8 - 1.1 * h, h, lo, range), "no turn at the tip");
        assert!((t.swing - range).abs() < 1e-9, "{}", t.swing);
        // Falling, the finger stops halfway and goes back up: a turn once it has come back far enough.
        for i in 0..=50 {
            t.update(0.8 - 0.3 * f64::from(i) / 50.0, h, lo, range);
        }
        assert!(!t.update(0.5 + 2.0 * h, h, lo, range));
        assert!(t.update(0.5 + (FORCED + 0.1) * h, h, lo, range));
    }

    const FORCED: f64 = super::super::FORCED_TURN;

    #[test]
    fn the_step_keeps_the_clips_size_within_the_natural_swing() {
        // Within the player's own variation, the clip's step; beyond it, bigger or smaller by the excess.
        assert_eq!(step_size(1.08, 0.1), 1.0);
        assert_eq!(step_size(0.92, 0.1), 1.0);
        assert!((step_size(1.3, 0.1) - 1.2).abs() < 1e-12);
        assert!((step_size(0.45, 0.1) - 0.5).abs() < 1e-12);
        // At rest, no step; a player who never varied gets the swing as it is.
        assert_eq!(step_size(0.0, 0.1), 0.0);
        assert!((step_size(1.17, 0.0) - 1.17).abs() < 1e-12);
        // Never smaller for a bigger swing.
        let mut last = 0.0;
        for i in 0..=200 {
            let a = step_size(f64::from(i) / 100.0, 0.12);
            assert!(a >= last, "{i}: {a} < {last}");
            last = a;
        }
    }

    /// 20 s at 60 Hz of a finger swinging 0.2..0.8 once a second, its swing varied by `vary` (a 5 s wave),
    /// quantized to 63 steps.
    fn varied_take(vary: f64) -> Vec<f64> {
        (0..1200)
            .map(|i| {
                let t = f64::from(i) / 60.0;
                let a = 1.0 + vary * (std::f64::consts::TAU * t / 5.0).sin();
                let x = 0.5 - 0.3 * a * (std::f64::consts::TAU * t).cos();
                (x * 63.0).round() / 63.0
            })
            .collect()
    }

    #[test]
    fn the_natural_swing_is_measured_as_the_clock_sees_it() {
        let (swing, spread) = natural_swing(&varied_take(0.0), 0.2, 0.8, 0.1).unwrap();
        assert!((swing - 0.6).abs() < 0.02, "{swing}");
        assert!(spread < 0.02, "{spread}");
        // A swing that wanders by 10%: the tracked swing (an average over half cycles) strays by most of it.
        let (swing, spread) = natural_swing(&varied_take(0.1), 0.2, 0.8, 0.1).unwrap();
        assert!((swing - 0.6).abs() < 0.03, "{swing}");
        assert!((0.05..0.12).contains(&spread), "{spread}");
        // Too few turns to tell.
        assert!(natural_swing(&varied_take(0.1)[..200], 0.2, 0.8, 0.1).is_none());
        assert!(natural_swing(&[], 0.2, 0.8, 0.1).is_none());
    }

    #[test]
    fn a_player_who_keeps_time_is_followed_by_the_cadence_through_a_short_swing() {
        // The reading's noise against the cadence's falls as the player's timing wanders more, within bounds.
        assert_eq!(reading_noise(0.0), BEND_NOISE);
        let mut last = f64::MAX;
        for i in 1..100 {
            let r = reading_noise(f64::from(i) / 200.0);
            assert!(r <= last && (READING_NOISE.0..=READING_NOISE.1).contains(&r));
            last = r;
        }
        // A finger keeping time exactly, its swing a tenth short of the calibrated one: the bend never reads
        // its tips and pits, and a clock that trusts it lags there. Measured timing (1% from cycle to cycle)
        // lets the cadence carry it.
        let error = |c: &CompiledCycle| {
            let mut p = PhaseState::default();
            let (mut sum, mut count) = (0.0, 0.0);
            for i in 0..1200 {
                let t = f64::from(i) / 120.0;
                p.track(bend(t, 0.9), t, 1.0, c);
                if t > 2.0 {
                    sum += apart(wrapped(p.clip_time), wrapped(t + 0.2)).powi(2);
                    count += 1.0;
                }
            }
            (sum / count).sqrt()
        };
        let (fixed, timed) = (error(&cosine_cycle()), error(&timed_cosine_cycle(0.01)));
        assert!(timed < 0.7 * fixed, "{timed} against {fixed}");
        assert!(timed < 0.02, "{timed}");
    }

    /// 20 s at 60 Hz of a finger swinging 0.2..0.8, its cycles 1 s each, every cycle's length off by up to
    /// `jitter` (alternately longer and shorter), quantized to 63 steps.
    fn timed_take(jitter: f64) -> (Vec<f64>, Vec<f64>) {
        let mut starts = vec![0.0];
        for k in 0..25 {
            let d =
                1.0 + jitter * if k % 2 == 0 { 1.0 } else { -1.0 } * (0.5 + 0.5 * (k % 3) as f64);
            starts.push(starts[k] + d);
        }
        let times: Vec<f64> = (0..1200).map(|i| f64::from(i) / 60.0).collect();
        let x = times
            .iter()
            .map(|&t| {
                let k = starts.partition_point(|&s| s <= t) - 1;
                let phase = (t - starts[k]) / (starts[k + 1] - starts[k]);
                let v = 0.5 - 0.3 * (std::f64::consts::TAU * phase).cos();
                (v * 63.0).round() / 63.0
            })
            .collect();
        (times, x)
    }

    #[test]
    fn the_timing_spread_tells_a_steady_player_from_one_whose_steps_wander() {
        let (t, x) = timed_take(0.0);
        let steady = timing_spread(&t, &x, 0.2, 0.8).unwrap();
        assert!(steady < 0.01, "{steady}");
        let (t, x) = timed_take(0.05);
        let wandering = timing_spread(&t, &x, 0.2, 0.8).unwrap();
        assert!((0.05..0.2).contains(&wandering), "{wandering}");
        assert!(timing_spread(&t[..200], &x[..200], 0.2, 0.8).is_none());
        assert!(timing_spread(&[], &[], 0.2, 0.8).is_none());
    }

    #[test]
    fn the_timing_is_followed_as_the_player_plays() {
        // A finger swinging 0.2..0.8, its cycles `d(k)` seconds, sampled at 120 Hz from the time `t0`.
        let run = |tracker: &mut TimingTracker, t0: f64, cycles: &[f64]| {
            let mut start = t0;
            for &d in cycles {
                for i in 0..(d * 120.0) as usize {
                    let t = start + i as f64 / 120.0;
                    let x = 0.5 - 0.3 * (std::f64::consts::TAU * (t - start) / d).cos();
                    tracker.update(x, t, 0.2, 0.6, 1.0);
                }
                start += d;
            }
            start
        };
        // Starting from the calibration's 5%, a player who keeps time: the spread falls towards none.
        let mut tracker = TimingTracker::new(0.2, 0.0, 0.05);
        let end = run(&mut tracker, 0.0, &[1.0; 12]);
        assert!(tracker.spread() < 0.01, "{}", tracker.spread());
        // Who starts to stumble, cycles alternately 10% long and short: seen within a few cycles (timed between
        // crossings a quarter and three quarters into them, the cycles between crossings differ by 10%).
        let stumbling: Vec<f64> = (0..8).map(|k| if k % 2 == 0 { 1.1 } else { 0.9 }).collect();
        let end = run(&mut tracker, end, &stumbling);
        assert!(
            (0.07..0.15).contains(&tracker.spread()),
            "{}",
            tracker.spread()
        );
        // A stop of ten seconds is not a slow cycle.
        let before = tracker.spread();
        run(&mut tracker, end + 10.0, &[1.0; 2]);
        assert!(
            tracker.spread() <= before,
            "{} after {before}",
            tracker.spread()
        );
    }

    #[test]
    fn the_bend_moves_the_clock_in_the_same_sample() {
        // Mid-swing, where the bend is trusted, a faster finger moves the clip time in the very sample it
        // arrives: no frame of delay.
        let c = cosine_cycle();
        let (mut slow, mut fast) = (PhaseState::default(), PhaseState::default());
        for i in 0..=150 {
            let t = f64::from(i) / 120.0;
            slow.track(bend(t, 1.0), t, 1.0, &c);
            fast.track(bend(t, 1.0), t, 1.0, &c);
        }
        let t = 151.0 / 120.0;
        slow.track(bend(t, 1.0), t, 1.0, &c);
        fast.track(bend(t + 0.05, 1.0), t, 1.0, &c);
        assert!(
            fast.clip_time > slow.clip_time + 0.02,
            "{} {}",
            fast.clip_time,
            slow.clip_time
        );
    }
}
