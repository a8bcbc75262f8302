//! The control stage (the paper's sections 4.3 to 4.4 and the locomotion of section 5): one glove sample at a
//! time in, joint rotations and root motion out. No allocation per frame.

use crate::calibration::model::{CalibratedDriver, Calibration, ControlSettings, DriverSignal};
use crate::rotation::wrap_degrees;
use crate::skeleton::Pose;
use glam::DQuat;
use glam::DVec3;
use glove_data::GloveSample;

mod compiled;
mod history;
mod phase;
mod tables;
mod trackers;

use compiled::CalibrationTables;
pub use compiled::{CompiledCalibration, phase_mapping_by_bend};

use history::History;
use phase::PhaseState;
pub(crate) use phase::reading_noise;
pub(crate) use trackers::{natural_swing, timing_spread};

/// A finger turns (tip or pit) within this fraction of its calibrated range from the end it turns at ...
const TURN_BAND: f64 = 0.15;
/// ... or anywhere, once it has come back this many hysteresis widths (a short swing that stops before the
/// band still turns).
const FORCED_TURN: f64 = 3.0;

/// What the controller produces each frame.
#[derive(Clone, Debug)]
pub struct ControlOutput {
    /// Every generalized coordinate (see [`crate::coordinates::CoordinateBasis`]).
    pub coordinates: Vec<f64>,
    /// The pose: each joint's local translation and rotation (root translation: mean x/z, height from the
    /// mapping; horizontal root motion is [`Self::speed`] and [`Self::turn_rate`]).
    pub pose: Pose,
    /// Forward speed, clip units per second: stride length / current cycle; 0 when the fingers stop.
    pub speed: f64,
    /// Turn rate from the wrist's yaw (or a wristless glove's joystick), degrees per second (positive turns left).
    pub turn_rate: f64,
    /// Wrist rise above its calibration height when past the hop threshold, metres (0 otherwise); a wristless
    /// glove's hop button held gives `ControlSettings::button_hop_rise`.
    pub hop: f64,
    /// The current finger cycle C1, seconds.
    pub cycle: f64,
    /// Whether the fingers are cycling.
    pub moving: bool,
    /// How far the pose has settled into the rest pose (0 live .. 1 at rest).
    pub rest_blend: f64,
}

