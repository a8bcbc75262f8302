//! Fidelity of a calibration for a player, measured the way a user meets it: calibrate on one take of a
//! player, then drive the character from **another take** of the same player (new noise and wobble, 30 ms more
//! lag) and compare each generated pose with the pose the player was following at that instant (the clip at
//! the player's own clip time), at the best constant lag of the whole system. Also: the period of the
//! generated hip at 1.5x tempo against the clip's, and the root speed against the clip's.
//!
//! This is what `puppetry eval` prints and what docs/fidelity.md tabulates.

use crate::calibration::{Calibration, CalibrationError, CalibrationOptions, calibrate_reference};
use crate::controller::Controller;
use crate::reference::Reference;
use crate::rotation::RotationExt;
use crate::signal::{PeriodSettings, find_period};
use crate::skeleton::Pose;
use crate::tools::mimic::{MimicSettings, synthesize_mimic};
use crate::tools::player::{PlayerSettings, PlayerTake, play};

/// Who plays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlayerKind {
    /// The realistic player ([`crate::tools::player`]).
    Realistic,
    /// The ideal simulated player: the mimicry synthesizer ([`crate::tools::mimic`]).
    Ideal,
}

/// What an evaluation measured.
#[derive(Clone, Debug)]
pub struct Fidelity {
    /// The calibration, fitted on the first take.
    pub calibration: Calibration,
    /// RMS joint-angle error over the legs on the other take, degrees.
    pub leg_rms: f64,
    /// Per leg joint, RMS degrees, worst first.
    pub per_joint: Vec<(String, f64)>,
    /// The system's constant lag at which the error is least, seconds.
    pub best_lag: f64,
    /// At 1.5x tempo: clip period / period of the generated hip (1.5 is exact); `None` when the generated
    /// motion shows no period at that tempo.
    pub tempo_ratio: Option<f64>,
    /// At 1x tempo: relative error of the mean root speed against the clip's stride / period.
    pub speed_error: f64,
    /// For plots, five cycles of the other take: time, then clip and generated angles (degrees) of the hip
    /// and knee coordinates named in [`Self::plotted`].
    pub trace: Vec<[f64; 5]>,
    /// The hip and knee coordinates in [`Self::trace`].
    pub plotted: [String; 2],
    /// The calibration's self-check on cycles it never fitted (each half of the calibration take driven by the
    /// calibration fitted on the other, [`crate::calibration::cross_validate`]); `None` for a given calibration
    /// or a take too short to halve.
    pub held_out: Option<crate::calibration::CrossValidation>,
    /// The feet: slide during the clip's contacts and tremble, against the clip's own
    /// ([`crate::tools::feet`]); `None` for a clip without two feet.
    pub feet: Option<crate::tools::feet::FeetFigures>,
    /// RMS leg error by the phase of the gait cycle the player followed, in ten bins from the clip's frame 0,
    /// degrees: where in the cycle the error is made.
    pub by_phase: [f64; 10],
    /// The clip's cycles against their mean cycle, leg RMS in degrees ([`cycle_floor`]): what no mapping
    /// from a periodic finger follows, since it repeats one cycle where the clip's cycles differ. `None`
    /// without a clip period.
    pub cycle_floor: Option<f64>,
}

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The player could not play the clip.
    #[error("{0}")]
    Player(String),
    /// Calibration on the first take failed.
    #[error("calibration on the player's first take failed: {0}")]
    Calibration(#[from] CalibrationError),
    /// A given calibration is not of the clip evaluated.
    #[error(
        "the calibration of {calibration:?} is not of this clip: {why}; give the calibration of this clip"
    )]
    OtherClip {
        /// The calibration's clip name.
        calibration: String,
        /// What differs.
        why: String,
    },
}

/// Seconds of each take.
const TAKE_SECONDS: f64 = 20.0;

