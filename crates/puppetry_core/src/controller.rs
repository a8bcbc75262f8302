//! The control stage (the paper's sections 4.3 to 4.4 and the locomotion of section 5): one glove sample at a
//! time in, joint rotations and root motion out. No allocation per frame.

use crate::calibration::{Calibration, Category, DriverSignal};
use crate::math::wrap_degrees;
use crate::skeleton::Pose;
use glove_device::GloveSample;

/// Samples of driver history kept for phase-shifted joints (at 240 Hz, about 4 s).
const HISTORY: usize = 1024;

/// What the controller produces each frame.
#[derive(Clone, Debug)]
pub struct ControlOutput {
    /// Every generalized coordinate (see [`crate::dofs::DofBasis`]).
    pub dofs: Vec<f64>,
    /// The pose: each joint's local translation and rotation (root translation: mean x/z, height from the
    /// mapping; horizontal root motion is [`Self::speed`] and [`Self::turn_rate`]).
    pub pose: Pose,
    /// Forward speed, clip units per second: stride length / current cycle; 0 when the fingers stop.
    pub speed: f64,
    /// Turn rate from the wrist's yaw, degrees per second (positive turns left).
    pub turn_rate: f64,
    /// Wrist rise above its calibration height when past the hop threshold, metres (0 otherwise).
    pub hop: f64,
    /// The current finger cycle C1, seconds.
    pub cycle: f64,
    /// Whether the fingers are cycling.
    pub moving: bool,
    /// How far the pose has settled into the rest pose (0 live .. 1 at rest).
    pub rest_blend: f64,
}

/// A fixed-capacity ring buffer of (time, value).
#[derive(Clone, Debug)]
struct History {
    times: Vec<f64>,
    values: Vec<f64>,
    head: usize,
    len: usize,
}

impl History {
    fn new() -> Self {
        History {
            times: vec![0.0; HISTORY],
            values: vec![0.0; HISTORY],
            head: 0,
            len: 0,
        }
    }

    fn push(&mut self, t: f64, v: f64) {
        self.times[self.head] = t;
        self.values[self.head] = v;
        self.head = (self.head + 1) % HISTORY;
        self.len = (self.len + 1).min(HISTORY);
    }

    /// The value at time `t`, linearly interpolated; the oldest value before the history starts.
    fn at(&self, t: f64) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let idx = |k: usize| (self.head + HISTORY - self.len + k) % HISTORY;
        // Binary search over the logical order.
        let (mut lo, mut hi) = (0usize, self.len - 1);
        if t <= self.times[idx(0)] {
            return self.values[idx(0)];
        }
        if t >= self.times[idx(hi)] {
            return self.values[idx(hi)];
        }
        while hi - lo > 1 {
            let m = (lo + hi) / 2;
            if self.times[idx(m)] <= t {
                lo = m;
            } else {
                hi = m;
            }
        }
        let (ta, tb) = (self.times[idx(lo)], self.times[idx(hi)]);
        let (va, vb) = (self.values[idx(lo)], self.values[idx(hi)]);
        if tb > ta {
            va + (vb - va) * (t - ta) / (tb - ta)
        } else {
            vb
        }
    }
}

