//! The control stage (the paper's sections 4.3 to 4.4 and the locomotion of section 5): one glove sample at a
//! time in, joint rotations and root motion out. No allocation per frame.

use crate::calibration::{Calibration, Category, DriverSignal};
use crate::dofs::DofKind;
use crate::math::Quat;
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

/// A mapping function compiled for the per-frame loop: its control points live in the controller's arena, the
/// span scale is precomputed (no division), and the extrapolation lines are ready.
#[derive(Clone, Copy, Debug)]
struct FastSpline {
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
    fn new(f: &crate::spline::BSpline1, arena: &mut Vec<f64>, limit: f64) -> Self {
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

    /// Same result as `BSpline1::eval_extrapolated`.
    #[inline]
    fn eval(&self, x: f64, arena: &[f64]) -> f64 {
        if x < self.lo {
            return self.y_lo + self.slope_lo * (x - self.lo).max(-self.reach);
        }
        if x > self.hi {
            return self.y_hi + self.slope_hi * (x - self.hi).min(self.reach);
        }
        let s = (x - self.lo) * self.scale;
        let i = (s as usize).min(self.spans - 1);
        let u = s - i as f64;
        crate::spline::cubic(u, &arena[self.offset + i..self.offset + i + 4])
    }
}

/// A driven coordinate, compiled.
#[derive(Clone, Copy, Debug)]
struct FastDof {
    index: usize,
    channel: usize,
    inc: FastSpline,
    dec: FastSpline,
    limits: (f64, f64),
}

/// The rotation of a rotation vector without `sqrt` or `sin_cos`: `cos(t/2)` and `sin(t/2)/t` as even power
/// series in `t^2`, accurate to about 1e-12 for angles up to pi (larger angles take the exact path).
#[inline]
fn exp_rotation(x: f64, y: f64, z: f64) -> Quat {
    let t2 = x * x + y * y + z * z;
    if t2 > std::f64::consts::PI * std::f64::consts::PI {
        return Quat::from_rotation_vector(crate::math::Vec3::new(x, y, z));
    }
    let q = 0.25 * t2;
    // cos(t/2) = sum (-q)^k / (2k)!,  sin(t/2)/t = 1/2 sum (-q)^k / (2k+1)!
    let c = 1.0
        - q * (1.0 / 2.0
            - q * (1.0 / 24.0
                - q * (1.0 / 720.0
                    - q * (1.0 / 40_320.0
                        - q * (1.0 / 3_628_800.0
                            - q * (1.0 / 479_001_600.0
                                - q * (1.0 / 87_178_291_200.0
                                    - q * (1.0 / 20_922_789_888_000.0))))))));
    let s = 0.5
        * (1.0
            - q * (1.0 / 6.0
                - q * (1.0 / 120.0
                    - q * (1.0 / 5_040.0
                        - q * (1.0 / 362_880.0
                            - q * (1.0 / 39_916_800.0
                                - q * (1.0 / 6_227_020_800.0
                                    - q * (1.0 / 1_307_674_368_000.0
                                        - q * (1.0 / 355_687_428_096_000.0)))))))));
    Quat::new(c, x * s, y * s, z * s)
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
    fast: Vec<FastDof>,
    arena: Vec<f64>,
    /// Joints with at least one driven rotation coordinate, with the indices of their x, y, z coordinates.
    driven_joints: Vec<(usize, [usize; 3])>,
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
        let mut arena = Vec::new();
        let fast = cal
            .dofs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.category != Category::Exceptional)
            .filter_map(|(index, d)| {
                let (channel, inc, dec) = (d.channel?, d.inc.as_ref()?, d.dec.as_ref()?);
                Some(FastDof {
                    index,
                    channel,
                    inc: FastSpline::new(inc, &mut arena, cal.settings.extrapolation),
                    dec: FastSpline::new(dec, &mut arena, cal.settings.extrapolation),
                    limits: d.limits,
                })
            })
            .collect::<Vec<_>>();
        let mut driven_joints: Vec<(usize, [usize; 3])> = Vec::new();
        for (k, d) in cal.basis.dofs.iter().enumerate() {
            if let DofKind::Rotation { joint, axis } = *d {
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
        driven_joints.retain(|(_, idx)| idx.iter().any(|k| fast.iter().any(|f| f.index == *k)));
        Controller {
            cal,
            fast,
            arena,
            driven_joints,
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

        // Mapping functions, extrapolation, joint limits (exceptional coordinates stay at rest).
        for f in &self.fast {
            let i = f.index;
            let c = &self.channels[f.channel];
            let y = if c.rising {
                f.inc.eval(c.x, &self.arena)
            } else {
                f.dec.eval(c.x, &self.arena)
            };
            let live = if y < f.limits.0 || y > f.limits.1 {
                self.held[i].unwrap_or_else(|| y.clamp(f.limits.0, f.limits.1))
            } else {
                self.held[i] = Some(y);
                y
            };
            let rest = self.rest[i];
            self.out.dofs[i] = live + (rest - live) * blend;
        }
        // The pose: the root height, and the joints that have a driven coordinate (the others keep their rest
        // rotation from construction).
        self.out.pose.translations[0][1] = self.out.dofs[0];
        for (joint, [a, b, c]) in &self.driven_joints {
            let d = &self.out.dofs;
            let r = exp_rotation(d[*a], d[*b], d[*c]);
            self.out.pose.rotations[*joint] = self.cal.basis.mean_rotations[*joint].mul_quat(r);
        }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_exponential_matches_the_exact_one() {
        let mut rng = glove_device::synthetic::SplitMix64::new(4);
        for _ in 0..10_000 {
            let v = [rng.normal(), rng.normal(), rng.normal()].map(|c| c * 1.2);
            let fast = exp_rotation(v[0], v[1], v[2]);
            let exact = Quat::from_rotation_vector(crate::math::Vec3::new(v[0], v[1], v[2]));
            assert!(fast.dot(exact).abs() > 1.0 - 1e-12, "{v:?}");
            assert!((fast.dot(fast) - 1.0).abs() < 1e-10);
        }
    }

    #[test]
    fn compiled_splines_match_the_reference() {
        let samples: Vec<(f64, f64)> = (0..200)
            .map(|i| (i as f64 / 199.0, (i as f64 / 30.0).sin()))
            .collect();
        let f = crate::spline::BSpline1::fit(&samples, 0.0, 1.0, 12, 1e-4).unwrap();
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
}