/// The glove processing a game applies before the puppet sees a sample (glove_input's default 1€ filter).
fn processed(mut take: PlayerTake, filter: bool) -> PlayerTake {
    if filter {
        let mut f = glove_data::GloveFilter::new(glove_data::FilterSettings::default());
        for s in &mut take.recording.samples {
            *s = f.apply(s);
        }
    }
    take
}

fn take(
    reference: &Reference,
    kind: PlayerKind,
    settings: &PlayerSettings,
    filter: bool,
) -> Result<PlayerTake, EvalError> {
    match kind {
        PlayerKind::Realistic => play(&reference.clip, &reference.analysis, settings),
        PlayerKind::Ideal => {
            let m = MimicSettings {
                seconds: settings.seconds,
                tempo: glove_data::Script::constant(settings.tempo),
                lag: settings.lag,
                wrist: settings.wrist,
                seed: settings.seed,
                ..Default::default()
            };
            synthesize_mimic(&reference.clip, &reference.analysis, &m).map(|recording| {
                let followed = recording
                    .samples
                    .iter()
                    .map(|s| settings.tempo * s.time - settings.lag)
                    .collect();
                PlayerTake {
                    recording,
                    followed,
                }
            })
        }
    }
    .map(|t| processed(t, filter))
    .map_err(EvalError::Player)
}

/// The leg joints: joints between the pelvis and the effectors near the floor (within 30% of the body's height
/// of the lowest), whose rotation moves by at least 2 degrees in the clip.
fn leg_joints(reference: &Reference) -> Vec<usize> {
    let a = &reference.analysis;
    let sk = &reference.clip.skeleton;
    let pelvis = a.body.pelvis;
    let mut legs = Vec::new();
    for e in a.leg_effectors().into_iter().map(|e| &a.effectors[e]) {
        let mut j = Some(e.joint);
        while let Some(k) = j {
            if k == pelvis {
                break;
            }
            if !legs.contains(&k) {
                legs.push(k);
            }
            j = sk.joints[k].parent;
        }
    }
    let range = |j: usize| {
        let mean = a.basis.mean_rotations[j];
        reference
            .clip
            .frames
            .iter()
            .map(|f| mean.conjugate().mul_quat(f.rotations[j]).rotation_angle())
            .fold(0.0, f64::max)
    };
    legs.retain(|&j| range(j) > 2f64.to_radians());
    legs.sort();
    legs
}

/// How alike the left and right legs' swings must be (their correlation) for a clip to be a hop: a two-footed
/// jump's feet move within a few hundredths of a cycle of each other (CMU 01_01 0.97, RobotExpressive's `Jump`
/// 0.99, the robot hop 1.0). A bound or gallop lands its feet apart (the Fox's run: 0.80, the hind feet 0.07
/// cycle apart), and two fingers follow it: calibrated so, the Fox's run measured 3.16 deg of leg RMS on another
/// take against 18.48 with the wrist (docs/fidelity.md).
pub const HOP_CORRELATION: f64 = 0.9;

/// Whether a clip is a hop (mimicked with the wrist): it has no left and right legs to follow, or they swing
/// together ([`HOP_CORRELATION`]) rather than in turn.
pub fn is_hop(reference: &Reference) -> bool {
    let a = &reference.analysis;
    let Some((l, r)) = crate::tools::player::followed_limbs(a) else {
        return true;
    };
    let fwd = |e: usize| -> Vec<f64> { a.effectors[e].relative.iter().map(|p| p.z).collect() };
    crate::signal::correlation(&fwd(l), &fwd(r)).is_some_and(|c| c > HOP_CORRELATION)
}

/// Drive a controller from a take; the poses and root speeds per sample.
fn drive(cal: &Calibration, take: &PlayerTake) -> (Vec<Pose>, Vec<f64>, Vec<Vec<f64>>) {
    let mut ctl = Controller::new(cal.clone());
    let mut poses = Vec::with_capacity(take.recording.samples.len());
    let mut speeds = Vec::with_capacity(poses.capacity());
    let mut coordinates = Vec::with_capacity(poses.capacity());
    for s in &take.recording.samples {
        let o = ctl.update(s);
        poses.push(o.pose.clone());
        speeds.push(o.speed);
        coordinates.push(o.coordinates.clone());
    }
    (poses, speeds, coordinates)
}

