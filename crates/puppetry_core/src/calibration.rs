//! The calibration stage (the paper's section 4): from a reference clip and a glove recording of the user
//! mimicking it, find the periods, classify every generalized coordinate (full cycle, half cycle,
//! exceptional), match end effectors to fingers by velocity direction, synchronize by tips and pits, measure
//! phase shifts, and fit the increasing and decreasing mapping functions.

use crate::analysis::{ClipAnalysis, ClipError, HeadingFrame, fingertip};
use crate::dofs::{DofBasis, DofKind};
use crate::reference::{PrepareOptions, Reference, prepare_reference};
use crate::rotation::RotationExt;
use crate::signal::{
    Extremum, PeriodSettings, correlation, find_period, sample_circular, sample_linear, std_dev,
    tips_and_pits,
};
use crate::skeleton::{Clip, Skeleton};
use crate::spline::CubicBSpline;
use glam::DVec3;
use glove_data::{Finger, GloveSample, Recording};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Version of the calibration file format.
pub const CALIBRATION_VERSION: u32 = 1;

/// RMS error on the calibration recording itself above which the report warns that the mapping is poor.
pub const POOR_QUALITY_DEGREES: f64 = 8.0;

/// Calibration samples kept per mapping function, for plots.
const PLOT_SAMPLES: usize = 60;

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
    /// Held at its rest value.
    Exceptional,
}

/// One generalized coordinate as calibrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoordinateMapping {
    /// Which coordinate.
    pub kind: DofKind,
    /// Its category.
    pub category: Category,
    /// Its period in the clip, seconds.
    pub period: Option<f64>,
    /// Index into [`Calibration::channels`], for driven coordinates.
    pub channel: Option<usize>,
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
        }
    }
}

/// How well the mapping reproduces the clip on the calibration recording.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// RMS joint-angle error over the driven rotation coordinates, degrees.
    pub rms_degrees: f64,
    /// The worst coordinate and its RMS error, degrees.
    pub worst: Option<(String, f64)>,
    /// Relative error of the controller's root speed against the clip's.
    pub speed_error: f64,
    /// RMS error of each driven rotation coordinate, degrees, worst first.
    pub per_dof: Vec<(String, f64)>,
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
    pub basis: DofBasis,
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
    /// Driver channels (drivers with their phase shifts).
    pub channels: Vec<DelayedDriver>,
    /// Every generalized coordinate.
    pub dofs: Vec<CoordinateMapping>,
    /// End effector matching.
    pub effectors: Vec<EffectorMatch>,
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

/// Why calibration failed, in words for the user.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// The reference clip is unusable.
    #[error(transparent)]
    Clip(#[from] ClipError),
    /// The recording is too short.
    #[error(
        "the recording is only {seconds:.1} s long; mimic the clip for at least {needed:.1} s (a few cycles)"
    )]
    TooShort {
        /// Its length.
        seconds: f64,
        /// What is needed.
        needed: f64,
    },
    /// Nothing moved.
    #[error(
        "the glove barely moved during calibration (largest finger swing {finger_range:.0} of 63, wrist {wrist_mm:.0} mm); \
         mimic the character's walk: move the index and middle fingers back and forth like its legs"
    )]
    FlatSignal {
        /// Largest raw finger range.
        finger_range: f64,
        /// Wrist height range, mm.
        wrist_mm: f64,
    },
    /// Only one finger moved.
    #[error(
        "only the {0} finger moved rhythmically; walk two fingers alternately (index and middle), one per leg, \
         following the character on screen"
    )]
    OneFingerOnly(Finger),
    /// Fingers moved, but with no rhythm.
    #[error(
        "the fingers moved, but with no regular rhythm; follow the character's steps on screen, one finger step per \
         leg step, for several cycles"
    )]
    NoPeriod,
    /// The rhythm does not match the clip.
    #[error(
        "your fingers moved with a period of {finger:.2} s, but the clip's gait cycle is {clip:.2} s; follow the \
         character on screen: one full back-and-forth of each finger per cycle of its legs"
    )]
    PeriodMismatch {
        /// The fingers' period.
        finger: f64,
        /// The clip's.
        clip: f64,
    },
    /// Not enough cycles.
    #[error(
        "the recording holds only {cycles:.1} cycles of mimicry; record at least 2 (5 or more is better)"
    )]
    TooFewCycles {
        /// Cycles found.
        cycles: f64,
    },
    /// A finger matched no limb.
    #[error(
        "the {0} finger's motion matched none of the character's limbs; move the fingers like the legs: extend a finger \
         as its leg swings forward"
    )]
    UnmatchedFinger(Finger),
    /// The best limb a finger matched agrees with it too little.
    #[error(
        "the {finger} finger's motion agrees with its best limb ({limb}) only {score:.2} on average (at least \
         {needed:.2} is needed; 1 is the same direction throughout); extend the finger as that leg swings forward \
         and bend it as the leg pushes back, in time with the character"
    )]
    WeakMatch {
        /// The finger.
        finger: Finger,
        /// Its best limb.
        limb: String,
        /// The mean cosine.
        score: f64,
        /// The threshold.
        needed: f64,
    },
    /// No leg coordinate is driven: the profile would move nothing.
    #[error(
        "no coordinate of the legs ({limbs}) follows the fingers: the clip's leg joints have no period matching \
         the {period:.2} s gait cycle; use a clip of steady, cyclic locomotion (walk, run, trot, hop)"
    )]
    NothingDriven {
        /// The legs looked at.
        limbs: String,
        /// The gait cycle.
        period: f64,
    },
    /// The fitted calibration failed its own check (corrupt values in the recording or the clip).
    #[error(
        "the calibration came out invalid ({0}); the recording or the clip holds corrupt values: record again"
    )]
    Invalid(String),
    /// Synchronization failed.
    #[error(
        "could not line up the finger cycles with the clip's cycles; mimic more steadily and try again"
    )]
    NoSync,
}

/// Calibration options.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// Period detection.
    pub periods: PeriodSettings,
    /// Control settings to store.
    pub control: ControlSettings,
    /// Tolerance on the period ratios for classification and for the finger-vs-clip check.
    pub period_tolerance: f64,
    /// How a clip given to [`calibrate`] is prepared as a reference.
    pub prepare: PrepareOptions,
    /// The lowest mean cosine between a finger's velocity and its primary limb's that counts as a match
    /// ([`MIN_MATCH_SCORE`]).
    pub min_match_score: f64,
    /// A finger moves when its bend swings by at least this (0..1, between the 3rd and 97th percentiles;
    /// default 4 steps of the P5's 63).
    pub min_finger_swing: f64,
    /// The wrist moves (a hop) when its height swings by at least this, metres (default 0.01).
    pub min_wrist_swing: f64,
    /// The user's lag behind the screen is searched over this range, in clip periods (default -0.15 to 0.35:
    /// a little ahead, up to a third of a cycle behind).
    pub lag_search: (f64, f64),
    /// Only limbs moving at least this fraction of the fastest limb's mean speed decide the lag and can be a
    /// finger's primary limb (default 0.3).
    pub limb_speed_fraction: f64,
    /// Standard deviation of the centred smoothing of the finger values the mapping functions are fitted to,
    /// seconds (default 0.025; 0 for none).
    pub fit_smoothing_s: f64,
}