#[derive(Clone, Debug)]
struct DriverState {
    value: f64,
    above: Option<bool>,
    last_up: Option<f64>,
    last_down: Option<f64>,
    last_crossing: f64,
    cycle: f64,
    /// The last cycle measured between two crossings (not grown while the fingers slow).
    measured: f64,
    history: History,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct ChannelState {
    x: f64,
    rising: bool,
    extreme: f64,
    started: bool,
}

/// Drives one character from one glove with a [`Calibration`].
#[derive(Clone, Debug)]
pub struct Controller {
    cal: Calibration,
    drivers: Vec<DriverState>,
    channels: Vec<ChannelState>,
    held: Vec<Option<f64>>,
    rest: Vec<f64>,
    out: ControlOutput,
    last_time: Option<f64>,
    last_wrist: f64,
}

impl Controller {
    /// A controller at rest.
    pub fn new(cal: Calibration) -> Self {
        let drivers = cal
            .drivers
            .iter()
            .map(|d| DriverState {
                value: 0.5 * (d.lo + d.hi),
                above: None,
                last_up: None,
                last_down: None,
                last_crossing: f64::NEG_INFINITY,
                cycle: d.period,
                measured: d.period,
                history: History::new(),
            })
            .collect();
        let channels = vec![
            ChannelState {
                x: 0.0,
                rising: true,
                extreme: 0.0,
                started: false
            };
            cal.channels.len()
        ];
        let rest: Vec<f64> = cal.dofs.iter().map(|d| d.rest).collect();
        let mut pose = Pose {
            translations: Vec::new(),
            rotations: Vec::new(),
        };
        cal.basis.pose(&rest, &mut pose);
        let out = ControlOutput {
            dofs: rest.clone(),
            pose,
            speed: 0.0,
            turn_rate: 0.0,
            hop: 0.0,
            cycle: cal.clip_period,
            moving: false,
            rest_blend: 1.0,
        };
        let held = vec![None; cal.dofs.len()];
        let last_wrist = cal.wrist_height;
        Controller {
            cal,
            drivers,
            channels,
            held,
            rest,
            out,
            last_time: None,
            last_wrist,
        }
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.cal
    }

    /// The current phase shift D1 = D0 * C1 / C0 of a channel, seconds.
    pub fn channel_delay(&self, channel: usize) -> f64 {
        let ch = &self.cal.channels[channel];
        let d = &self.drivers[ch.driver];
        ch.delay * d.cycle / self.cal.drivers[ch.driver].period
    }