/// How far above the lowest of the index finger's low effectors another still counts as a foot for the plot,
/// as a share of the body's size.
const FOOT_BAND: f64 = 0.05;

/// The hip and knee rotation coordinates of the index finger's leg: of the leg joints on its chain, the first
/// two that move by at least half as much as the most moving one; for each, its coordinate of largest range.
fn hip_and_knee(reference: &Reference, cal: &Calibration, legs: &[usize]) -> [Option<usize>; 2] {
    let a = &reference.analysis;
    // The index finger's leg without a phase shift; else its leg with the least (a quadruped's limbs may all
    // lag the one the finger was matched to by a little), else any leg's.
    let feet: Vec<usize> = a
        .leg_effectors()
        .into_iter()
        .map(|e| a.effectors[e].joint)
        .collect();
    let on_leg = |e: &&crate::calibration::EffectorMatch| {
        feet.contains(&e.joint) && legs.iter().any(|&j| cal.skeleton.is_ancestor(j, e.joint))
    };
    let index = |e: &&crate::calibration::EffectorMatch| {
        cal.drivers[e.driver].signal
            == crate::calibration::DriverSignal::Finger(glove_data::Finger::Index)
    };
    // Of those, a foot: the lowest (a rig's hands may hang within the band of the low effectors, and follow the
    // index finger too), among the lowest the one of least phase shift.
    let index_feet: Vec<&crate::calibration::EffectorMatch> =
        cal.effectors.iter().filter(on_leg).filter(index).collect();
    let height = |joint: usize| {
        a.effectors
            .iter()
            .find(|e| e.joint == joint)
            .map_or(0.0, crate::analysis::EffectorTrack::mean_height)
    };
    let lowest = index_feet
        .iter()
        .map(|e| height(e.joint))
        .fold(f64::INFINITY, f64::min);
    let primary = index_feet
        .iter()
        .copied()
        .filter(|e| height(e.joint) <= lowest + FOOT_BAND * a.body.size)
        .min_by(|a, b| a.delay.total_cmp(&b.delay))
        .or_else(|| cal.effectors.iter().find(on_leg));
    // The joints of that limb alone: not a spine above both fore legs, where a leg that another driver moves
    // hangs too. A foot's own toes (a Character Creator foot ends in five effectors, all of the same finger)
    // keep the leg above them.
    let chain: Vec<usize> = legs
        .iter()
        .copied()
        .filter(|&j| {
            primary.is_some_and(|p| {
                cal.skeleton.is_ancestor(j, p.joint)
                    && !cal.effectors.iter().any(|e| {
                        e.driver != p.driver && on_leg(&e) && cal.skeleton.is_ancestor(j, e.joint)
                    })
            })
        })
        .collect();
    let best_coordinate = |j: usize| {
        (0..a.basis.coordinates.len())
            .filter(|&k| {
                matches!(a.basis.coordinates[k], crate::coordinates::Coordinate::Rotation { joint, .. } if joint == j)
            })
            .map(|k| {
                let c = &a.curves[k];
                let r = c.iter().cloned().fold(f64::MIN, f64::max)
                    - c.iter().cloned().fold(f64::MAX, f64::min);
                (k, r)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))
    };
    let ranges: Vec<(usize, f64)> = chain.iter().filter_map(|&j| best_coordinate(j)).collect();
    let top = ranges.iter().map(|r| r.1).fold(0.0, f64::max);
    let mut picked: Vec<usize> = ranges
        .iter()
        .filter(|r| r.1 >= 0.5 * top)
        .map(|r| r.0)
        .take(2)
        .collect();
    // A foot that turns far more than the leg above it leaves the knee under the half, and an IK rig's foot
    // hangs off the body rather than the leg: the next most moving joint of the chain stands in, then the
    // most moving leg joint that is not a foot, rather than no curve.
    let mut rest: Vec<(usize, f64)> = ranges
        .into_iter()
        .filter(|r| !picked.contains(&r.0))
        .collect();
    rest.sort_by(|x, y| y.1.total_cmp(&x.1));
    // Of those, first the joints above a low effector of the index finger (an IK rig's thigh and shin end in
    // an effector of their own): the same leg, not an arm or the other leg.
    let of_index = |j: usize| {
        index_feet
            .iter()
            .any(|e| e.joint == j || cal.skeleton.is_ancestor(j, e.joint))
    };
    let mut others: Vec<(bool, usize, f64)> = legs
        .iter()
        .filter(|j| !chain.contains(j) && !feet.contains(j))
        .filter_map(|&j| best_coordinate(j).map(|(k, r)| (of_index(j), k, r)))
        .collect();
    others.sort_by(|x, y| y.0.cmp(&x.0).then(y.2.total_cmp(&x.2)));
    let others = others.into_iter().map(|(_, k, r)| (k, r));
    let fill: Vec<usize> = rest.into_iter().chain(others).map(|r| r.0).collect();
    picked.extend(fill.into_iter().take(2 - picked.len()));
    [picked.first().copied(), picked.get(1).copied()]
}

