//! The phase mapping's clock (beyond the paper): each delayed driver's position in its cycle, read from the
//! finger's bend where the bend moves and carried on by the cadence where it is flat (near tips and pits, and
//! through a plateau), and the clip time that position stands for. A coordinate mapped by phase is then the
//! clip's own curve at that clip time (`tables.rs`), scaled about the clip's mean by the swing.

use super::trackers::{SwingTracker, TimingTracker, step_size};
use crate::calibration::model::{DriverCycle, SHAPE_SAMPLES};

/// Entries of the inverse shape tables (phase and weight against the normalized bend).
const INVERSE: usize = 33;

/// How far the cadence may carry the phase past the half cycle the finger is still in, as a share of the
/// cycle: the finger's turn is seen only once it has come back by the hysteresis, and the phase goes on
/// through that; a finger held at its tip holds the limb there, not walking on.
const CARRY: f64 = 0.12;

/// A finger that has come back from this half's extreme by more than this share of the hysteresis (more than
/// its noise, about one bend step at the default hysteresis on a P5's range) has begun to turn ...
const BACK_SEEN: f64 = 0.2;

/// ... and the cadence may carry the phase up to this much further past the half (a share of the cycle), more
/// the further it has come back, until it has come back by the hysteresis and the turn is registered: the
/// clock does not stall at [`CARRY`] waiting for the hysteresis while the finger is already on its way back
/// (RobotExpressive's run held its foot at the top of its roll, docs/fidelity.md).
const CARRY_TURNING: f64 = 0.25;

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
    pub(super) max_amplitude: f64,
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
        // Never back (a limb does not walk backwards), and carried at most a little past the finger's half; a
        // little further once the finger is seen coming back.
        let limit = half_start + half_len + carry((extreme - x).abs(), h);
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

/// How far the cadence may carry the phase past the finger's half (a share of the cycle) when the finger has
/// come back `back` from this half's extreme, `h` the hysteresis (both in the driver's units): [`CARRY`],
/// growing to [`CARRY`] + [`CARRY_TURNING`] as it comes back from [`BACK_SEEN`] of the hysteresis to all of it.
#[inline]
fn carry(back: f64, h: f64) -> f64 {
    if h <= 0.0 {
        return CARRY;
    }
    let turning = ((back / h - BACK_SEEN) / (1.0 - BACK_SEEN)).clamp(0.0, 1.0);
    CARRY + turning * CARRY_TURNING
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
    fn the_cadence_carries_a_finger_seen_turning_further_than_a_held_one() {
        let h = 0.06;
        // Held at its tip, or back by no more than its noise: the limb is carried CARRY past the half.
        assert_eq!(carry(0.0, h), CARRY);
        assert_eq!(carry(BACK_SEEN * h, h), CARRY);
        // On its way back: further, the more it has come back, up to the turn (back by the hysteresis).
        let (a, b) = (carry(0.5 * h, h), carry(0.9 * h, h));
        assert!(CARRY < a && a < b && b < CARRY + CARRY_TURNING, "{a} {b}");
        assert_eq!(carry(h, h), CARRY + CARRY_TURNING);
        assert_eq!(carry(3.0 * h, h), CARRY + CARRY_TURNING);
        // No hysteresis: nothing to see.
        assert_eq!(carry(0.1, 0.0), CARRY);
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