    /// The first driver's live amplitude: its range over about the last cycle (0 before any history).
    pub fn live_amplitude(&self) -> f64 {
        let Some(d) = self.drivers.first() else {
            return 0.0;
        };
        let Some(t) = self.last_time else { return 0.0 };
        let span = d.cycle.max(1e-3);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for k in 0..16 {
            let v = d.history.at(t - span * f64::from(k) / 16.0);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (hi - lo).max(0.0)
    }

    /// The latest output.
    pub fn output(&self) -> &ControlOutput {
        &self.out
    }

    /// Feed one sample; returns this frame's output.
    pub fn update(&mut self, sample: &GloveSample) -> &ControlOutput {
        let t = sample.time;
        let dt = match self.last_time {
            Some(prev) if t > prev => t - prev,
            Some(_) => 0.0,
            None => 0.0,
        };
        self.last_time = Some(t);
        if let Some(w) = sample.wrist {
            self.last_wrist = f64::from(w.position[1]);
        }
        let settings = &self.cal.settings;

        // Drivers: value, history, online cycle C1 from crossings of the calibration mid-value.
        let mut moving = false;
        for (state, cal) in self.drivers.iter_mut().zip(&self.cal.drivers) {
            let x = cal.signal.value(sample, self.last_wrist);
            state.value = x;
            state.history.push(t, x);
            let mid = 0.5 * (cal.lo + cal.hi);
            let h = 0.1 * (cal.hi - cal.lo);
            let clamp = |c: f64| c.clamp(0.25 * cal.period, 4.0 * cal.period);
            match state.above {
                None => state.above = Some(x > mid),
                Some(false) if x > mid + h => {
                    if let Some(prev) = state.last_up {
                        state.cycle = clamp(t - prev);
                        state.measured = state.cycle;
                    }
                    state.last_up = Some(t);
                    state.above = Some(true);
                    state.last_crossing = t;
                }
                Some(true) if x < mid - h => {
                    if let Some(prev) = state.last_down {
                        state.cycle = clamp(t - prev);
                        state.measured = state.cycle;
                    }
                    state.last_down = Some(t);
                    state.above = Some(false);
                    state.last_crossing = t;
                }
                _ => {}
            }
            // A cycle still running longer than the current estimate means the fingers are slowing.
            let since = t - state.last_crossing;
            if since.is_finite() && 2.0 * since > state.cycle {
                state.cycle = clamp(2.0 * since);
            }
            if since < settings.stop_after_cycles * cal.period.max(state.measured) {
                moving = true;
            }
        }

        // Channels: (possibly delayed) driver value and direction with hysteresis.
        for (state, ch) in self.channels.iter_mut().zip(&self.cal.channels) {
            let d = &self.drivers[ch.driver];
            let dc = &self.cal.drivers[ch.driver];
            let h = settings.hysteresis * (dc.hi - dc.lo);
            if ch.delay > 0.0 {
                // A delayed channel can see its own near future in the history: take the direction from a
                // centred difference instead of waiting for the hysteresis to be crossed.
                let d1 = ch.delay * d.cycle / dc.period;
                let x = d.history.at(t - d1);
                let look = d1.min(0.08 * d.cycle);
                let ahead = d.history.at(t - d1 + look);
                let behind = d.history.at(t - d1 - look);
                let eps = 0.02 * (dc.hi - dc.lo);
                if !state.started {
                    state.started = true;
                    state.rising = ahead >= behind;
                } else if ahead > behind + eps {
                    state.rising = true;
                } else if ahead < behind - eps {
                    state.rising = false;
                }
                state.x = x;
                state.extreme = x;
                continue;
            }
            let x = d.value;
            if !state.started {
                *state = ChannelState {
                    x,
                    rising: true,
                    extreme: x,
                    started: true,
                };
            } else if state.rising {
                if x > state.extreme {
                    state.extreme = x;
                } else if x < state.extreme - h {
                    state.rising = false;
                    state.extreme = x;
                }
            } else if x < state.extreme {
                state.extreme = x;
            } else if x > state.extreme + h {
                state.rising = true;
                state.extreme = x;
            }
            state.x = x;
        }

        // Rest blending when the fingers stop.
        let target = if moving { 0.0 } else { 1.0 };
        let k = if settings.rest_time_constant > 0.0 {
            1.0 - (-dt / settings.rest_time_constant).exp()
        } else {
            1.0
        };
        self.out.rest_blend += (target - self.out.rest_blend) * k;
        let blend = self.out.rest_blend;

        // Mapping functions, extrapolation, joint limits.
        for (i, dof) in self.cal.dofs.iter().enumerate() {
            let rest = self.rest[i];
            let live = match (dof.category, dof.channel, &dof.inc, &dof.dec) {
                (Category::Exceptional, ..) | (_, None, ..) | (_, _, None, _) | (_, _, _, None) => {
                    rest
                }
                (_, Some(ch), Some(inc), Some(dec)) => {
                    let c = &self.channels[ch];
                    let f = if c.rising { inc } else { dec };
                    let y = f.eval_extrapolated(c.x, settings.extrapolation);
                    if y < dof.limits.0 || y > dof.limits.1 {
                        self.held[i].unwrap_or_else(|| y.clamp(dof.limits.0, dof.limits.1))
                    } else {
                        self.held[i] = Some(y);
                        y
                    }
                }
            };
            self.out.dofs[i] = live + (rest - live) * blend;
        }
        self.cal.basis.pose(&self.out.dofs, &mut self.out.pose);

        // Locomotion.
        let cycle = self
            .cal
            .drivers
            .iter()
            .zip(&self.drivers)
            .find(|(c, _)| !matches!(c.signal, DriverSignal::Difference(..)))
            .map_or(self.cal.clip_period, |(_, d)| d.cycle);
        self.out.cycle = cycle;
        self.out.moving = moving;
        let base = if cycle > 0.0 {
            self.cal.stride_length / cycle
        } else {
            0.0
        };
        self.out.speed = base * (1.0 - blend);
        let yaw = sample
            .wrist
            .and_then(|w| w.orientation)
            .map_or(self.cal.wrist_yaw, |o| f64::from(o.yaw));
        let off = wrap_degrees(yaw - self.cal.wrist_yaw);
        let dz = settings.yaw_deadzone;
        self.out.turn_rate = if off.abs() <= dz {
            0.0
        } else {
            settings.turn_gain * (off - dz * off.signum())
        };
        let rise = self.last_wrist - self.cal.wrist_height;
        self.out.hop = if rise > settings.hop_threshold {
            rise
        } else {
            0.0
        };
        &self.out
    }
}