/// Evaluate a reference clip for a player (see the module docs). With `filter`, every take goes through the
/// glove processing a game applies (glove_input's default 1€ filter), as the calibration stage and the
/// puppet see it; without, the raw samples.
///
/// # Errors
/// When the player cannot follow the clip or calibration on the first take fails.
pub fn evaluate(
    reference: &Reference,
    kind: PlayerKind,
    options: &CalibrationOptions,
    filter: bool,
) -> Result<Fidelity, EvalError> {
    evaluate_player(reference, kind, options, filter, &PlayerSettings::default())
}

/// How the simulated player mimics the clip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MimicWith {
    /// With the wrist for a hop ([`is_hop`]), else with the fingers.
    #[default]
    Auto,
    /// With the fingers, walking.
    Fingers,
    /// With the hand bouncing: for a clip that hops although its feet do not swing together (an IK rig whose
    /// feet targets move apart in the air, as RobotExpressive's `Jump`).
    Wrist,
}

/// [`evaluate`] with the player mimicking with what `with` says (fingers or wrist).
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_mimicking(
    reference: &Reference,
    kind: PlayerKind,
    options: &CalibrationOptions,
    filter: bool,
    with: MimicWith,
) -> Result<Fidelity, EvalError> {
    evaluate_with(
        reference,
        kind,
        options,
        filter,
        &PlayerSettings::default(),
        with,
        None,
    )
}

/// [`evaluate`] with a given player (its length and whether it mimics with the wrist are set here): to
/// measure what each of a player's traits costs.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_player(
    reference: &Reference,
    kind: PlayerKind,
    options: &CalibrationOptions,
    filter: bool,
    player: &PlayerSettings,
) -> Result<Fidelity, EvalError> {
    evaluate_with(
        reference,
        kind,
        options,
        filter,
        player,
        MimicWith::Auto,
        None,
    )
}

/// Evaluate a calibration made elsewhere (`puppetry calibrate`, the calibration stage, a profile) for a
/// player: the player's take is driven through `calibration` and compared with the clip, as [`evaluate`] does
/// with the calibration it fits on a first take.
///
/// # Errors
/// A calibration of another clip (other coordinates or skeleton), or a player that cannot follow the clip.
pub fn evaluate_calibration(
    reference: &Reference,
    calibration: &Calibration,
    kind: PlayerKind,
    filter: bool,
    with: MimicWith,
) -> Result<Fidelity, EvalError> {
    let other = |why: String| EvalError::OtherClip {
        calibration: calibration.clip_name.clone(),
        why,
    };
    if calibration.skeleton.joints.len() != reference.clip.skeleton.joints.len() {
        return Err(other(format!(
            "{} joints against the clip's {}",
            calibration.skeleton.joints.len(),
            reference.clip.skeleton.joints.len()
        )));
    }
    if calibration.basis.coordinates != reference.analysis.basis.coordinates {
        return Err(other(
            "its generalized coordinates differ from the clip's".into(),
        ));
    }
    evaluate_with(
        reference,
        kind,
        &CalibrationOptions::default(),
        filter,
        &PlayerSettings::default(),
        with,
        Some(calibration),
    )
}

