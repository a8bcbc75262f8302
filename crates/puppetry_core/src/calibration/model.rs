//! The calibration as the controller reads it: the drivers, the delayed drivers, each generalized coordinate's
//! category and mapping functions, the limb matching, the control settings and the quality. Nothing here
//! fits anything; the fit stages fill these types in and the file module reads and writes them.

use crate::analysis::HeadingFrame;
use crate::coordinates::{Coordinate, CoordinateBasis};
use crate::rotation::RotationExt;
use crate::skeleton::Skeleton;
use crate::spline::CubicBSpline;
use glam::DVec3;
use glove_data::{Finger, GloveSample};
use serde::{Deserialize, Serialize};

/// Version of the calibration file format.
pub const CALIBRATION_VERSION: u32 = 1;

/// The signal that drives a group of joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DriverSignal {
    /// One finger's normalized bend.
    Finger(Finger),
    /// The difference of two fingers' bends (first minus second): drives joints shared by both limbs.
    Difference(Finger, Finger),
    /// The wrist's height, metres (the hop mimic).
    WristHeight,
}

impl DriverSignal {
    /// The signal's value in a sample; the wrist height falls back to `last` when the wrist is not tracked.
    pub fn value(&self, s: &GloveSample, last: f64) -> f64 {
        match self {
            DriverSignal::Finger(f) => f64::from(s.bend(*f)),
            DriverSignal::Difference(a, b) => f64::from(s.bend(*a)) - f64::from(s.bend(*b)),
            DriverSignal::WristHeight => s.wrist.map_or(last, |w| f64::from(w.position[1])),
        }
    }

    /// A readable name.
    pub fn describe(&self) -> String {
        match self {
            DriverSignal::Finger(f) => format!("{f} finger"),
            DriverSignal::Difference(a, b) => format!("{a} - {b} difference"),
            DriverSignal::WristHeight => "wrist height".into(),
        }
    }
}

/// A driver as calibrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibratedDriver {
    /// The signal.
    pub signal: DriverSignal,
    /// Mean value at the pits (the mapping domain's start).
    pub lo: f64,
    /// Mean value at the tips (the domain's end).
    pub hi: f64,
    /// Period during calibration, C0, seconds.
    pub period: f64,
    /// The driver's cycle as the phase mapping reads it ([`Mapping::Phase`]); `None` in files written before
    /// it, whose coordinates all map per bend.
    #[serde(default)]
    pub cycle: Option<DriverCycle>,
}

/// Samples of a [`DriverCycle`]'s finger shape over each half cycle (its first at the half's start, its last
/// at the half's end).
pub const SHAPE_SAMPLES: usize = 17;

/// Samples of a coordinate's [`CoordinateMapping::cycle`] over one clip period.
pub const CYCLE_SAMPLES: usize = 96;

/// A table of [`CYCLE_SAMPLES`] values over one clip period at `at` samples from its start (0..CYCLE_SAMPLES;
/// clamped), linearly interpolated, the last sample running on into the first.
#[inline]
pub(crate) fn sample_cycle(values: &[f64], at: f64) -> f64 {
    let f = at.clamp(0.0, CYCLE_SAMPLES as f64);
    let i = (f as usize).min(CYCLE_SAMPLES - 1);
    let g = f - i as f64;
    let next = if i + 1 == CYCLE_SAMPLES { 0 } else { i + 1 };
    values[i] + (values[next] - values[i]) * g
}