/// The default [`CalibrationOptions::min_match_score`]: a finger whose best limb agrees with it in direction
/// less than this on average (1 is always the same direction, 0 unrelated) followed nothing on screen.
pub const MIN_MATCH_SCORE: f64 = 0.3;

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            periods: PeriodSettings::default(),
            control: ControlSettings::default(),
            period_tolerance: 0.15,
            prepare: PrepareOptions::default(),
            min_match_score: MIN_MATCH_SCORE,
            min_finger_swing: 4.0 / 63.0,
            min_wrist_swing: 0.01,
            lag_search: (-0.15, 0.35),
            limb_speed_fraction: 0.3,
            fit_smoothing_s: 0.025,
        }
    }
}

/// The recording resampled on a uniform grid.
struct Uniform {
    dt: f64,
    times: Vec<f64>,
    bends: [Vec<f64>; 5],
    wrist_y: Vec<f64>,
    yaw: Vec<f64>,
}

fn resample(rec: &Recording) -> Uniform {
    let s = &rec.samples;
    let dt = rec.mean_interval().max(1e-4);
    let n = ((rec.duration() / dt).floor() as usize + 1).max(1);
    let t0 = s.first().map_or(0.0, |x| x.time);
    let mut out = Uniform {
        dt,
        times: Vec::with_capacity(n),
        bends: Default::default(),
        wrist_y: Vec::with_capacity(n),
        yaw: Vec::with_capacity(n),
    };
    let mut j = 0;
    let (mut wy, mut yaw) = (0.0, 0.0);
    for i in 0..n {
        let t = t0 + i as f64 * dt;
        while j + 1 < s.len() && s[j + 1].time <= t {
            j += 1;
        }
        let a = &s[j];
        let b = &s[(j + 1).min(s.len() - 1)];
        let u = if b.time > a.time {
            ((t - a.time) / (b.time - a.time)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for f in 0..5 {
            out.bends[f]
                .push(f64::from(a.bends[f]) + (f64::from(b.bends[f]) - f64::from(a.bends[f])) * u);
        }
        if let (Some(wa), Some(wb)) = (a.wrist, b.wrist) {
            wy = f64::from(wa.position[1]) + f64::from(wb.position[1] - wa.position[1]) * u;
            if let (Some(oa), Some(ob)) = (wa.orientation, wb.orientation) {
                yaw = f64::from(oa.yaw) + f64::from(ob.yaw - oa.yaw) * u;
            }
        }
        out.wrist_y.push(wy);
        out.yaw.push(yaw);
        out.times.push(t);
    }
    out
}

/// A tip or pit of the recording matched to one of the clip's.
#[derive(Clone, Copy, Debug)]
struct WarpEvent {
    /// Recording time, seconds.
    time: f64,
    /// Unwrapped clip time it is matched to, seconds.
    clip_time: f64,
    /// Whether the segment from this event to the next advances the clip by a plausible half cycle.
    valid: bool,
    /// Whether the finger rises over that segment (the event is a pit).
    rising: bool,
}

/// A piecewise-linear map from recording time to unwrapped clip time, between matched tips and pits.
#[derive(Clone, Debug)]
pub(crate) struct Warp {
    events: Vec<WarpEvent>,
}

impl Warp {
    fn segment(&self, t: f64) -> Option<usize> {
        if self.events.len() < 2
            || t < self.events[0].time
            || t > self.events[self.events.len() - 1].time
        {
            return None;
        }
        let k = self
            .events
            .partition_point(|e| e.time <= t)
            .saturating_sub(1)
            .min(self.events.len() - 2);
        Some(k)
    }

    /// Unwrapped clip time at recording time `t`, and whether the finger is rising there.
    pub(crate) fn clip_time_at(&self, t: f64) -> Option<(f64, bool)> {
        let k = self.segment(t)?;
        let (a, b) = (self.events[k], self.events[k + 1]);
        if !a.valid {
            return None;
        }
        let u = (t - a.time) / (b.time - a.time).max(1e-9);
        Some((a.clip_time + (b.clip_time - a.clip_time) * u, a.rising))
    }

    /// Recording time at unwrapped clip time `c`.
    fn inverse(&self, c: f64) -> Option<f64> {
        if self.events.len() < 2 {
            return None;
        }
        let k = self
            .events
            .partition_point(|e| e.clip_time <= c)
            .checked_sub(1)?;
        if k >= self.events.len() - 1 {
            return None;
        }
        let (a, b) = (self.events[k], self.events[k + 1]);
        if !a.valid {
            return None;
        }
        let u = (c - a.clip_time) / (b.clip_time - a.clip_time).max(1e-9);
        Some(a.time + (b.time - a.time) * u)
    }
}

/// The clip-side reference of each driver, and the clip's tips and pits of it.
fn clip_reference(
    analysis: &ClipAnalysis,
    primary: &[Option<usize>],
    signal: &DriverSignal,
    fingers: &[Finger],
) -> Vec<f64> {
    let fwd = |e: usize| -> Vec<f64> {
        analysis.effectors[e]
            .relative
            .iter()
            .map(|p| -p.z)
            .collect()
    };
    let idx = |f: &Finger| fingers.iter().position(|x| x == f).and_then(|i| primary[i]);
    match signal {
        DriverSignal::Finger(f) => idx(f).map(fwd).unwrap_or_default(),
        DriverSignal::Difference(a, b) => match (idx(a), idx(b)) {
            (Some(ea), Some(eb)) => fwd(ea).iter().zip(fwd(eb)).map(|(x, y)| x - y).collect(),
            _ => Vec::new(),
        },
        DriverSignal::WristHeight => analysis.height.clone(),
    }
}

/// Events (clip time, kind) of a clip signal; for looping clips, computed across the loop seam.
fn clip_extrema(signal: &[f64], dt: f64, loops: bool) -> Vec<(f64, Extremum)> {
    let n = signal.len();
    if !loops {
        return tips_and_pits(signal)
            .into_iter()
            .map(|(i, e)| (i as f64 * dt, e))
            .collect();
    }
    let doubled: Vec<f64> = signal
        .iter()
        .chain(signal.iter())
        .chain(signal.iter())
        .copied()
        .collect();
    tips_and_pits(&doubled)
        .into_iter()
        .filter(|(i, _)| *i >= n && *i < 2 * n)
        .map(|(i, e)| ((i - n) as f64 * dt, e))
        .collect()
}

fn build_warp(
    x: &[f64],
    times: &[f64],
    clip_events: &[(f64, Extremum)],
    duration: f64,
    period: f64,
    lag: f64,
    loops: bool,
) -> Warp {
    let events = tips_and_pits(x);
    let mut out: Vec<WarpEvent> = Vec::new();
    let mut prev_m: Option<f64> = None;
    let mut u = 0.0;
    for (i, kind) in events {
        let t = times[i];
        let shown = (t - lag).rem_euclid(duration);
        let best = clip_events
            .iter()
            .filter(|(_, k)| *k == kind)
            .map(|(c, _)| {
                let d = if loops {
                    let d = (c - shown).rem_euclid(duration);
                    d.min(duration - d)
                } else {
                    (c - shown).abs()
                };
                (*c, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((m, _)) = best else { continue };
        let mut valid = true;
        if let Some(p) = prev_m {
            let step = if loops {
                (m - p).rem_euclid(duration)
            } else {
                m - p
            };
            // A half cycle should advance the clip by about half a period.
            if !(step > 0.15 * period && step < 0.85 * period) {
                valid = false;
                u += if loops {
                    step
                } else {
                    (m - p).rem_euclid(duration)
                };
                if let Some(last) = out.last_mut() {
                    last.valid = false;
                }
            } else {
                u += step;
            }
        } else {
            u = m;
        }
        let rising = kind == Extremum::Pit;
        out.push(WarpEvent {
            time: t,
            clip_time: u,
            valid,
            rising,
        });
        prev_m = Some(m);
    }
    Warp { events: out }
}

fn clip_value(curve: &[f64], clip_time_unwrapped: f64, dt: f64, loops: bool) -> f64 {
    let duration = curve.len() as f64 * dt;
    let c = clip_time_unwrapped.rem_euclid(duration) / dt;
    if loops {
        sample_circular(curve, c)
    } else {
        sample_linear(curve, c)
    }
}

/// Calibrate: match the recording's mimicry to the clip. A clip that does not loop is first prepared as
/// [`prepare_reference`] does (its best loop of whole cycles cut from the take): the recording must have been
/// made against that loop, as the calibration stage and `puppetry mimic` show it.
///
/// # Errors
/// A [`CalibrationError`] saying what was wrong with the clip or the mimicry and what to do.
pub fn calibrate(
    clip: &Clip,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrationError> {
    let reference = prepare_reference(clip.clone(), options.prepare, &options.periods)?;
    calibrate_reference(&reference, recording, options)
}

/// What the recording shows: the signals that drive (two fingers and their difference, or the wrist for a hop),
/// on a uniform time grid.
struct Mimicry {
    u: Uniform,
    hop: bool,
    fingers: Vec<Finger>,
    finger_period: f64,
    drivers: Vec<DriverSignal>,
    values: Vec<Vec<f64>>,
    /// Period search over the recording (bounded by a few clip periods).
    periods: PeriodSettings,
}

/// Stage 1, drivers and periods: which signals move, their periods against the clip's gait cycle, and the
/// drivers they make.
fn read_mimicry(
    analysis: &ClipAnalysis,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Mimicry, CalibrationError> {
    let period = analysis.period;
    let needed = 2.0 * period;
    if recording.duration() < needed {
        return Err(CalibrationError::TooShort {
            seconds: recording.duration(),
            needed,
        });
    }
    let u = resample(recording);
    let dt = u.dt;
    // Periods of the recording are looked for up to a few clip periods: a longer one fails the period check
    // anyway, and the bound keeps the search linear in the recording's length.
    let rec_periods = PeriodSettings {
        max_period: 3.0 * period,
        ..options.periods
    };

    // Which signals move, and with what period.
    let ranges: Vec<f64> = u
        .bends
        .iter()
        .map(|b| {
            let mut s = b.clone();
            s.sort_by(f64::total_cmp);
            s[s.len() * 97 / 100] - s[s.len() * 3 / 100]
        })
        .collect();
    let wrist_range = {
        let mut s = u.wrist_y.clone();
        s.sort_by(f64::total_cmp);
        s[s.len() * 97 / 100] - s[s.len() * 3 / 100]
    };
    let moving: Vec<Finger> = Finger::ALL
        .into_iter()
        .filter(|f| ranges[f.index()] >= options.min_finger_swing)
        .collect();
    let wrist_moves = wrist_range >= options.min_wrist_swing;
    if moving.is_empty() && !wrist_moves {
        return Err(CalibrationError::FlatSignal {
            finger_range: ranges.iter().cloned().fold(0.0, f64::max) * 63.0,
            wrist_mm: wrist_range * 1000.0,
        });
    }
    let mut periodic: Vec<(Finger, f64, f64)> = moving
        .iter()
        .filter_map(|f| {
            let x = &u.bends[f.index()];
            find_period(x, dt, &rec_periods, false).map(|p| (*f, p.samples * dt, std_dev(x)))
        })
        .collect();
    periodic.sort_by(|a, b| b.2.total_cmp(&a.2));
    let wrist_period = if wrist_moves {
        find_period(&u.wrist_y, dt, &rec_periods, false).map(|p| p.samples * dt)
    } else {
        None
    };
    let hop = periodic.len() < 2 && wrist_period.is_some();
    let (fingers, finger_period): (Vec<Finger>, f64) = if hop {
        (Vec::new(), wrist_period.unwrap_or(period))
    } else if periodic.len() >= 2 {
        let mut two = vec![periodic[0].0, periodic[1].0];
        two.sort();
        (two, 0.5 * (periodic[0].1 + periodic[1].1))
    } else if periodic.len() == 1 {
        return Err(CalibrationError::OneFingerOnly(periodic[0].0));
    } else if moving.len() == 1 {
        return Err(CalibrationError::OneFingerOnly(moving[0]));
    } else {
        return Err(CalibrationError::NoPeriod);
    };
    let rel = (finger_period - period).abs() / period;
    if rel > options.period_tolerance {
        return Err(CalibrationError::PeriodMismatch {
            finger: finger_period,
            clip: period,
        });
    }
    let cycles = recording.duration() / finger_period;
    if cycles < 2.0 {
        return Err(CalibrationError::TooFewCycles { cycles });
    }

    // Drivers.
    let mut drivers: Vec<DriverSignal> = Vec::new();
    if hop {
        drivers.push(DriverSignal::WristHeight);
    } else {
        drivers.push(DriverSignal::Finger(fingers[0]));
        drivers.push(DriverSignal::Finger(fingers[1]));
        drivers.push(DriverSignal::Difference(fingers[0], fingers[1]));
    }
    let driver_values: Vec<Vec<f64>> = drivers
        .iter()
        .map(|d| match d {
            DriverSignal::Finger(f) => u.bends[f.index()].clone(),
            DriverSignal::Difference(a, b) => u.bends[a.index()]
                .iter()
                .zip(&u.bends[b.index()])
                .map(|(x, y)| x - y)
                .collect(),
            DriverSignal::WristHeight => u.wrist_y.clone(),
        })
        .collect();

    Ok(Mimicry {
        u,
        hop,
        fingers,
        finger_period,
        drivers,
        values: driver_values,
        periods: rec_periods,
    })
}

/// How the effectors follow the fingers.
struct Matching {
    /// The user's lag behind the screen, seconds.
    user_lag: f64,
    /// Per effector, the mean cosine with each finger.
    scores: Vec<[f64; 2]>,
    /// Per effector, its finger driver and score.
    assignment: Vec<(usize, f64)>,
    /// Per finger driver, its primary limb (an effector index).
    primary: Vec<Option<usize>>,
}

/// Stage 2, topology matching: each end effector to the finger whose velocity direction agrees best with it
/// (the mean cosine, maximized), searching the user's lag.
fn match_limbs(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Mimicry,
    options: &CalibrationOptions,
) -> Result<Matching, CalibrationError> {
    let (u, dt, hop, fingers) = (&m.u, m.u.dt, m.hop, &m.fingers);
    let period = analysis.period;
    let duration = clip.duration();
    let cdt = clip.frame_time;
    let effector_velocity = |e: usize, c: f64| -> DVec3 {
        let v = &analysis.effectors[e].velocity;
        let f = c.rem_euclid(duration) / cdt;
        let i = (f.floor() as usize).min(v.len() - 1);
        let j = if analysis.loops {
            (i + 1) % v.len()
        } else {
            (i + 1).min(v.len() - 1)
        };
        let w = f - f.floor();
        v[i] * (1.0 - w) + v[j] * w
    };
    let n_eff = analysis.effectors.len();
    let finger_vel: Vec<Vec<DVec3>> = if hop {
        vec![
            u.wrist_y
                .windows(3)
                .map(|w| DVec3::new(0.0, (w[2] - w[0]) / (2.0 * dt), 0.0))
                .collect(),
        ]
    } else {
        fingers
            .iter()
            .map(|f| {
                u.bends[f.index()]
                    .windows(3)
                    .map(|w| {
                        // Flexion only: the sensor cannot see the fingertip lift that finger walking adds, so
                        // the model's velocity is taken along the walking direction (see `fingertip`).
                        let v = (fingertip(w[2]) - fingertip(w[0])) * (1.0 / (2.0 * dt));
                        DVec3::new(0.0, 0.0, v.z)
                    })
                    .collect()
            })
            .collect()
    };
    let score = |e: usize, j: usize, lag: f64| -> f64 {
        let (mut sum, mut count) = (0.0, 0.0);
        for (k, vh) in finger_vel[j].iter().enumerate().step_by(2) {
            let t = u.times[k + 1];
            let vc = effector_velocity(e, t - lag);
            let (a, b) = (vh.length(), vc.length());
            if a > 1e-6 && b > 1e-9 {
                sum += vh.dot(vc) / (a * b);
                count += 1.0;
            }
        }
        if count > 0.0 { sum / count } else { 0.0 }
    };
    let lag_steps: Vec<f64> = {
        let (lo, hi) = (options.lag_search.0 * period, options.lag_search.1 * period);
        let step = (period / 60.0).max(dt);
        let mut v = Vec::new();
        let mut l = lo;
        while l <= hi {
            v.push(l);
            l += step;
        }
        v
    };
    let (user_lag, all_scores): (f64, Vec<[f64; 2]>) = if hop {
        (0.0, vec![[1.0, f64::MIN]; n_eff])
    } else {
        // The lag at which each finger best matches some limb (the limbs the user actually mimicked decide the
        // lag; limbs nobody mimicked, such as a dog's front legs, do not pull it around).
        let max_speed = analysis
            .effectors
            .iter()
            .map(|e| e.mean_speed)
            .fold(0.0, f64::max);
        let mut best = (f64::MIN, 0.0, Vec::new());
        for &lag in &lag_steps {
            let scores: Vec<[f64; 2]> = (0..n_eff)
                .map(|e| [score(e, 0, lag), score(e, 1, lag)])
                .collect();
            let total: f64 = (0..2)
                .map(|j| {
                    (0..n_eff)
                        .filter(|&e| {
                            analysis.effectors[e].mean_speed
                                > options.limb_speed_fraction * max_speed
                        })
                        .map(|e| scores[e][j])
                        .fold(f64::MIN, f64::max)
                })
                .sum();
            if total > best.0 {
                best = (total, lag, scores);
            }
        }
        (best.1, best.2)
    };
    let assignment: Vec<(usize, f64)> = all_scores
        .iter()
        .map(|s| if s[0] >= s[1] { (0, s[0]) } else { (1, s[1]) })
        .collect();
    // Primary limb of each finger driver: its best-matching effector among those that move substantially
    // (for a hop, the fastest).
    let finger_drivers = if hop { 1 } else { 2 };
    let max_speed = analysis
        .effectors
        .iter()
        .map(|e| e.mean_speed)
        .fold(0.0, f64::max);
    let mut primary: Vec<Option<usize>> = vec![None; finger_drivers];
    for (e, (j, s)) in assignment.iter().enumerate() {
        if analysis.effectors[e].mean_speed < options.limb_speed_fraction * max_speed {
            continue;
        }
        let key = |e: usize, s: f64| {
            if hop {
                analysis.effectors[e].mean_speed
            } else {
                s
            }
        };
        let better = primary[*j].is_none_or(|p| key(e, *s) > key(p, assignment[p].1));
        if better {
            primary[*j] = Some(e);
        }
    }
    if !hop {
        for (j, p) in primary.iter().enumerate() {
            let Some(p) = *p else {
                return Err(CalibrationError::UnmatchedFinger(fingers[j]));
            };
            if assignment[p].1 < options.min_match_score {
                return Err(CalibrationError::WeakMatch {
                    finger: fingers[j],
                    limb: clip.skeleton.joints[analysis.effectors[p].joint]
                        .name
                        .clone(),
                    score: assignment[p].1,
                    needed: options.min_match_score,
                });
            }
        }
    }

    Ok(Matching {
        user_lag,
        scores: all_scores,
        assignment,
        primary,
    })
}

/// Stage 3, synchronization: per driver, a warp from recording time to clip time through matched tips and
/// pits (which removes the user's reaction lag), and the driver's calibrated range and period.
fn synchronize(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Mimicry,
    matching: &Matching,
) -> Result<(Vec<Warp>, Vec<CalibratedDriver>), CalibrationError> {
    let (u, dt, fingers, finger_period) = (&m.u, m.u.dt, &m.fingers, m.finger_period);
    let (drivers, driver_values, rec_periods) = (&m.drivers, &m.values, &m.periods);
    let (primary, user_lag) = (&matching.primary, matching.user_lag);
    let (period, duration, cdt) = (analysis.period, clip.duration(), clip.frame_time);
    let mut warps = Vec::with_capacity(drivers.len());
    let mut driver_cals = Vec::with_capacity(drivers.len());
    for (d, signal) in drivers.iter().enumerate() {
        let clip_signal = clip_reference(analysis, primary, signal, fingers);
        let events = clip_extrema(&clip_signal, cdt, analysis.loops);
        let warp = build_warp(
            &driver_values[d],
            &u.times,
            &events,
            duration,
            period,
            user_lag,
            analysis.loops,
        );
        if warp.events.iter().filter(|e| e.valid).count() < 3 {
            return Err(CalibrationError::NoSync);
        }
        let ext = tips_and_pits(&driver_values[d]);
        let mean_of = |kind: Extremum| {
            let v: Vec<f64> = ext
                .iter()
                .filter(|e| e.1 == kind)
                .map(|e| driver_values[d][e.0])
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let (lo, hi) = (mean_of(Extremum::Pit), mean_of(Extremum::Tip));
        let p = find_period(&driver_values[d], dt, rec_periods, false)
            .map_or(finger_period, |p| p.samples * dt);
        driver_cals.push(CalibratedDriver {
            signal: *signal,
            lo,
            hi: if hi > lo { hi } else { lo + 1e-3 },
            period: p,
        });
        warps.push(warp);
    }
    Ok((warps, driver_cals))
}

/// Stage 4, phase shifts: the delay of each non-primary limb behind a finger's primary limb in the clip (a
/// trotting dog's diagonal legs), kept so the control stage can scale it with the player's cycle.
fn phase_shifts(
    analysis: &ClipAnalysis,
    clip: &Clip,
    hop: bool,
    matching: &mut Matching,
) -> Vec<f64> {
    let (period, cdt) = (analysis.period, clip.frame_time);
    let n_eff = analysis.effectors.len();
    let primary = matching.primary.clone();
    let all_scores = &matching.scores;
    let assignment = &mut matching.assignment;
    // Phase shifts of non-primary limbs behind a finger's primary limb. Where the velocity match does not
    // clearly prefer one finger (a quadruped's front legs, a quarter cycle off the hind legs), the finger whose
    // limb the chain follows with the shorter delay drives it: a shorter delay tracks tempo changes better.
    let mut effector_delay = vec![0.0; n_eff];
    if !hop {
        let steps = (period / cdt).round().max(1.0) as usize;
        let delay_behind = |p: usize, e: usize| -> f64 {
            let rp: Vec<f64> = analysis.effectors[p]
                .relative
                .iter()
                .map(|v| -v.z)
                .collect();
            let re: Vec<f64> = analysis.effectors[e]
                .relative
                .iter()
                .map(|v| -v.z)
                .collect();
            let mut best = (f64::MIN, 0usize);
            for k in 0..steps {
                let shifted: Vec<f64> = if analysis.loops {
                    (0..re.len()).map(|i| re[(i + k) % re.len()]).collect()
                } else {
                    re[k.min(re.len())..].to_vec()
                };
                let c = correlation(&rp[..shifted.len()], &shifted).unwrap_or(f64::MIN);
                if c > best.0 {
                    best = (c, k);
                }
            }
            let delay = best.1 as f64 * cdt;
            if delay < 0.12 * period || delay > 0.88 * period {
                0.0
            } else {
                delay
            }
        };
        for e in 0..n_eff {
            if primary.contains(&Some(e)) {
                continue;
            }
            let top = all_scores[e][0].max(all_scores[e][1]);
            let mut choice: Option<(usize, f64)> = None;
            for j in 0..2 {
                let Some(p) = primary[j] else { continue };
                if all_scores[e][j] < top - 0.6 {
                    continue;
                }
                let d = delay_behind(p, e);
                if choice.is_none_or(|c| d < c.1) {
                    choice = Some((j, d));
                }
            }
            if let Some((j, d)) = choice {
                assignment[e] = (j, all_scores[e][j]);
                effector_delay[e] = d;
            }
        }
    }
    effector_delay
}

/// Stage 5, which channel drives each joint: a joint follows the effectors below it.
fn joint_channels(
    analysis: &ClipAnalysis,
    clip: &Clip,
    hop: bool,
    matching: &Matching,
    effector_delay: &[f64],
) -> (Vec<DelayedDriver>, Vec<usize>) {
    let period = analysis.period;
    let n_eff = analysis.effectors.len();
    let assignment = &matching.assignment;
    let leaves: Vec<usize> = analysis.effectors.iter().map(|e| e.joint).collect();
    let mut channels: Vec<DelayedDriver> = Vec::new();
    let mut channel_of = |driver: usize, delay: f64| -> usize {
        if let Some(i) = channels
            .iter()
            .position(|c| c.driver == driver && (c.delay - delay).abs() < 1e-9)
        {
            return i;
        }
        channels.push(DelayedDriver { driver, delay });
        channels.len() - 1
    };
    let sk = &clip.skeleton;
    // A joint follows the effectors below it: one finger's (with its phase shift when they agree), the
    // difference for a joint above both limbs, and its parent's channel when no limb end hangs below it (a
    // toe or twist bone beside a longer chain).
    let mut joint_channel: Vec<usize> = Vec::with_capacity(sk.len());
    for j in 0..sk.len() {
        if hop {
            joint_channel.push(channel_of(0, 0.0));
            continue;
        }
        let below: Vec<usize> = (0..n_eff)
            .filter(|&e| sk.is_ancestor(j, leaves[e]))
            .collect();
        let mut ds: Vec<usize> = below.iter().map(|&e| assignment[e].0).collect();
        ds.sort();
        ds.dedup();
        let ch = match (ds.as_slice(), sk.joints[j].parent) {
            ([single], _) => {
                let delays: Vec<f64> = below.iter().map(|&e| effector_delay[e]).collect();
                let d0 = delays.first().copied().unwrap_or(0.0);
                let same = delays.iter().all(|d| (d - d0).abs() < 0.05 * period);
                channel_of(*single, if same { d0 } else { 0.0 })
            }
            ([], Some(p)) => joint_channel[p],
            _ => channel_of(2, 0.0),
        };
        joint_channel.push(ch);
    }
    (channels, joint_channel)
}

/// A zero-phase Gaussian smoothing of a series, standard deviation `sigma` samples (none below 0.3).
fn centred_smooth(x: &[f64], sigma: f64) -> Vec<f64> {
    if sigma.is_nan() || sigma < 0.3 || x.len() < 3 {
        return x.to_vec();
    }
    let r = (3.0 * sigma).ceil() as usize;
    let w: Vec<f64> = (0..=r)
        .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
        .collect();
    (0..x.len())
        .map(|i| {
            let (mut sum, mut norm) = (0.0, 0.0);
            for (k, wk) in w.iter().enumerate() {
                for j in [i.checked_sub(k), (k > 0).then_some(i + k)]
                    .into_iter()
                    .flatten()
                {
                    if let Some(v) = x.get(j) {
                        sum += wk * v;
                        norm += wk;
                    }
                }
            }
            sum / norm
        })
        .collect()
}

/// Stage 6, classification and fitting: each coordinate full cycle, half cycle or exceptional against the
/// gait period, and for the driven ones the increasing and decreasing mapping functions, fitted to (finger value,
/// coordinate at the synchronized clip time) samples and pinned to meet at the ends.
#[allow(clippy::too_many_arguments)]
fn fit_coordinates(
    analysis: &ClipAnalysis,
    clip: &Clip,
    m: &Mimicry,
    warps: &[Warp],
    driver_cals: &[CalibratedDriver],
    channels: &[DelayedDriver],
    joint_channel: &[usize],
    options: &CalibrationOptions,
) -> Vec<CoordinateMapping> {
    let (u, dt) = (&m.u, m.u.dt);
    // The mapping's x samples from the drivers smoothed without delay: the sensor's 6-bit steps hold one value
    // for several samples while the limb moves on, and a column of poses at one x fits to their mean, cutting
    // the limb's peaks. Offline, a centred smoothing recovers the value between the steps.
    let smoothed: Vec<Vec<f64>> = m
        .values
        .iter()
        .map(|v| centred_smooth(v, options.fit_smoothing_s / dt))
        .collect();
    let driver_values = &smoothed;
    let (period, cdt) = (analysis.period, clip.frame_time);
    let tol = options.period_tolerance;
    let mut dofs = Vec::with_capacity(analysis.basis.dofs.len());
    for (k, kind) in analysis.basis.dofs.iter().enumerate() {
        let curve = &analysis.curves[k];
        let (cmin, cmax) = (
            curve.iter().cloned().fold(f64::MAX, f64::min),
            curve.iter().cloned().fold(f64::MIN, f64::max),
        );
        let rest = curve.iter().sum::<f64>() / curve.len() as f64;
        let range = cmax - cmin;
        let tiny = match kind {
            DofKind::RootHeight | DofKind::Translation { .. } => range < 1e-3 * analysis.body.size,
            DofKind::Rotation { .. } => range < 0.5f64.to_radians(),
        };
        let p = analysis.dof_periods[k];
        let category = match p {
            _ if tiny => Category::Exceptional,
            None => Category::Exceptional,
            Some(p) if (p - period).abs() / period <= tol => Category::Full,
            Some(p) if (p - period / 2.0).abs() / (period / 2.0) <= tol => Category::Half,
            Some(_) => Category::Exceptional,
        };
        let margin = (0.25 * range).max(match kind {
            DofKind::RootHeight | DofKind::Translation { .. } => 1e-3 * analysis.body.size,
            DofKind::Rotation { .. } => 1f64.to_radians(),
        });
        let mut dof = CoordinateMapping {
            kind: *kind,
            category,
            period: p,
            channel: None,
            rest,
            inc: None,
            dec: None,
            clip_range: (cmin, cmax),
            limits: (cmin - margin, cmax + margin),
            samples_inc: Vec::new(),
            samples_dec: Vec::new(),
        };
        if category != Category::Exceptional {
            let ch = joint_channel[kind.joint()];
            let DelayedDriver { driver, delay } = channels[ch];
            let warp = &warps[driver];
            let (mut inc, mut dec) = (Vec::new(), Vec::new());
            for (i, &t) in u.times.iter().enumerate() {
                let Some((c, _)) = warp.clip_time_at(t) else {
                    continue;
                };
                let (x, rising) = if delay > 0.0 {
                    let Some(t2) = warp.inverse(c - delay) else {
                        continue;
                    };
                    let Some((_, r)) = warp.clip_time_at(t2) else {
                        continue;
                    };
                    (
                        sample_linear(&driver_values[driver], (t2 - u.times[0]) / dt),
                        r,
                    )
                } else {
                    let Some((_, r)) = warp.clip_time_at(t) else {
                        continue;
                    };
                    (driver_values[driver][i], r)
                };
                let y = clip_value(curve, c, cdt, analysis.loops);
                if rising {
                    inc.push((x, y))
                } else {
                    dec.push((x, y))
                }
            }
            let dc = &driver_cals[driver];
            let cps = if category == Category::Half { 16 } else { 10 };
            let fi = CubicBSpline::fit(&inc, dc.lo, dc.hi, cps, 1e-3);
            let fd = CubicBSpline::fit(&dec, dc.lo, dc.hi, cps, 1e-3);
            if let (Some(mut fi), Some(mut fd)) = (fi, fd) {
                let y_lo = 0.5 * (fi.eval(dc.lo) + fd.eval(dc.lo));
                let y_hi = 0.5 * (fi.eval(dc.hi) + fd.eval(dc.hi));
                fi.pin_ends(y_lo, y_hi);
                fd.pin_ends(y_lo, y_hi);
                dof.inc = Some(fi);
                dof.dec = Some(fd);
                dof.channel = Some(ch);
                let thin = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
                    let step = (v.len() / PLOT_SAMPLES).max(1);
                    v.iter().step_by(step).copied().collect()
                };
                dof.samples_inc = thin(&inc);
                dof.samples_dec = thin(&dec);
            } else {
                dof.category = Category::Exceptional;
            }
        }
        dofs.push(dof);
    }
    dofs
}

/// Calibrate against a prepared reference clip (see [`calibrate`]). The paper's stages, in order: drivers and
/// periods (`read_mimicry`), topology matching (`match_limbs`), synchronization (`synchronize`), phase shifts
/// (`phase_shifts`), the channel of each joint (`joint_channels`), classification and fitting
/// (`fit_coordinates`), then the checks and the quality measured on the recording.
///
/// # Errors
/// As [`calibrate`].
pub fn calibrate_reference(
    reference: &Reference,
    recording: &Recording,
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrationError> {
    let clip = &reference.clip;
    let analysis = &reference.analysis;
    let mimicry = read_mimicry(analysis, recording, options)?;
    let mut matching = match_limbs(analysis, clip, &mimicry, options)?;
    let (warps, driver_cals) = synchronize(analysis, clip, &mimicry, &matching)?;
    let effector_delay = phase_shifts(analysis, clip, mimicry.hop, &mut matching);
    let (channels, joint_channel) =
        joint_channels(analysis, clip, mimicry.hop, &matching, &effector_delay);
    let dofs = fit_coordinates(
        analysis,
        clip,
        &mimicry,
        &warps,
        &driver_cals,
        &channels,
        &joint_channel,
        options,
    );
    let (u, user_lag, assignment) = (&mimicry.u, matching.user_lag, &matching.assignment);
    let (period, warnings, sk) = (analysis.period, Vec::new(), &clip.skeleton);
    let n_eff = analysis.effectors.len();
    let leaves: Vec<usize> = analysis.effectors.iter().map(|e| e.joint).collect();
    let effectors = (0..n_eff)
        .map(|e| EffectorMatch {
            joint: leaves[e],
            name: sk.joints[leaves[e]].name.clone(),
            driver: assignment[e].0,
            score: assignment[e].1,
            delay: effector_delay[e],
        })
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut cal = Calibration {
        version: CALIBRATION_VERSION,
        clip_name: clip.name.clone(),
        reference: reference.describe(),
        skeleton: clip.skeleton.clone(),
        basis: analysis.basis.clone(),
        clip_period: period,
        clip_loops: analysis.loops,
        stride_length: analysis.stride_length,
        stride_measured: analysis.stride_measured,
        heading: analysis.heading,
        travel_joint: analysis.body.travel_joint,
        drivers: driver_cals,
        channels,
        dofs,
        effectors,
        user_lag,
        wrist_yaw: mean(&u.yaw),
        wrist_height: mean(&u.wrist_y),
        settings: options.control.clone(),
        quality: Quality::default(),
        warnings,
    };
    check_legs_driven(&cal, analysis)?;
    cal.validate().map_err(CalibrationError::Invalid)?;
    cal.quality = measure_quality(&cal, analysis, recording, &warps);
    if cal.quality.rms_degrees > POOR_QUALITY_DEGREES {
        cal.warnings.push(format!(
            "the mapping reproduces clip {:?} poorly even on this recording (RMS {:.1} deg, worst {}): the \
             fingers may not follow one limb each (a gallop or bound, where the legs move together, is mimicked \
             better with the wrist); calibrate again following one leg per finger",
            cal.clip_name,
            cal.quality.rms_degrees,
            cal.quality.worst.as_ref().map_or("-", |w| w.0.as_str())
        ));
    }
    Ok(cal)
}

/// A calibration that drives none of the legs' coordinates moves nothing: refuse it.
fn check_legs_driven(cal: &Calibration, analysis: &ClipAnalysis) -> Result<(), CalibrationError> {
    let sk = &cal.skeleton;
    let pelvis = analysis.body.pelvis;
    let legs: Vec<usize> = analysis
        .leg_effectors()
        .into_iter()
        .map(|e| analysis.effectors[e].joint)
        .collect();
    let on_leg = |j: usize| j != pelvis && legs.iter().any(|&l| sk.is_ancestor(j, l));
    let driven = cal
        .dofs
        .iter()
        .any(|d| d.category != Category::Exceptional && on_leg(d.kind.joint()));
    // A hop moves the body as a whole: the pelvis's bob counts.
    let hop = cal
        .drivers
        .iter()
        .any(|d| d.signal == DriverSignal::WristHeight);
    let bob = hop && cal.dofs.iter().any(|d| d.category != Category::Exceptional);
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

/// Replay the calibration recording through the controller and compare with the clip at the synchronized time.
fn measure_quality(
    cal: &Calibration,
    analysis: &ClipAnalysis,
    recording: &Recording,
    warps: &[Warp],
) -> Quality {
    let mut ctl = crate::controller::Controller::new(cal.clone());
    let start = recording.samples.first().map_or(0.0, |s| s.time) + 1.5 * cal.clip_period;
    let mut sq = vec![0.0; cal.dofs.len()];
    let mut counts = vec![0usize; cal.dofs.len()];
    let mut speeds = Vec::new();
    let mut samples = 0;
    for s in &recording.samples {
        let out = ctl.update(s);
        if s.time < start {
            continue;
        }
        speeds.push(out.speed);
        for (k, d) in cal.dofs.iter().enumerate() {
            if d.category == Category::Exceptional || !matches!(d.kind, DofKind::Rotation { .. }) {
                continue;
            }
            let Some(ch) = d.channel else { continue };
            let warp = &warps[cal.channels[ch].driver];
            let Some((c, _)) = warp.clip_time_at(s.time) else {
                continue;
            };
            let want = clip_value(&analysis.curves[k], c, analysis.frame_time, cal.clip_loops);
            let e = out.dofs[k] - want;
            sq[k] += e * e;
            counts[k] += 1;
        }
        samples += 1;
    }
    let (mut total, mut n) = (0.0, 0usize);
    let mut per_dof = Vec::new();
    for k in 0..sq.len() {
        if counts[k] == 0 {
            continue;
        }
        total += sq[k];
        n += counts[k];
        let rms = (sq[k] / counts[k] as f64).sqrt().to_degrees();
        per_dof.push((cal.dofs[k].kind.name(&cal.skeleton), rms));
    }
    per_dof.sort_by(|a, b| b.1.total_cmp(&a.1));
    let worst = per_dof.first().cloned();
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
        per_dof,
        samples,
    }
}

/// The first `version: N` of a RON file's text (a file's own version comes before its fields), read before
/// parsing so that an old or newer file says so rather than failing on a field.
pub(crate) fn leading_version(text: &str) -> Option<u32> {
    text.find("version:").and_then(|i| {
        let rest = text[i + "version:".len()..].trim_start();
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        digits.parse::<u32>().ok()
    })
}

/// Why a calibration file could not be read or written.
#[derive(Debug, Error)]
pub enum CalibrationFileError {
    /// I/O.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Not valid RON, or not a calibration.
    #[error(
        "{path}: not a valid calibration file: {message}; calibrate again with `puppetry calibrate`"
    )]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A version this build does not read.
    #[error(
        "{path}: calibration format version {found}, this build reads version {CALIBRATION_VERSION}; calibrate again"
    )]
    Version {
        /// The file.
        path: String,
        /// The version found.
        found: u32,
    },
    /// Internally inconsistent.
    #[error("{path}: inconsistent calibration ({message}); calibrate again")]
    Invalid {
        /// The file.
        path: String,
        /// What is inconsistent.
        message: String,
    },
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
        let basis = self.basis.dofs.capacity() * size_of::<DofKind>()
            + self.basis.mean_rotations.capacity() * size_of::<glam::DQuat>()
            + self.basis.mean_translations.capacity() * 24;
        let dofs: usize = self
            .dofs
            .iter()
            .map(|d| {
                size_of::<CoordinateMapping>()
                    + [&d.inc, &d.dec]
                        .into_iter()
                        .flatten()
                        .map(|f| f.control.capacity() * 8)
                        .sum::<usize>()
                    + (d.samples_inc.capacity() + d.samples_dec.capacity()) * 16
            })
            .sum();
        let eff: usize = self
            .effectors
            .iter()
            .map(|e| size_of::<EffectorMatch>() + e.name.capacity())
            .sum();
        sk + basis
            + dofs
            + eff
            + self.drivers.capacity() * size_of::<CalibratedDriver>()
            + self.channels.capacity() * size_of::<DelayedDriver>()
    }

    /// As RON text.
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(4))
            .unwrap_or_default()
    }

    /// From RON text; `path` names it in errors.
    ///
    /// # Errors
    /// Parse errors, an unsupported version, or an inconsistent calibration.
    pub fn from_ron(text: &str, path: &str) -> Result<Calibration, CalibrationFileError> {
        // The version is checked first, so an old or newer file says so rather than failing on a field.
        if let Some(found) = leading_version(text)
            && found != CALIBRATION_VERSION
        {
            return Err(CalibrationFileError::Version {
                path: path.into(),
                found,
            });
        }
        let cal: Calibration = ron::from_str(text).map_err(|e| CalibrationFileError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        cal.validate()
            .map_err(|message| CalibrationFileError::Invalid {
                path: path.into(),
                message,
            })?;
        Ok(cal)
    }

    /// Save as RON (atomically: a crash leaves the old file or the new one; see `glove_data::files`).
    ///
    /// # Errors
    /// I/O errors.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), CalibrationFileError> {
        let path = path.as_ref();
        glove_data::files::write_file(path, self.to_ron().as_bytes()).map_err(|e| {
            CalibrationFileError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            }
        })
    }

    /// Load from a RON file.
    ///
    /// # Errors
    /// As [`Calibration::from_ron`], plus I/O errors.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Calibration, CalibrationFileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| CalibrationFileError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Calibration::from_ron(&text, &path.display().to_string())
    }

    /// Check a calibration whole: every index in range, sizes consistent, every number finite and plausible,
    /// limits ordered. The message names the field (`dofs[12].limits`), so a hand-edited or corrupt file says
    /// where it is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: f64, field: &str| -> Result<(), String> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{field} is {v}, not a finite number"))
            }
        };
        let within = |v: f64, lo: f64, hi: f64, field: &str| -> Result<(), String> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("{field} is {v:.6}, not between {lo} and {hi}"))
            }
        };
        let joints = self.skeleton.len();
        if joints == 0 {
            return Err("skeleton.joints is empty".into());
        }
        if joints > crate::bvh::MAX_JOINTS {
            return Err(format!(
                "skeleton.joints holds {joints} joints, more than {}",
                crate::bvh::MAX_JOINTS
            ));
        }
        for (i, j) in self.skeleton.joints.iter().enumerate() {
            if j.parent.is_some_and(|p| p >= i) {
                return Err(format!(
                    "skeleton.joints[{i}] ({}) comes before its parent",
                    j.name
                ));
            }
            for (k, v) in j
                .offset
                .iter()
                .chain(j.end_site.iter().flatten())
                .enumerate()
            {
                within(*v, -1e6, 1e6, &format!("skeleton.joints[{i}].offset[{k}]"))?;
            }
        }
        if let Some(f) = &self.skeleton.parent_frame {
            for (k, v) in f.translation.iter().enumerate() {
                within(
                    *v,
                    -1e6,
                    1e6,
                    &format!("skeleton.parent_frame.translation[{k}]"),
                )?;
            }
            for (k, v) in [f.rotation.w, f.rotation.x, f.rotation.y, f.rotation.z]
                .iter()
                .enumerate()
            {
                finite(*v, &format!("skeleton.parent_frame.rotation[{k}]"))?;
            }
            within(f.scale, 1e-6, 1e6, "skeleton.parent_frame.scale")?;
        }
        if self.basis.mean_rotations.len() != joints || self.basis.mean_translations.len() != joints
        {
            return Err(format!(
                "basis holds {} mean rotations and {} mean translations for {joints} joints",
                self.basis.mean_rotations.len(),
                self.basis.mean_translations.len()
            ));
        }
        for (i, q) in self.basis.mean_rotations.iter().enumerate() {
            let n = q.dot(*q).sqrt();
            if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
                return Err(format!(
                    "basis.mean_rotations[{i}] has length {n}, not a unit quaternion"
                ));
            }
        }
        for (i, t) in self.basis.mean_translations.iter().enumerate() {
            for (k, v) in t.iter().enumerate() {
                within(*v, -1e6, 1e6, &format!("basis.mean_translations[{i}][{k}]"))?;
            }
        }
        let kind_ok = |d: &DofKind| match *d {
            DofKind::RootHeight => true,
            DofKind::Translation { joint, axis } | DofKind::Rotation { joint, axis } => {
                joint < joints && axis < 3
            }
        };
        for (k, d) in self.basis.dofs.iter().enumerate() {
            if !kind_ok(d) {
                return Err(format!(
                    "basis.dofs[{k}] names joint or axis {d:?} of a {joints}-joint skeleton"
                ));
            }
        }
        if self.dofs.len() != self.basis.dofs.len() {
            return Err(format!(
                "{} coordinates in basis.dofs but {} in dofs",
                self.basis.dofs.len(),
                self.dofs.len()
            ));
        }
        if self.travel_joint >= joints {
            return Err(format!(
                "travel_joint is {}, the skeleton has {joints} joints",
                self.travel_joint
            ));
        }
        within(self.clip_period, 1e-3, 1e3, "clip_period")?;
        within(self.stride_length, 0.0, 1e9, "stride_length")?;
        within(self.user_lag, -10.0, 10.0, "user_lag")?;
        within(self.wrist_yaw, -1e4, 1e4, "wrist_yaw")?;
        within(self.wrist_height, -1e3, 1e3, "wrist_height")?;
        for (k, v) in self
            .heading
            .forward
            .iter()
            .chain(&self.heading.left)
            .enumerate()
        {
            within(*v, -1.0 - 1e-6, 1.0 + 1e-6, &format!("heading[{k}]"))?;
        }
        let st = &self.settings;
        within(st.extrapolation, 0.0, 1.0, "settings.extrapolation")?;
        within(st.hysteresis, 0.0, 0.5, "settings.hysteresis")?;
        within(
            st.stop_after_cycles,
            0.1,
            100.0,
            "settings.stop_after_cycles",
        )?;
        within(
            st.rest_time_constant,
            0.0,
            100.0,
            "settings.rest_time_constant",
        )?;
        within(st.turn_gain, -1e3, 1e3, "settings.turn_gain")?;
        within(st.yaw_deadzone, 0.0, 180.0, "settings.yaw_deadzone")?;
        within(st.hop_threshold, -10.0, 10.0, "settings.hop_threshold")?;
        if self.drivers.is_empty() {
            return Err("drivers is empty".into());
        }
        for (i, d) in self.drivers.iter().enumerate() {
            finite(d.lo, &format!("drivers[{i}].lo"))?;
            finite(d.hi, &format!("drivers[{i}].hi"))?;
            if d.hi <= d.lo {
                return Err(format!(
                    "drivers[{i}] ({}) has range {:.4}..{:.4}: the end must be above the start",
                    d.signal.describe(),
                    d.lo,
                    d.hi
                ));
            }
            within(d.period, 1e-3, 1e3, &format!("drivers[{i}].period"))?;
        }
        for (i, c) in self.channels.iter().enumerate() {
            if c.driver >= self.drivers.len() {
                return Err(format!(
                    "channels[{i}].driver is {}, there are {} drivers",
                    c.driver,
                    self.drivers.len()
                ));
            }
            within(c.delay, 0.0, 1e3, &format!("channels[{i}].delay"))?;
        }
        for (i, e) in self.effectors.iter().enumerate() {
            if e.joint >= joints || e.driver >= self.drivers.len() {
                return Err(format!(
                    "effectors[{i}] names joint {} or driver {} out of range",
                    e.joint, e.driver
                ));
            }
            finite(e.score, &format!("effectors[{i}].score"))?;
            within(e.delay, 0.0, 1e3, &format!("effectors[{i}].delay"))?;
        }
        for (k, d) in self.dofs.iter().enumerate() {
            let field = |f: &str| format!("dofs[{k}].{f}");
            if d.kind != self.basis.dofs[k] {
                return Err(format!("{} differs from basis.dofs[{k}]", field("kind")));
            }
            if d.channel.is_some_and(|c| c >= self.channels.len()) {
                return Err(format!(
                    "{} names channel {:?}, there are {}",
                    field("channel"),
                    d.channel,
                    self.channels.len()
                ));
            }
            within(d.rest, -1e9, 1e9, &field("rest"))?;
            for (v, f) in [
                (d.clip_range.0, "clip_range"),
                (d.clip_range.1, "clip_range"),
                (d.limits.0, "limits"),
                (d.limits.1, "limits"),
            ] {
                within(v, -1e9, 1e9, &field(f))?;
            }
            if d.limits.0 > d.limits.1 {
                return Err(format!(
                    "{} are {:.4}..{:.4}: the lower limit is above the upper",
                    field("limits"),
                    d.limits.0,
                    d.limits.1
                ));
            }
            for (f, name) in [(&d.inc, "inc"), (&d.dec, "dec")] {
                let Some(f) = f else { continue };
                if f.control.len() < 4 || f.control.len() > 1024 {
                    return Err(format!(
                        "{} has {} control points (4 to 1024 expected)",
                        field(name),
                        f.control.len()
                    ));
                }
                finite(f.lo, &field(&format!("{name}.lo")))?;
                finite(f.hi, &field(&format!("{name}.hi")))?;
                if f.hi <= f.lo {
                    return Err(format!("{} has an empty domain", field(name)));
                }
                for (c, v) in f.control.iter().enumerate() {
                    within(*v, -1e9, 1e9, &field(&format!("{name}.control[{c}]")))?;
                }
            }
            for (x, y) in d.samples_inc.iter().chain(&d.samples_dec) {
                finite(*x, &field("samples"))?;
                finite(*y, &field("samples"))?;
            }
        }
        Ok(())
    }

    /// The calibration report, in plain words.
    pub fn report(&self) -> String {
        use std::fmt::Write as _;
        let sk = &self.skeleton;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Calibration of clip {:?} ({} joints)",
            self.clip_name,
            sk.len()
        );
        if !self.reference.is_empty() {
            let _ = writeln!(s, "  reference: {}", self.reference);
        }
        let _ = writeln!(
            s,
            "  clip gait cycle {:.3} s{}; stride {:.2} units ({}); your lag behind the screen {:.2} s",
            self.clip_period,
            if self.clip_loops {
                ", loops"
            } else {
                ", does not loop cleanly"
            },
            self.stride_length,
            if self.stride_measured {
                "measured"
            } else {
                "estimated from the feet"
            },
            self.user_lag
        );
        for d in &self.drivers {
            let _ = writeln!(
                s,
                "  driver {}: period {:.3} s, range {:.2}..{:.2}",
                d.signal.describe(),
                d.period,
                d.lo,
                d.hi
            );
        }
        let _ = writeln!(s, "Which finger drives which limb:");
        for e in &self.effectors {
            let _ = writeln!(
                s,
                "  {:<18} <- {:<22} match {:+.2}{}",
                e.name,
                self.drivers[e.driver].signal.describe(),
                e.score,
                if e.delay > 0.0 {
                    format!(", phase shift {:.3} s", e.delay)
                } else {
                    String::new()
                }
            );
        }
        let count = |c: Category| self.dofs.iter().filter(|d| d.category == c).count();
        let _ = writeln!(
            s,
            "Coordinates: {} full cycle, {} half cycle, {} exceptional (held at rest)",
            count(Category::Full),
            count(Category::Half),
            count(Category::Exceptional)
        );
        let mut by_joint: Vec<(usize, Vec<String>)> = Vec::new();
        for d in self
            .dofs
            .iter()
            .filter(|d| d.category != Category::Exceptional)
        {
            let ch = d.channel.map(|c| &self.channels[c]);
            let label = format!(
                "{}{} {}",
                d.kind.name(sk).rsplit('.').next().unwrap_or(""),
                if d.category == Category::Half {
                    " (half)"
                } else {
                    ""
                },
                ch.map_or(String::new(), |c| self.drivers[c.driver].signal.describe())
            );
            match by_joint.iter_mut().find(|(j, _)| *j == d.kind.joint()) {
                Some((_, v)) => v.push(label),
                None => by_joint.push((d.kind.joint(), vec![label])),
            }
        }
        for (j, labels) in by_joint {
            let _ = writeln!(s, "  {:<18} {}", sk.joints[j].name, labels.join("; "));
        }
        if self.quality.per_dof.is_empty() {
            let _ = writeln!(
                s,
                "Quality on the calibration recording: not measured (no driven joint could be compared with the clip)"
            );
        } else {
            let _ = writeln!(
                s,
                "Quality on the calibration recording: RMS {:.2} deg over {} driven coordinates{}; root speed error {:.1}%",
                self.quality.rms_degrees,
                self.quality.per_dof.len(),
                self.quality
                    .worst
                    .as_ref()
                    .map_or(String::new(), |(n, e)| format!(" (worst {n}: {e:.1} deg)")),
                100.0 * self.quality.speed_error
            );
        }
        for w in &self.warnings {
            let _ = writeln!(s, "Warning: {w}");
        }
        s
    }
}