/// Evaluate with the calibration `given`, or (`None`) one fitted on a first take of the player.
fn evaluate_with(
    reference: &Reference,
    kind: PlayerKind,
    options: &CalibrationOptions,
    filter: bool,
    player: &PlayerSettings,
    with: MimicWith,
    given: Option<&Calibration>,
) -> Result<Fidelity, EvalError> {
    let clip = &reference.clip;
    let wrist = match with {
        MimicWith::Auto => is_hop(reference),
        MimicWith::Fingers => false,
        MimicWith::Wrist => true,
    };
    let player = PlayerSettings {
        seconds: TAKE_SECONDS,
        wrist,
        ..player.clone()
    };
    let (cal, held_out) = match given {
        Some(cal) => (cal.clone(), None),
        None => {
            let first = take(reference, kind, &player, filter)?;
            let cal = calibrate_reference(reference, &first.recording, options)?;
            let check =
                crate::calibration::cross_validate(reference, &first.recording, &cal, options).ok();
            (cal, check)
        }
    };

    // The other take, against the pose followed at each instant, at the best constant lag.
    let other = take(reference, kind, &player.another_take(2, 0.03), filter)?;
    let (poses, speeds, other_coordinates) = drive(&cal, &other);
    let legs = leg_joints(reference);
    let rate = player.rate_hz;
    let cmp = Comparison::new(reference, &poses, &other.followed, &legs, rate);
    let (leg_rms, lag, per_leg) = cmp.best_lag();
    let by_phase = cmp.by_phase(lag);
    let feet = crate::tools::feet::measure(
        reference,
        &poses,
        &speeds,
        &other.followed,
        (cmp.lead, lag),
        (cmp.warm, cmp.end),
        rate,
    );
    let mut per_joint: Vec<(String, f64)> = legs
        .iter()
        .zip(&per_leg)
        .map(|(&j, &e)| (clip.skeleton.joints[j].name.clone(), e))
        .collect();
    per_joint.sort_by(|a, b| b.1.total_cmp(&a.1));
    let speed_error = speed_error(&cal, &speeds, cmp.warm);

    let [hip, knee] = hip_and_knee(reference, &cal, &legs);
    let tempo_ratio = tempo_ratio(reference, kind, &player, filter, &cal, hip, cmp.warm)?;
    let names = [hip, knee].map(|k| {
        k.map_or(String::new(), |k| {
            reference.analysis.basis.coordinates[k].name(&clip.skeleton)
        })
    });
    let trace = cmp.trace(lag, [hip, knee], &other, &other_coordinates);
    let cycle_floor = cycle_floor(reference, &cal, &legs);
    Ok(Fidelity {
        calibration: cal,
        leg_rms,
        per_joint,
        best_lag: (lag as f64 - cmp.lead as f64) / rate,
        tempo_ratio,
        speed_error,
        trace,
        plotted: names,
        by_phase,
        held_out,
        feet,
        cycle_floor,
    })
}