/// A driver's cycle, for the phase mapping: where in the clip its pits and tips fall, and how the finger
/// moves between them (its bend against the time since the half cycle began), so that the controller can read
/// the clip phase from the bend where the bend moves and from the cadence where it is flat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriverCycle {
    /// Clip time the driver's pits are matched to, seconds, within one clip period.
    pub pit: f64,
    /// Clip time its tips are matched to, seconds, within one clip period.
    pub tip: f64,
    /// Share of the finger's cycle it spends rising (pit to tip), 0..1.
    pub rising_share: f64,
    /// Normalized bend (0 at `lo`, 1 at `hi`) at [`SHAPE_SAMPLES`] evenly spaced times of the rising half,
    /// from its pit to its tip: not decreasing.
    pub rising: Vec<f64>,
    /// The same over the falling half, from its tip to its pit: not increasing.
    pub falling: Vec<f64>,
    /// The swing the controller's clock saw on the calibration recording (the median of its tracked swing),
    /// in the driver's units; 0 in files written before it was measured (the calibrated range is used).
    #[serde(default)]
    pub swing: f64,
    /// How far that swing strayed while the player mimicked the clip at its one size (the 95th percentile of
    /// its relative distance from the median); 0 in older files. A swing within this of the calibrated one is
    /// the player's natural variation and makes the clip's own step; beyond it the step grows (or shrinks) by
    /// the excess.
    #[serde(default)]
    pub swing_spread: f64,
    /// How well the player's last cycle foretells the next on the calibration recording: the RMS of the relative
    /// change from one cycle's duration to the next (cycles timed at the finger's crossings of its middle). The
    /// phase clock trusts the cadence more for a player who keeps time, the bend more for one whose steps come
    /// early and late: it starts from this and follows the player's timing as they play. 0 in older files
    /// (the clock's fixed weighing, not followed).
    #[serde(default)]
    pub timing_spread: f64,
}

/// How a driven coordinate follows its delayed driver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mapping {
    /// The paper's: a function of the finger's bend in each phase (`inc` while it rises, `dec` while it falls).
    #[default]
    PerBend,
    /// Beyond the paper: the clip's own curve ([`CoordinateMapping::cycle`]) at the clip phase the controller
    /// estimates from the bend and the cadence, scaled about the clip's mean by how far this swing reaches
    /// against the calibrated one.
    Phase,
}

/// A driver, possibly delayed: joints whose chain lags its finger in the clip (a trotting dog's diagonal legs)
/// read the finger value from `delay * C1 / C0` seconds ago.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DelayedDriver {
    /// Index into [`Calibration::drivers`].
    pub driver: usize,
    /// Phase shift D0 during calibration, seconds (0 for none).
    pub delay: f64,
}

/// How a generalized coordinate follows the fingers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Category {
    /// Same period as the finger.
    Full,
    /// Half the finger's period (a whole cycle within each finger phase).
    Half,
    /// Not of the finger's period (another period, or none): the paper holds it at its rest value; beyond the
    /// paper it may follow the clip's curve over one period by phase ([`CoordinateMapping::follows_mean_cycle`]),
    /// where that was measured closer to the clip on cycles the fit never saw.
    Exceptional,
}

/// One generalized coordinate as calibrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoordinateMapping {
    /// Which coordinate.
    pub kind: Coordinate,
    /// Its category.
    pub category: Category,
    /// Its period in the clip, seconds.
    pub period: Option<f64>,
    /// Index into [`Calibration::delayed_drivers`], for driven coordinates (`channel` in older files; still
    /// read).
    #[serde(alias = "channel")]
    pub delayed_driver: Option<usize>,
    /// Rest value (the clip's mean).
    pub rest: f64,
    /// Mapping while the driver increases.
    pub inc: Option<CubicBSpline>,
    /// Mapping while the driver decreases.
    pub dec: Option<CubicBSpline>,
    /// The clip's range of this coordinate.
    pub clip_range: (f64, f64),
    /// Joint limits: the output holds when the mapping would cross them.
    pub limits: (f64, f64),
    /// A subset of the calibration samples `(x, y)` of the increasing phase, for plots.
    #[serde(default)]
    pub samples_inc: Vec<(f64, f64)>,
    /// A subset of the calibration samples of the decreasing phase, for plots.
    #[serde(default)]
    pub samples_dec: Vec<(f64, f64)>,
    /// Which mapping the controller uses, chosen by the error on cycles the fit never saw (per bend in files
    /// written before the choice).
    #[serde(default)]
    pub mapping: Mapping,
    /// The clip's curve of this coordinate over one clip period, [`CYCLE_SAMPLES`] values from clip time 0
    /// (the mean over the reference loop's cycles), for [`Mapping::Phase`] (a driven coordinate) or to follow
    /// its mean cycle (an exceptional one); empty when not fitted or when it barely moves.
    #[serde(default)]
    pub cycle: Vec<f64>,
    /// The choice's evidence: RMS error on the held-out cycles per bend (for an exceptional coordinate: held
    /// at rest) and by phase, degrees (or clip units for a translation); `None` when no choice was measured.
    #[serde(default)]
    pub held_out: Option<(f64, f64)>,
}