/// The rotation of a rotation vector without `sqrt` or `sin_cos`: `cos(t/2)` and `sin(t/2)/t` as even power
/// series in `t^2`, accurate to about 1e-12 for angles up to pi (larger angles take the exact path); up to
/// one radian, where nearly every joint of a gait stays about its mean rotation, three terms fewer reach the
/// same accuracy. The series are summed by Estrin's scheme (pairs of terms, then pairs of pairs) rather than
/// Horner's: the same terms in fewer dependent steps, which is what a pose of 20-odd joints waits on.
#[inline]
fn exp_rotation(x: f64, y: f64, z: f64) -> DQuat {
    let t2 = x * x + y * y + z * z;
    if t2 > std::f64::consts::PI * std::f64::consts::PI {
        return DQuat::from_scaled_axis(DVec3::new(x, y, z));
    }
    // cos(t/2) = sum p^k / (2k)!,  sin(t/2)/t = 1/2 sum p^k / (2k+1)!,  with p = -(t/2)^2.
    let p = -0.25 * t2;
    let p2 = p * p;
    let p4 = p2 * p2;
    // The terms up to p^5: enough for |p| <= 1/4 (t up to one radian), where the first left out is under 1e-12
    // (p^6 / 12! and p^6 / 13!) ...
    let mut c = (1.0 + p * (1.0 / 2.0))
        + p2 * (1.0 / 24.0 + p * (1.0 / 720.0))
        + p4 * (1.0 / 40_320.0 + p * (1.0 / 3_628_800.0));
    let mut s = (1.0 + p * (1.0 / 6.0))
        + p2 * (1.0 / 120.0 + p * (1.0 / 5_040.0))
        + p4 * (1.0 / 362_880.0 + p * (1.0 / 39_916_800.0));
    // ... and up to p^8 beyond it.
    if t2 > 1.0 {
        let p8 = p4 * p4;
        c += p4 * p2 * (1.0 / 479_001_600.0 + p * (1.0 / 87_178_291_200.0))
            + p8 * (1.0 / 20_922_789_888_000.0);
        s += p4 * p2 * (1.0 / 6_227_020_800.0 + p * (1.0 / 1_307_674_368_000.0))
            + p8 * (1.0 / 355_687_428_096_000.0);
    }
    let s = 0.5 * s;
    DQuat::from_xyzw(x * s, y * s, z * s, c)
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
struct DelayedDriverState {
    x: f64,
    rising: bool,
    /// Weight of the other phase's mapping, 0..1: how far the finger has come back from its running extreme,
    /// as a fraction of the hysteresis (a soft turn: noise at a tip or pit blends, it does not jump).
    turning: f64,
    extreme: f64,
    started: bool,
    /// Where the carry of this half (rise or fall) fades from: the extreme it turned at, when it turned through
    /// the soft turn, or else its value the frame before it turned.
    start: f64,
    /// Whether the finger turned this frame ...
    turned: bool,
    /// ... through the soft turn (near the end of its range, not a forced turn).
    through_soft_turn: bool,
    /// Whether the soft turn began this frame (its running extreme is fixed while it lasts).
    soft_turn_began: bool,
    /// How much of the carried offset is left this frame: of this half's, of the half the soft turn may be
    /// turning into, and of this half's at the running extreme ([`carry_left`]).
    left: [f64; 3],
    /// The calibrated range (lo, hi), where the mapping functions meet, where its coordinates carry the limb
    /// through its turns ([`ControlSettings::carry_turns`], set at construction); `None` without the carry and
    /// for a phase-shifted driver, whose turns blend as they always did.
    carry: Option<(f64, f64)>,
    /// Where a delayed driver's three history lookups (now, ahead, behind) ended last frame.
    hints: [usize; 3],
}

/// Drives one character from one glove with a [`Calibration`].
#[derive(Clone, Debug)]
pub struct Controller {
    compiled: CompiledCalibration,
    drivers: Vec<DriverState>,
    delayed_drivers: Vec<DelayedDriverState>,
    /// Per delayed driver, where it is in its cycle (for the coordinates mapped by phase and the feet).
    phases: Vec<PhaseState>,
    /// The feet held on the ground, and each one's contact weight this frame.
    planter: crate::feet::FootPlanter,
    contact: Vec<f64>,
    /// Whether the feet are planted ([`ControlSettings::plant_feet`] unless set).
    plant: bool,
    /// Per coordinate, the last value inside its joint limits: what the output holds while the mapping would
    /// cross them.
    held_at_limit: Vec<Option<f64>>,
    /// Per coordinate mapped per bend, the offset carried from the last turn, the last frame's value and the
    /// offset pending within a soft turn ([`ControlSettings::carry_turns`]).
    offsets: Vec<[f64; 3]>,
    /// Where each driver's value falls on the knots its mapping functions share, this frame.
    knots: Vec<compiled::Knot>,
    out: ControlOutput,
    last_time: Option<f64>,
    last_wrist: f64,
}

impl Controller {
    /// A controller at rest, compiling the calibration for itself.
    pub fn new(cal: Calibration) -> Self {
        Controller::from_compiled(CompiledCalibration::new(cal))
    }

    /// A controller at rest on a compiled calibration that it shares with others (one per character, one
    /// compiled copy for all of them).
    pub fn from_compiled(compiled: CompiledCalibration) -> Self {
        let cal = &compiled.0.cal;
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
        let delayed_drivers = cal
            .delayed_drivers
            .iter()
            .map(|ch| {
                // Read as they are where `follow_delayed_drivers` does not read them from the past.
                let read_as_they_are = ch.delay <= 0.0 || ch.delay.is_nan();
                let carry = cal
                    .drivers
                    .get(ch.driver)
                    .filter(|_| cal.settings.carry_turns && read_as_they_are)
                    .map(|dc| (dc.lo, dc.hi));
                DelayedDriverState {
                    x: 0.0,
                    rising: true,
                    turning: 0.0,
                    extreme: 0.0,
                    started: false,
                    start: 0.0,
                    turned: false,
                    through_soft_turn: false,
                    soft_turn_began: false,
                    left: [0.0; 3],
                    carry,
                    hints: [usize::MAX; 3],
                }
            })
            .collect();
        let rest = &compiled.0.rest;
        let mut pose = Pose {
            translations: Vec::new(),
            rotations: Vec::new(),
        };
        cal.basis.pose(rest, &mut pose);
        let out = ControlOutput {
            coordinates: rest.clone(),
            pose,
            speed: 0.0,
            turn_rate: 0.0,
            hop: 0.0,
            cycle: cal.clip_period,
            moving: false,
            rest_blend: 1.0,
        };
        let held_at_limit = vec![None; cal.coordinates.len()];
        let last_wrist = cal.wrist_height;
        let phases = vec![PhaseState::default(); cal.delayed_drivers.len()];
        let legs = compiled.0.feet.len();
        Controller {
            drivers,
            delayed_drivers,
            phases,
            planter: crate::feet::FootPlanter::new(legs, cal.skeleton.len()),
            contact: vec![0.0; legs],
            plant: cal.settings.plant_feet,
            held_at_limit,
            offsets: vec![[0.0; 3]; compiled.0.fast.len()],
            knots: vec![compiled::Knot::Below(0.0); compiled.0.knots.len()],
            out,
            last_time: None,
            last_wrist,
            compiled,
        }
    }

    /// The compiled calibration (clone it to make more controllers that share it).
    pub fn compiled(&self) -> &CompiledCalibration {
        &self.compiled
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.compiled.0.cal
    }

    /// The current phase shift D1 = D0 * C1 / C0 of a delayed driver (an index into
    /// [`Calibration::delayed_drivers`]), seconds.
    pub fn current_delay(&self, delayed_driver: usize) -> f64 {
        let cal = self.calibration();
        let ch = &cal.delayed_drivers[delayed_driver];
        let d = &self.drivers[ch.driver];
        ch.delay * d.cycle / cal.drivers[ch.driver].period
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
            let v = d.history.value_at(t - span * f64::from(k) / 16.0);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (hi - lo).max(0.0)
    }

    /// The latest output.
    pub fn output(&self) -> &ControlOutput {
        &self.out
    }

    /// Feed one sample; returns this frame's output. The phases, in order: the clock, the drivers (value,
    /// history, the online cycle C1), the delayed drivers (value and direction), the rest blend, the mapping
    /// functions with extrapolation and joint limits, the pose, and the locomotion.
    pub fn update(&mut self, sample: &GloveSample) -> &ControlOutput {
        let dt = self.advance_clock(sample);
        let t = sample.time;
        let compiled = &*self.compiled.0;
        let cal = &compiled.cal;
        let moving = observe_drivers(&mut self.drivers, cal, sample, self.last_wrist, t);
        follow_delayed_drivers(&mut self.delayed_drivers, &self.drivers, cal, t);
        let plant = self.plant && !compiled.feet.is_empty();
        track_phases(
            &mut self.phases,
            &self.delayed_drivers,
            &self.drivers,
            compiled,
            (t, plant),
        );
        let blend = settle_rest(&mut self.out.rest_blend, moving, dt, &cal.settings);
        map_coordinates(
            compiled,
            &self.delayed_drivers,
            &mut self.held_at_limit,
            (
                &mut self.out.coordinates,
                &mut self.offsets,
                &mut self.knots,
            ),
            blend,
        );
        map_by_phase(
            compiled,
            &self.phases,
            &mut self.held_at_limit,
            &mut self.out.coordinates,
            blend,
        );
        write_pose(compiled, &mut self.out);
        locomote(
            cal,
            &self.drivers,
            sample,
            self.last_wrist,
            Motion { moving, blend },
            &mut self.out,
        );
        if plant {
            self.plant_feet(dt);
        }
        &self.out
    }

    /// Phase 7, the feet: each leg's contact weight from its clip time (none at rest), and the feet held on
    /// their spot of the ground while the body travels and turns on.
    fn plant_feet(&mut self, dt: f64) {
        let compiled = &*self.compiled.0;
        let cal = &compiled.cal;
        let live = 1.0 - self.out.rest_blend;
        for (w, f) in self.contact.iter_mut().zip(&compiled.feet) {
            let t = self.phases[f.delayed_driver].clip_time;
            *w = crate::feet::eased(crate::feet::cycle_at(&f.contact, t, cal.clip_period)) * live;
        }
        let travel = self.out.speed * dt;
        let turn = compiled.turn_sign * self.out.turn_rate.to_radians() * dt;
        let root = self
            .out
            .pose
            .translations
            .first()
            .copied()
            .unwrap_or_default();
        self.planter.plant(
            &cal.skeleton,
            &compiled.feet,
            &mut self.out.pose,
            &self.contact,
            (travel, turn, DVec3::from(root)),
        );
    }

    /// Plant the feet or not, whatever the calibration's settings say (a leg's clock starts on its next
    /// frame; a foot let go is the mapping's again at once).
    pub fn set_foot_planting(&mut self, on: bool) {
        if self.plant && !on {
            let joints = self.calibration().skeleton.len();
            self.planter = crate::feet::FootPlanter::new(self.contact.len(), joints);
            self.contact.iter_mut().for_each(|w| *w = 0.0);
        }
        self.plant = on;
    }

    /// Whether the feet are planted, and how many of the calibration's feet can be.
    pub fn foot_planting(&self) -> (bool, usize) {
        (self.plant, self.contact.len())
    }

    /// Each planted foot's contact weight this frame (0 in the air .. 1 held), in the order of the
    /// calibration's feet that are planted.
    pub fn foot_contacts(&self) -> &[f64] {
        &self.contact
    }

    /// The time step since the last sample (0 for the first, or when time does not advance), and the wrist
    /// height kept for samples without a tracked wrist.
    #[inline]
    fn advance_clock(&mut self, sample: &GloveSample) -> f64 {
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
        dt
    }
}

/// Whether the fingers move, and how far the pose has settled into rest.
#[derive(Clone, Copy)]
struct Motion {
    moving: bool,
    blend: f64,
}

impl DriverState {
    /// Take the driver's value at `t`: history, and the online cycle C1 from crossings of the calibration
    /// mid-value. Returns whether the driver still cycles.
    #[inline]
    fn observe(&mut self, x: f64, t: f64, cal: &CalibratedDriver, stop_after_cycles: f64) -> bool {
        self.value = x;
        self.history.push(t, x);
        let mid = 0.5 * (cal.lo + cal.hi);
        let h = 0.1 * (cal.hi - cal.lo);
        let clamp = |c: f64| c.clamp(0.25 * cal.period, 4.0 * cal.period);
        match self.above {
            None => self.above = Some(x > mid),
            Some(false) if x > mid + h => {
                if let Some(prev) = self.last_up {
                    self.cycle = clamp(t - prev);
                    self.measured = self.cycle;
                }
                self.last_up = Some(t);
                self.above = Some(true);
                self.last_crossing = t;
            }
            Some(true) if x < mid - h => {
                if let Some(prev) = self.last_down {
                    self.cycle = clamp(t - prev);
                    self.measured = self.cycle;
                }
                self.last_down = Some(t);
                self.above = Some(false);
                self.last_crossing = t;
            }
            _ => {}
        }
        // A cycle still running longer than the current estimate means the fingers are slowing.
        let since = t - self.last_crossing;
        if since.is_finite() && 2.0 * since > self.cycle {
            self.cycle = clamp(2.0 * since);
        }
        since < stop_after_cycles * cal.period.max(self.measured)
    }
}

/// Phase 1, drivers: each driver's value from the sample. Returns whether any driver still cycles.
#[inline]
fn observe_drivers(
    drivers: &mut [DriverState],
    cal: &Calibration,
    sample: &GloveSample,
    last_wrist: f64,
    t: f64,
) -> bool {
    let mut moving = false;
    for (state, dc) in drivers.iter_mut().zip(&cal.drivers) {
        let x = dc.signal.value(sample, last_wrist);
        if state.observe(x, t, dc, cal.settings.stop_after_cycles) {
            moving = true;
        }
    }
    moving
}

impl DelayedDriverState {
    /// A delayed driver reads its driver from D1 = D0 * C1 / C0 ago, and can see its own near future in the
    /// history: the direction comes from a centred difference instead of waiting for the hysteresis.
    #[inline]
    fn follow_delayed(&mut self, d: &DriverState, delay: f64, period: f64, h: f64, t: f64) {
        let d1 = delay * d.cycle / period;
        let x = d.history.value_at_hinted(t - d1, &mut self.hints[0]);
        let look = d1.min(0.08 * d.cycle);
        let ahead = d.history.value_at_hinted(t - d1 + look, &mut self.hints[1]);
        let behind = d.history.value_at_hinted(t - d1 - look, &mut self.hints[2]);
        // A soft turn: where the centred difference is small (at a tip or pit, or in noise) the two phases'
        // mappings are blended, half and half at a flat point, rather than switched.
        let diff = ahead - behind;
        self.started = true;
        self.rising = diff >= 0.0;
        self.turning = if h > 0.0 {
            0.5 * (1.0 - diff.abs() / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.x = x;
        self.extreme = x;
    }

    /// A turn registered (the direction already flipped, `extreme` and `x` still the last frame's): where the
    /// carry of the new half fades from.
    #[inline]
    fn turn_carried(&mut self) {
        self.through_soft_turn = self.turning > 0.0;
        self.start = if self.through_soft_turn {
            self.extreme
        } else {
            self.x
        };
        self.turned = true;
    }

    /// An undelayed driver follows its driver's value, turning with hysteresis `h` at tips and pits.
    #[inline]
    fn follow(&mut self, x: f64, dc: &CalibratedDriver, h: f64) {
        let turn_above = dc.lo + (1.0 - TURN_BAND) * (dc.hi - dc.lo);
        let turn_below = dc.lo + TURN_BAND * (dc.hi - dc.lo);
        self.turned = false;
        if !self.started {
            *self = DelayedDriverState {
                x,
                rising: true,
                turning: 0.0,
                extreme: x,
                started: true,
                start: dc.lo,
                turned: false,
                through_soft_turn: false,
                soft_turn_began: false,
                left: [0.0; 3],
                carry: self.carry,
                hints: self.hints,
            };
        } else if self.rising {
            // A finger is monotonic between its tip and its pit (the paper's assumption): it turns down only
            // from the upper part of its range, so noise in mid-swing is not a turn.
            if x > self.extreme {
                self.extreme = x;
            } else if x < self.extreme - h && self.extreme > turn_above
                || x < self.extreme - FORCED_TURN * h
            {
                self.rising = false;
                self.turn_carried();
                self.extreme = x;
            }
        } else if x < self.extreme {
            self.extreme = x;
        } else if x > self.extreme + h && self.extreme < turn_below
            || x > self.extreme + FORCED_TURN * h
        {
            self.rising = true;
            self.turn_carried();
            self.extreme = x;
        }
        let may_turn = if self.rising {
            self.extreme > turn_above
        } else {
            self.extreme < turn_below
        };
        let was_turning = self.turning > 0.0;
        self.turning = if may_turn && h > 0.0 {
            ((self.extreme - x).abs() / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.soft_turn_began = self.turning > 0.0 && !was_turning;
        self.x = x;
        if let Some(range) = self.carry {
            self.left = [
                carry_left(self.start, x, self.rising, range),
                carry_left(self.extreme, x, !self.rising, range),
                carry_left(self.start, self.extreme, self.rising, range),
            ];
        }
    }
}

/// Phase 2, delayed drivers: each one's (possibly delayed) driver value and direction with hysteresis.
#[inline]
fn follow_delayed_drivers(
    delayed_drivers: &mut [DelayedDriverState],
    drivers: &[DriverState],
    cal: &Calibration,
    t: f64,
) {
    for (state, ch) in delayed_drivers.iter_mut().zip(&cal.delayed_drivers) {
        let d = &drivers[ch.driver];
        let dc = &cal.drivers[ch.driver];
        let h = cal.settings.hysteresis * (dc.hi - dc.lo);
        if ch.delay > 0.0 {
            state.follow_delayed(d, ch.delay, dc.period, h, t);
        } else {
            state.follow(d.value, dc, h);
        }
    }
}

/// Phase 2b, the phase mapping's clock: each delayed driver that a coordinate mapped by phase reads, where it
/// is in its cycle and the clip time that stands for.
#[inline]
fn track_phases(
    phases: &mut [PhaseState],
    delayed_drivers: &[DelayedDriverState],
    drivers: &[DriverState],
    compiled: &CalibrationTables,
    (t, feet): (f64, bool),
) {
    for (ch, cycle) in compiled.cycles.iter().enumerate() {
        if let Some(c) = cycle
            && (feet || compiled.for_phase[ch])
        {
            let d = &drivers[compiled.cal.delayed_drivers[ch].driver];
            phases[ch].track(delayed_drivers[ch].x, t, d.cycle, c);
        }
    }
}

/// Phase 3, rest: settle into the rest pose when the fingers stop (and out of it when they start). Returns
/// the blend, 0 live .. 1 at rest.
#[inline]
fn settle_rest(rest_blend: &mut f64, moving: bool, dt: f64, settings: &ControlSettings) -> f64 {
    let target = if moving { 0.0 } else { 1.0 };
    let k = if settings.rest_time_constant > 0.0 {
        1.0 - (-dt / settings.rest_time_constant).exp()
    } else {
        1.0
    };
    *rest_blend += (target - *rest_blend) * k;
    // Snap onto the target once there: an exponential approach to 0 otherwise ends stuck on a subnormal
    // number after a few minutes of play, and every product with a subnormal costs a hundred cycles.
    if (target - *rest_blend).abs() < 1e-9 {
        *rest_blend = target;
    }
    *rest_blend
}

/// Phase 4, mapping: each driven coordinate from its delayed driver through the phase's mapping function, with
/// extrapolation and joint limits, blended towards rest (exceptional coordinates stay at rest).
#[inline]
fn map_coordinates(
    compiled: &CalibrationTables,
    delayed_drivers: &[DelayedDriverState],
    held_at_limit: &mut [Option<f64>],
    (coordinates, offsets, knots): (&mut [f64], &mut [[f64; 3]], &mut [compiled::Knot]),
    blend: f64,
) {
    // Each set of knots placed once at its delayed driver's value, for every function on it.
    for (k, shared) in knots.iter_mut().zip(&compiled.knots) {
        *k = shared.spline.knot(delayed_drivers[shared.delayed_driver].x);
    }
    for (f, o) in compiled.fast.iter().zip(offsets.iter_mut()) {
        let i = f.index;
        let c = &delayed_drivers[f.delayed_driver];
        let [inc, dec] = f.knots.map(|k| &knots[k]);
        let ((now, at), (other, other_at)) = if c.rising {
            ((&f.inc, inc), (&f.dec, dec))
        } else {
            ((&f.dec, dec), (&f.inc, inc))
        };
        let a = &compiled.arena;
        let y = if c.carry.is_some() {
            carried(c, [(now, at), (other, other_at)], a, o)
        } else {
            let mut y = now.eval_at(at, a);
            if c.turning > 0.0 {
                y += (other.eval_at(other_at, a) - y) * c.turning;
            }
            y
        };
        coordinates[i] = limited(y, f.limits, &mut held_at_limit[i], compiled.rest[i], blend);
    }
}

/// How much of a half's carried offset is left at finger value `x`, the half started at `start` (rising or
/// not) in the calibrated range `(lo, hi)`: 1 where it started, fading linearly to 0 at the end the half
/// goes to, where the two mapping functions meet.
#[inline]
fn carry_left(start: f64, x: f64, rising: bool, (lo, hi): (f64, f64)) -> f64 {
    let (to_go, whole) = if rising {
        (hi - x, hi - start)
    } else {
        (x - lo, start - lo)
    };
    if whole > 0.0 {
        (to_go / whole).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// A coordinate of a driver that carries its turns ([`ControlSettings::carry_turns`]): the mapping of this
/// half plus an offset carried from where the finger turned, fading as the finger goes on to the end it is
/// heading for. Within the soft turn, the half it may be turning into is blended in, carried from the running
/// extreme by what the limb was there less that half's mapping (`pending`); when the turn registers, that is
/// the new half's offset, so that the limb goes on along the blend's end. A turn without the soft turn (forced,
/// in mid-range) carries what the limb was the frame before, less the new half's mapping there. `[o, last,
/// pending]`: the carried offset, the last frame's value and the pending offset, all kept between frames.
#[inline]
fn carried(
    c: &DelayedDriverState,
    [(now, at), (other, other_at)]: [(&compiled::FastSpline, &compiled::Knot); 2],
    a: &[f64],
    [o, last, pending]: &mut [f64; 3],
) -> f64 {
    let [left_now, left_turned, left_at_extreme] = c.left;
    if c.turned {
        *o = if c.through_soft_turn {
            *pending
        } else {
            *last - now.eval(c.start, a)
        };
    }
    let mut y = now.eval_at(at, a) + *o * left_now;
    if c.turning > 0.0 {
        // Fixed while the soft turn lasts, as the extreme and the carried offset are.
        if c.soft_turn_began {
            let e = c.extreme;
            *pending = now.eval(e, a) + *o * left_at_extreme - other.eval(e, a);
        }
        let turned = other.eval_at(other_at, a) + *pending * left_turned;
        y += (turned - y) * c.turning;
    }
    *last = y;
    y
}

/// A mapped value within the joint limits (held at the last value inside while the mapping would cross them),
/// blended towards rest.
#[inline]
fn limited(y: f64, limits: (f64, f64), held: &mut Option<f64>, rest: f64, blend: f64) -> f64 {
    let live = if y < limits.0 || y > limits.1 {
        held.unwrap_or_else(|| y.clamp(limits.0, limits.1))
    } else {
        *held = Some(y);
        y
    };
    live + (rest - live) * blend
}

/// Phase 4b, the phase mapping: each coordinate mapped by phase is the clip's curve at its delayed driver's
/// clip time, scaled about the clip's mean (the rest value) by the swing, with the joint limits, blended
/// towards rest.
#[inline]
fn map_by_phase(
    compiled: &CalibrationTables,
    phases: &[PhaseState],
    held_at_limit: &mut [Option<f64>],
    coordinates: &mut [f64],
    blend: f64,
) {
    for group in &compiled.by_phase {
        let p = &phases[group.delayed_driver];
        let (a, b, w) = group.rows(p.clip_time, &compiled.arena);
        let n = group.bounded;
        // Those that never reach their limits: no limit to test, nothing to hold.
        for ((t, a), b) in group.targets[..n].iter().zip(a).zip(b) {
            let y = t.rest + (a + (b - a) * w - t.rest) * p.amplitude;
            coordinates[t.index] = y + (t.rest - y) * blend;
        }
        for ((t, a), b) in group.targets[n..].iter().zip(&a[n..]).zip(&b[n..]) {
            let y = t.rest + (a + (b - a) * w - t.rest) * p.amplitude;
            coordinates[t.index] = limited(y, t.limits, &mut held_at_limit[t.index], t.rest, blend);
        }
    }
}

/// Phase 5, the pose: the moving translations, and the joints that have a driven coordinate (the others keep
/// their rest rotation from construction).
#[inline]
fn write_pose(compiled: &CalibrationTables, out: &mut ControlOutput) {
    for &(k, joint, axis) in &compiled.translations {
        out.pose.translations[joint][axis] = out.coordinates[k];
    }
    for (joint, [a, b, c]) in &compiled.driven_joints {
        let d = &out.coordinates;
        let r = exp_rotation(d[*a], d[*b], d[*c]);
        out.pose.rotations[*joint] = compiled.cal.basis.mean_rotations[*joint].mul_quat(r);
    }
}

/// Phase 6, locomotion: forward speed from the finger cycle, turn rate from the wrist's yaw, a hop from its
/// rise; for a glove without a tracked wrist, the turn from its joystick and the hop from its hop buttons.
#[inline]
fn locomote(
    cal: &Calibration,
    drivers: &[DriverState],
    sample: &GloveSample,
    last_wrist: f64,
    motion: Motion,
    out: &mut ControlOutput,
) {
    let settings = &cal.settings;
    let cycle = cal
        .drivers
        .iter()
        .zip(drivers)
        .find(|(c, _)| !matches!(c.signal, DriverSignal::Difference(..)))
        .map_or(cal.clip_period, |(_, d)| d.cycle);
    out.cycle = cycle;
    out.moving = motion.moving;
    let base = if cycle > 0.0 {
        cal.stride_length / cycle
    } else {
        0.0
    };
    out.speed = base * (1.0 - motion.blend);
    let off = match sample.wrist.and_then(|w| w.orientation) {
        Some(o) => wrap_degrees(f64::from(o.yaw) - cal.wrist_yaw),
        // A glove without a tracked wrist steers with its joystick: full deflection to the right stands for
        // the wrist turned that far to the right (negative yaw).
        None => -f64::from(sample.joystick_x()) * settings.joystick_yaw,
    };
    let dz = settings.yaw_deadzone;
    out.turn_rate = if off.abs() <= dz {
        0.0
    } else {
        settings.turn_gain * (off - dz * off.signum())
    };
    let rise = last_wrist - cal.wrist_height;
    out.hop = if rise > settings.hop_threshold {
        rise
    } else if sample.wrist.is_none() && sample.buttons.0 & settings.hop_buttons != 0 {
        // ... and hops with a button.
        settings.button_hop_rise
    } else {
        0.0
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_exponential_matches_the_exact_one() {
        let mut rng = glove_data::SplitMix64::new(4);
        for i in 0..20_000 {
            let v = [rng.normal(), rng.normal(), rng.normal()].map(|c| c * 1.2);
            // Up to pi, where the series holds, and beyond (the exact path).
            let v = if i % 2 == 0 {
                v
            } else {
                let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-300);
                // Half of them up to one radian (the short series), half up to pi.
                let top = if i % 4 == 1 {
                    1.0
                } else {
                    std::f64::consts::PI
                };
                let t = top * f64::from(i % 1000) / 999.0;
                v.map(|c| c / n * t)
            };
            let fast = exp_rotation(v[0], v[1], v[2]);
            let exact = DQuat::from_scaled_axis(DVec3::new(v[0], v[1], v[2]));
            let err = (fast - exact).length();
            assert!(err < 1e-12, "{v:?}: {err:e}");
            assert!((fast.dot(fast) - 1.0).abs() < 1e-12);
        }
    }
}