/// The clip's cycles against their mean, over the leg joints: the RMS angle, degrees, between each frame of
/// the clip and the pose of the calibration's mean cycles ([`CoordinateMapping::cycle`]; the rest value for a
/// coordinate without one) at the same clip time, as a perfect clock with the clip's own swing would play
/// them. A loop of one cycle has little (the capture's frame-to-frame jitter, which the mean cycles are
/// smoothed of: about half a degree on the CMU walk); a take whose strides differ has what the phase mapping
/// and the paper's per-bend one alike cannot follow, since both repeat one cycle: the floor under the leg RMS.
///
/// [`CoordinateMapping::cycle`]: crate::calibration::model::CoordinateMapping::cycle
pub fn cycle_floor(reference: &Reference, cal: &Calibration, legs: &[usize]) -> Option<f64> {
    use crate::calibration::model::{CYCLE_SAMPLES, sample_cycle};
    let clip = &reference.clip;
    let period = cal.clip_period;
    let first = clip.frames.first()?;
    if period.is_nan()
        || period <= 0.0
        || legs.is_empty()
        || cal.coordinates.len() != cal.basis.coordinates.len()
    {
        return None;
    }
    let mut values = vec![0.0; cal.coordinates.len()];
    let mut pose = first.clone();
    let (mut total, mut count) = (0.0, 0usize);
    for (i, frame) in clip.frames.iter().enumerate() {
        let at = crate::signal::wrap(i as f64 * clip.frame_time, period) / period;
        for (v, d) in values.iter_mut().zip(&cal.coordinates) {
            *v = if d.cycle.len() == CYCLE_SAMPLES {
                sample_cycle(&d.cycle, at * CYCLE_SAMPLES as f64)
            } else {
                d.rest
            };
        }
        cal.basis.pose(&values, &mut pose);
        for &j in legs {
            let (Some(a), Some(b)) = (frame.rotations.get(j), pose.rotations.get(j)) else {
                continue;
            };
            let e = a.conjugate().mul_quat(*b).rotation_angle();
            total += e * e;
            count += 1;
        }
    }
    (count > 0).then(|| (total / count as f64).sqrt().to_degrees())
}

/// The generated poses of a take against the poses the player followed, over the leg joints.
struct Comparison<'a> {
    reference: &'a Reference,
    poses: &'a [Pose],
    followed: &'a [f64],
    legs: &'a [usize],
    rate: f64,
    /// Samples skipped at the start (two cycles).
    warm: usize,
    /// The generated pose may trail the followed one (filtering, hysteresis) or lead it (the mapping learned
    /// the calibration take's lag): lags from -0.15 s to +0.3 s, as steps behind a lead of 0.15 s.
    lead: usize,
    end: usize,
}

impl<'a> Comparison<'a> {
    fn new(
        reference: &'a Reference,
        poses: &'a [Pose],
        followed: &'a [f64],
        legs: &'a [usize],
        rate: f64,
    ) -> Self {
        let period = reference.analysis.period;
        let lead = (0.15 * rate).round() as usize;
        Comparison {
            reference,
            poses,
            followed,
            legs,
            rate,
            warm: (2.0 * period * rate).ceil() as usize,
            lead,
            end: poses.len().saturating_sub(lead),
        }
    }

    /// Each leg joint's angle to the followed pose at sample `i`, `lag_steps` behind the lead, handed to `f`
    /// with the joint's place in the leg list (no allocation: this runs for every sample at every lag).
    fn each_error(
        &self,
        i: usize,
        lag_steps: usize,
        clip_pose: &mut Pose,
        mut f: impl FnMut(usize, f64),
    ) {
        let c = self.followed[i + self.lead - lag_steps];
        self.reference.clip.sample(c, true, clip_pose);
        let pose = &self.poses[i];
        for (k, &j) in self.legs.iter().enumerate() {
            f(
                k,
                pose.rotations[j]
                    .conjugate()
                    .mul_quat(clip_pose.rotations[j])
                    .rotation_angle(),
            );
        }
    }