impl CoordinateMapping {
    /// Whether the controller moves this coordinate: of the finger's period or half of it, or exceptional and
    /// following the clip's mean cycle by phase. Otherwise it is held at rest.
    pub fn is_driven(&self) -> bool {
        self.category != Category::Exceptional || self.follows_mean_cycle()
    }

    /// An exceptional coordinate (not of the finger's period) that follows the clip's curve over one period
    /// (the mean over the loop's cycles) at the clip phase of its joint's delayed driver, instead of resting:
    /// the part of its motion that does repeat each cycle (a hip's twist whose strides differ).
    pub fn follows_mean_cycle(&self) -> bool {
        self.category == Category::Exceptional
            && self.mapping == Mapping::Phase
            && !self.cycle.is_empty()
            && self.delayed_driver.is_some()
    }
}

/// Which finger drives an end effector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectorMatch {
    /// The end effector's joint.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// Index into [`Calibration::drivers`].
    pub driver: usize,
    /// Mean cosine between its velocity and the finger's (1: same direction).
    pub score: f64,
    /// Its phase shift behind the finger's primary limb, seconds.
    pub delay: f64,
}

/// Settings of the control stage, stored with the calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlSettings {
    /// Extrapolation beyond the calibrated finger range, as a fraction of the range (the paper's best: 0.15).
    pub extrapolation: f64,
    /// Direction hysteresis, as a fraction of the driver's range.
    pub hysteresis: f64,
    /// The fingers count as stopped after this many calibration periods without a cycle.
    pub stop_after_cycles: f64,
    /// Time constant of settling into (and out of) the rest pose, seconds.
    pub rest_time_constant: f64,
    /// Turn rate per degree of wrist yaw away from the calibration's mean yaw, degrees per second.
    pub turn_gain: f64,
    /// Wrist yaw dead zone, degrees.
    pub yaw_deadzone: f64,
    /// Wrist rise above its calibration height that starts a hop, metres.
    pub hop_threshold: f64,
    /// For a glove without a tracked wrist (LucidGloves and other joystick gloves): the wrist yaw that the
    /// joystick's full deflection stands for, degrees (so the turn gain and dead zone apply unchanged).
    #[serde(default = "default_joystick_yaw")]
    pub joystick_yaw: f64,
    /// For a glove without a tracked wrist: the buttons (a `Buttons` bit mask) that hop while held. The
    /// joystick's click by default (`Buttons::C` on a serial glove); 0 turns button hops off.
    #[serde(default = "default_hop_buttons")]
    pub hop_buttons: u8,
    /// The wrist rise a hop button stands for, metres (above the hop threshold).
    #[serde(default = "default_button_hop_rise")]
    pub button_hop_rise: f64,
    /// Hold each foot where it landed while the clip's foot is on the ground ([`crate::feet`]). Off by
    /// default: on the shared clips it costs more leg fidelity than the slide it takes out (docs/fidelity.md).
    #[serde(default = "default_plant_feet")]
    pub plant_feet: bool,
    /// A finger that turns short of (or past) the end of its calibrated range carries the limb from where it
    /// was at the turn: the difference between the two mapping functions there is kept as an offset that
    /// fades as the finger goes on to its other end, instead of being taken up within the soft turn (the
    /// [`Self::hysteresis`]). For fingers read as they are (no phase shift). Off in files written before it
    /// (2026-12-22), which keep their output; the calibration turns it on where that measures closer on cycles
    /// each fit never saw ([`crate::calibration::CalibrationOptions::choose_carry`]).
    #[serde(default)]
    pub carry_turns: bool,
}

