//! The player's swing and timing as the phase clock follows them: a finger's turns and the swing of its last
//! halves ([`SwingTracker`]), its crossings of mid-range and the change of its cycle from one to the next
//! ([`MidCrossings`], [`TimingTracker`]); the calibration runs the same trackers over its recording to measure
//! what the clock will see ([`natural_swing`], [`timing_spread`]).

/// Weight of each completed half cycle's swing in the swing the amplitude follows: a swing made bigger (or
/// smaller) on purpose is followed within two or three half cycles, one half cycle's wobble moves it a third.
const SWING_WEIGHT: f64 = 1.0 / 3.0;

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
/// Starts at the calibration's measure ([`DriverCycle::timing_spread`](crate::calibration::model::DriverCycle::timing_spread)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TimingTracker {
    crossings: MidCrossings,
    /// The mean squared relative change from one cycle to the next.
    variance: f64,
}

impl TimingTracker {
    pub(super) fn new(x: f64, t: f64, spread: f64) -> Self {
        TimingTracker {
            crossings: MidCrossings::new(x, t),
            variance: spread * spread,
        }
    }

    /// Take the bend `x` at time `t`; `lo` and `range` the calibrated range, `period` the clip period.
    #[inline]
    pub(super) fn update(&mut self, x: f64, t: f64, lo: f64, range: f64, period: f64) {
        let variance = &mut self.variance;
        self.crossings
            .update(x, t, lo, range, TIMING_GAP * period, |e| {
                *variance += (e * e - *variance) * TIMING_WEIGHT;
            });
    }

    /// The spread the clock weighs the bend by now.
    pub(super) fn spread(&self) -> f64 {
        self.variance.max(0.0).sqrt()
    }
}

/// A finger's turns and its swing, as the phase clock sees them: the half it is in (a turn once it has come
/// back from this half's extreme by the hysteresis), that half's start and running extreme, and the swing of
/// the last halves (an exponential average). The calibration runs the same tracker over its recording to
/// measure the swing the clock will see ([`natural_swing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct SwingTracker {
    /// Whether the finger is in its rising half.
    pub(super) rising: bool,
    /// The bend where this half began, and the running extreme of this half.
    start: f64,
    pub(super) extreme: f64,
    /// The swing of the last half cycles, in the driver's units.
    pub(super) swing: f64,
}

impl SwingTracker {
    /// A tracker starting at bend `x`, rising or not, expecting `swing`.
    pub(super) fn new(x: f64, rising: bool, swing: f64) -> Self {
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
    pub(super) fn update(&mut self, x: f64, h: f64, lo: f64, range: f64) -> bool {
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
pub(super) fn step_size(r: f64, spread: f64) -> f64 {
    let band = spread.clamp(0.0, 0.9);
    if r > 1.0 + band {
        r - band
    } else if r < 1.0 - band {
        r.max(0.0) / (1.0 - band)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