    /// The RMS leg error at a lag, degrees, and each joint's into `per_joint`.
    fn error_at(&self, lag_steps: usize, per_joint: &mut [f64], clip_pose: &mut Pose) -> f64 {
        let mut total = 0.0;
        let mut count = 0usize;
        for i in self.warm.max(lag_steps)..self.end {
            self.each_error(i, lag_steps, clip_pose, |k, e| {
                per_joint[k] += e * e;
                total += e * e;
                count += 1;
            });
        }
        let samples = self.end.saturating_sub(self.warm.max(lag_steps)).max(1) as f64;
        for v in per_joint.iter_mut() {
            *v = (*v / samples).sqrt().to_degrees();
        }
        (total / count.max(1) as f64).sqrt().to_degrees()
    }

    /// The lag with the least leg error: its RMS (degrees), its steps behind the lead, and each joint's RMS.
    fn best_lag(&self) -> (f64, usize, Vec<f64>) {
        let mut clip_pose = self.reference.clip.frames[0].clone();
        let mut best = (f64::MAX, 0usize, vec![0.0; self.legs.len()]);
        for lag_steps in 0..=(0.45 * self.rate) as usize {
            let mut per = vec![0.0; self.legs.len()];
            let rms = self.error_at(lag_steps, &mut per, &mut clip_pose);
            if rms < best.0 {
                best = (rms, lag_steps, per);
            }
        }
        best
    }

    /// Where in the cycle the error is made, at a lag: RMS by tenth of the cycle, degrees.
    fn by_phase(&self, lag: usize) -> [f64; 10] {
        let period = self.reference.analysis.period;
        let mut clip_pose = self.reference.clip.frames[0].clone();
        let mut bins = [(0.0, 0usize); 10];
        for i in self.warm.max(lag)..self.end {
            let c = self.followed[i + self.lead - lag];
            let bin = ((c.rem_euclid(period) / period * 10.0) as usize).min(9);
            self.each_error(i, lag, &mut clip_pose, |_, e| {
                bins[bin].0 += e * e;
                bins[bin].1 += 1;
            });
        }
        bins.map(|(sq, n)| (sq / n.max(1) as f64).sqrt().to_degrees())
    }

    /// Five cycles after the warm-up of the plotted hip and knee, clip and generated, degrees: enough to see
    /// the shape, few enough to read.
    fn trace(
        &self,
        lag: usize,
        [hip, knee]: [Option<usize>; 2],
        other: &PlayerTake,
        other_coordinates: &[Vec<f64>],
    ) -> Vec<[f64; 5]> {
        let (clip, period) = (&self.reference.clip, self.reference.analysis.period);
        let shown = (5.0 * period * self.rate).ceil() as usize;
        let first = self.warm.max(lag);
        (first..self.end.min(first + shown))
            .map(|i| {
                let c = self.followed[i + self.lead - lag];
                let value = |k: Option<usize>, generated: bool| {
                    k.map_or(0.0, |k| {
                        if generated {
                            other_coordinates[i][k].to_degrees()
                        } else {
                            let curve = &self.reference.analysis.curves[k];
                            let f = c.rem_euclid(clip.duration()) / clip.frame_time;
                            crate::signal::sample_circular(curve, f).to_degrees()
                        }
                    })
                };
                [
                    other.recording.samples[i].time,
                    value(hip, false),
                    value(hip, true),
                    value(knee, false),
                    value(knee, true),
                ]
            })
            .collect()
    }
}

/// The mean root speed after the warm-up against the clip's stride / period, as a fraction.
fn speed_error(cal: &Calibration, speeds: &[f64], warm: usize) -> f64 {
    let clip_speed = cal.stride_length / cal.clip_period;
    let steady = &speeds[warm.min(speeds.len())..];
    let mean_speed = steady.iter().sum::<f64>() / steady.len().max(1) as f64;
    if clip_speed > 0.0 {
        (mean_speed - clip_speed).abs() / clip_speed
    } else {
        0.0
    }
}