fn default_plant_feet() -> bool {
    false
}

fn default_joystick_yaw() -> f64 {
    45.0
}

fn default_hop_buttons() -> u8 {
    glove_data::Buttons::C
}

fn default_button_hop_rise() -> f64 {
    0.08
}

impl Default for ControlSettings {
    fn default() -> Self {
        ControlSettings {
            extrapolation: 0.15,
            hysteresis: 0.1,
            stop_after_cycles: 1.5,
            rest_time_constant: 0.25,
            turn_gain: 2.0,
            yaw_deadzone: 5.0,
            hop_threshold: 0.04,
            joystick_yaw: default_joystick_yaw(),
            hop_buttons: default_hop_buttons(),
            button_hop_rise: default_button_hop_rise(),
            plant_feet: default_plant_feet(),
            carry_turns: false,
        }
    }
}

/// How well the mapping reproduces the clip on the calibration recording: each half cycle of a finger against
/// the clip at the time within the warp's timing spread that fits it best (files written before 2026-12-22
/// measured at the warp's own time, which reads higher where a limb moves fast).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// RMS joint-angle error over the driven rotation coordinates, degrees.
    pub rms_degrees: f64,
    /// The worst coordinate and its RMS error, degrees.
    pub worst: Option<(String, f64)>,
    /// Relative error of the controller's root speed against the clip's.
    pub speed_error: f64,
    /// RMS error of each driven rotation coordinate, degrees, worst first (`per_dof` in files before the
    /// glossary's one word for a coordinate; still read).
    #[serde(alias = "per_dof")]
    pub per_coordinate: Vec<(String, f64)>,
    /// Samples compared.
    pub samples: usize,
}

/// Everything the controller needs, for one character and one clip; saved as RON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// File format version.
    pub version: u32,
    /// The clip's name.
    pub clip_name: String,
    /// What part of the clip is the reference (e.g. "2 cycles, 0.40-2.60 s of the take").
    #[serde(default)]
    pub reference: String,
    /// The clip's skeleton.
    pub skeleton: Skeleton,
    /// The generalized coordinates' basis (mean rotations and translations).
    pub basis: CoordinateBasis,
    /// The clip's gait period, seconds.
    pub clip_period: f64,
    /// Whether the clip loops seamlessly.
    pub clip_loops: bool,
    /// Root travel per gait cycle, clip units.
    pub stride_length: f64,
    /// Whether the stride was measured from the clip's root travel (else estimated from the feet).
    pub stride_measured: bool,
    /// The clip's heading frame.
    pub heading: HeadingFrame,
    /// The joint that carries the travel ([`crate::body::Body::travel_joint`]): where root motion goes.
    #[serde(default)]
    pub travel_joint: usize,
    /// The driving signals.
    pub drivers: Vec<CalibratedDriver>,
    /// The delayed drivers: each driver with the phase shift a joint reads it at (`channels` in older files;
    /// still read).
    #[serde(alias = "channels")]
    pub delayed_drivers: Vec<DelayedDriver>,
    /// Every generalized coordinate as calibrated, in the basis's order (`dofs` in older files; still read).
    #[serde(alias = "dofs")]
    pub coordinates: Vec<CoordinateMapping>,
    /// End effector matching.
    pub effectors: Vec<EffectorMatch>,
    /// The feet the controller holds on the ground during the clip's contacts (none in files written before).
    #[serde(default)]
    pub feet: Vec<crate::feet::FootContact>,
    /// The user's lag behind the clip on screen, seconds.
    pub user_lag: f64,
    /// Mean wrist yaw during calibration, degrees (straight ahead).
    pub wrist_yaw: f64,
    /// Mean wrist height during calibration, metres.
    pub wrist_height: f64,
    /// Control-stage settings.
    pub settings: ControlSettings,
    /// How well it reproduces the clip.
    pub quality: Quality,
    /// Things the user should know (e.g. the clip does not loop cleanly).
    pub warnings: Vec<String>,
}