/// The period of the generated hip at 1.5 times the clip's tempo, against the clip's (1.5 is exact; NaN when
/// no period is found). A hop has no index-finger leg: the driven coordinate that moves most stands in for
/// the hip.
fn tempo_ratio(
    reference: &Reference,
    kind: PlayerKind,
    player: &PlayerSettings,
    filter: bool,
    cal: &Calibration,
    hip: Option<usize>,
    warm: usize,
) -> Result<Option<f64>, EvalError> {
    let period = reference.analysis.period;
    let rate = player.rate_hz;
    let fast = take(
        reference,
        kind,
        &PlayerSettings {
            tempo: 1.5,
            seed: 3,
            ..player.clone()
        },
        filter,
    )?;
    let (_, _, fast_coordinates) = drive(cal, &fast);
    let hip_or_any = hip.or_else(|| {
        cal.coordinates
            .iter()
            .enumerate()
            .filter(|(_, d)| d.category == crate::calibration::Category::Full)
            .max_by(|a, b| {
                let r = |d: &crate::calibration::CoordinateMapping| d.clip_range.1 - d.clip_range.0;
                r(a.1).total_cmp(&r(b.1))
            })
            .map(|(k, _)| k)
    });
    Ok(hip_or_any
        .and_then(|k| {
            let x: Vec<f64> = fast_coordinates[warm.min(fast_coordinates.len())..]
                .iter()
                .map(|d| d[k])
                .collect();
            let settings = PeriodSettings {
                max_period: 2.0 * period,
                ..Default::default()
            };
            find_period(&x, 1.0 / rate, &settings, false).map(|p| period / (p.samples / rate))
        })
        .filter(|r| r.is_finite()))
}

impl Fidelity {
    /// The summary lines `puppetry eval` prints.
    pub fn summary(&self, verbose: bool) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "leg RMS {:.2} deg on another take (best system lag {:.3} s)",
            self.leg_rms, self.best_lag
        );
        if verbose {
            for (name, e) in &self.per_joint {
                let _ = writeln!(s, "  {name:<28} {e:.2} deg");
            }
            let bins: Vec<String> = self.by_phase.iter().map(|e| format!("{e:.1}")).collect();
            let _ = writeln!(s, "  by tenth of the cycle: {} deg", bins.join(" "));
        }
        let _ = match self.tempo_ratio {
            Some(r) => writeln!(
                s,
                "tempo 1.5x: period ratio {r:.3} ({:+.1}% off 1.5)",
                100.0 * (r / 1.5 - 1.0)
            ),
            None => writeln!(
                s,
                "tempo 1.5x: no period found in the generated motion (the character does not cycle at 1.5x)"
            ),
        };
        let _ = writeln!(s, "root speed error {:.1}%", 100.0 * self.speed_error);
        if let Some(f) = self.cycle_floor {
            let _ = writeln!(
                s,
                "the clip's own cycles differ from their mean by {f:.2} deg (leg RMS): the floor of a mapping that repeats one cycle"
            );
        }
        if let Some(line) = self.calibration.mapping_choice() {
            let _ = writeln!(s, "{line}");
        }
        if verbose {
            for d in &self.calibration.coordinates {
                if let Some((b, p)) = d.held_out
                    && matches!(d.kind, crate::coordinates::Coordinate::Rotation { .. })
                {
                    let name = d.kind.name(&self.calibration.skeleton);
                    let _ = writeln!(s, "  {name:<28} per bend {b:.2}, by phase {p:.2} deg");
                }
            }
        }
        if let Some(h) = &self.held_out {
            let _ = writeln!(
                s,
                "self-check: {:.2} deg on cycles it never fitted (each half of the calibration take from a fit on the other; {:.2} deg in sample)",
                h.held_out_degrees, h.in_sample_degrees
            );
        }
        if let Some(f) = &self.feet {
            let _ = writeln!(
                s,
                "feet: slide during contacts {:.2} of the body's speed (the clip {:.2}); tremble {:.2}% of the body's height (the clip {:.2}%)",
                f.slide,
                f.clip_slide,
                100.0 * f.tremble,
                100.0 * f.clip_tremble
            );
        }
        s
    }
}