impl Calibration {
    /// Place a pose in the world: the travel joint moved to horizontal `position` (clip units, the joint's
    /// height kept) and turned by `heading` radians about the vertical, through its parents' transforms.
    pub fn place(&self, pose: &mut crate::skeleton::Pose, position: [f64; 2], heading: f64) {
        use glam::DQuat;
        let t = self.travel_joint.min(self.skeleton.len().saturating_sub(1));
        let (mut ppos, mut prot) = (DVec3::ZERO, DQuat::IDENTITY);
        if let Some(p) = self.skeleton.joints.get(t).and_then(|j| j.parent) {
            let (pos, rot) = crate::skeleton::forward_kinematics(&self.skeleton, pose);
            (ppos, prot) = (pos[p], rot[p]);
        }
        let world = ppos + prot.mul_vec3(DVec3::from(pose.translations[t]));
        let turn = DQuat::from_axis_angle(DVec3::new(0.0, 1.0, 0.0), heading);
        let moved = DVec3::new(position[0], world.y, position[1]) - ppos;
        let local = prot.conjugate().mul_vec3(moved);
        pose.translations[t] = [local.x, local.y, local.z];
        pose.rotations[t] = prot
            .conjugate()
            .mul_quat(turn)
            .mul_quat(prot)
            .mul_quat(pose.rotations[t])
            .unit_or_identity();
    }

    /// The travel joint's horizontal world position in a pose (clip units).
    pub fn travel_position(&self, pose: &crate::skeleton::Pose) -> [f64; 2] {
        let t = self.travel_joint.min(self.skeleton.len().saturating_sub(1));
        let (pos, _) = crate::skeleton::forward_kinematics(&self.skeleton, pose);
        [pos[t].x, pos[t].z]
    }

    /// Approximate heap memory held by this calibration, bytes.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let sk: usize = self
            .skeleton
            .joints
            .iter()
            .map(|j| {
                size_of::<crate::skeleton::Joint>()
                    + j.name.capacity()
                    + j.channels.capacity() * size_of::<crate::skeleton::Channel>()
            })
            .sum();
        let basis = self.basis.coordinates.capacity() * size_of::<Coordinate>()
            + self.basis.mean_rotations.capacity() * size_of::<glam::DQuat>()
            + self.basis.mean_translations.capacity() * 24;
        let coordinates: usize = self
            .coordinates
            .iter()
            .map(|d| {
                size_of::<CoordinateMapping>()
                    + [&d.inc, &d.dec]
                        .into_iter()
                        .flatten()
                        .map(|f| f.control.capacity() * 8)
                        .sum::<usize>()
                    + (d.samples_inc.capacity() + d.samples_dec.capacity()) * 16
                    + d.cycle.capacity() * 8
            })
            .sum();
        let cycles: usize = self
            .drivers
            .iter()
            .filter_map(|d| d.cycle.as_ref())
            .map(|c| (c.rising.capacity() + c.falling.capacity()) * 8)
            .sum();
        let eff: usize = self
            .effectors
            .iter()
            .map(|e| size_of::<EffectorMatch>() + e.name.capacity())
            .sum();
        sk + basis
            + coordinates
            + cycles
            + eff
            + self.drivers.capacity() * size_of::<CalibratedDriver>()
            + self.delayed_drivers.capacity() * size_of::<DelayedDriver>()
    }
}
