use crate::{CalibrationAsset, ClipLibrary};
use bevy::prelude::*;
use glove_device::BendRange;
use glove_device::GloveSample;
use glove_input::GloveId;
use puppetry_core::blend::{BlendController, BlendRole};
use puppetry_core::{Calibration, Clip, ControlOutput};
use std::path::PathBuf;
use std::sync::Arc;

/// Which glove drives a puppet.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Reflect)]
#[reflect(Debug, Default, PartialEq)]
pub enum PuppetGlove {
    /// The first connected glove.
    #[default]
    Any,
    /// A glove entity.
    Entity(Entity),
    /// A glove by its identity (resolved when it connects).
    Id(GloveId),
}

/// A character puppeteered by a glove. Put it on the root of the character's hierarchy: its descendants with a
/// `Name` matching the clip's joint names are the joints it drives.
///
/// A puppet has one reference clip ([`Self::clip`]), or several of one character ([`Puppet::with_gait`],
/// [`Puppet::with_hop`]): the stage calibrates them in turn, the profile keeps them all, and under control
/// they are blended, gaits by the fingers' cadence (a run when the fingers go faster) and a hop clip while
/// the wrist signals a hop.
#[derive(Component, Clone, Reflect)]
#[require(LocomotionIntent, PuppetMode)]
#[reflect(Component, from_reflect = false)]
pub struct Puppet {
    /// The reference clip (load it with `puppetry_core::load_bvh` or `load_gltf_clip`). Not reflected: a clip
    /// is the core's data, without Bevy.
    #[reflect(ignore)]
    pub clip: Arc<Clip>,
    /// Further clips of the same skeleton, calibrated after [`Self::clip`] in the same stage and blended with
    /// it under control. Not reflected, as [`Self::clip`].
    #[reflect(ignore)]
    pub more_clips: Vec<BlendClip>,
    /// The glove that drives it.
    pub glove: PuppetGlove,
    /// A saved calibration or player profile to start with: the stage is skipped for every clip it has a
    /// calibration of (by clip name), and its bend range, if any, is given to the glove.
    pub calibration: Option<Handle<CalibrationAsset>>,
    /// Where the accepted calibrations are saved (`None`: not saved): a player profile (every clip's
    /// calibration and the bend range, [`puppetry_core::Profile`]) when there is more than one clip or a bend
    /// range, else the one calibration. Naming it `NAME.profile.ron` keeps the two apart. A puppet with a
    /// profile to save whose loaded calibration has no bend range measures one first ("open your hand", "make a
    /// fist"; see [`PuppetrySettings::bend_range_seconds`]).
    pub profile: Option<PathBuf>,
    /// Metres per clip unit, for [`LocomotionIntent::speed`] (CMU BVH: 0.0564; Fox: 0.01).
    pub metres_per_unit: f32,
    /// Scale from clip units to the joint `Transform`s' units (1 for a glTF character; the scale given to
    /// [`crate::spawn_skeleton`] for a BVH skeleton).
    pub joint_units: f32,
    /// Where [`Self::clip`] comes from when it is an asset ([`Puppet::from_asset`]): the puppet waits for it
    /// (and for the other clips that are assets), and starts again (in the calibration stage) when a file
    /// changes on disk.
    pub clip_source: Option<ClipSource>,
    /// Whether every clip that is an asset holds its loaded clip (always, without one).
    pub(crate) clip_ready: bool,
}

/// A further clip of a puppet ([`Puppet::more_clips`]) and what it is for in the blend.
#[derive(Clone)]
pub struct BlendClip {
    /// The clip (prepared as [`Puppet::new`] prepares one; empty until its asset has loaded).
    pub clip: Arc<Clip>,
    /// A gait, blended by cadence, or a hop.
    pub role: BlendRole,
    /// Where the clip comes from when it is an asset ([`Puppet::with_gait_asset`], [`Puppet::with_hop_asset`]).
    pub source: Option<ClipSource>,
}

/// A reference clip as an asset: a [`ClipLibrary`] and the name of one of its clips (`None`: the first).
#[derive(Clone, Debug, Reflect)]
pub struct ClipSource {
    /// The file's clips.
    pub library: Handle<ClipLibrary>,
    /// Which clip.
    pub clip: Option<String>,
}

impl Puppet {
    /// A puppet for a clip, driven by the first connected glove, to be calibrated on screen. A clip that does
    /// not loop (a motion-capture take) is replaced by its best loop of whole cycles
    /// ([`puppetry_core::prepare_reference`]), so the stage shows the loop the calibration is made for; a clip
    /// that cannot be prepared is kept, and the stage reports why it cannot calibrate.
    pub fn new(clip: Arc<Clip>) -> Self {
        Puppet::with_clip(prepared(clip))
    }

    /// A puppet of `clip` as given, with the defaults of [`Puppet::new`].
    fn with_clip(clip: Arc<Clip>) -> Self {
        Puppet {
            clip,
            more_clips: Vec::new(),
            glove: PuppetGlove::Any,
            calibration: None,
            profile: None,
            metres_per_unit: 1.0,
            joint_units: 1.0,
            clip_source: None,
            clip_ready: true,
        }
    }

    /// A puppet whose reference clip is the clip `clip` (`None`: the first) of an asset, once it has loaded; it
    /// waits until then (its joints are bound and its stage started with the clip), reports a failed load as
    /// [`crate::CalibrationFailed`], and starts again when the asset changes (hot reload).
    pub fn from_asset(library: Handle<ClipLibrary>, clip: Option<&str>) -> Self {
        Puppet {
            clip_source: Some(ClipSource {
                library,
                clip: clip.map(str::to_owned),
            }),
            clip_ready: false,
            ..Puppet::with_clip(Arc::new(empty_clip()))
        }
    }

    /// Add a gait clip that is an asset (the clip `clip` of `library`, `None`: the first), as
    /// [`Puppet::with_gait`]: the puppet waits until every one of its clip assets has loaded, and starts over
    /// when any of them changes.
    #[must_use]
    pub fn with_gait_asset(self, library: Handle<ClipLibrary>, clip: Option<&str>) -> Self {
        self.with_asset(library, clip, BlendRole::Gait)
    }

    /// Add a hop clip that is an asset, as [`Puppet::with_hop`] and [`Puppet::with_gait_asset`].
    #[must_use]
    pub fn with_hop_asset(self, library: Handle<ClipLibrary>, clip: Option<&str>) -> Self {
        self.with_asset(library, clip, BlendRole::Hop)
    }

    fn with_asset(
        mut self,
        library: Handle<ClipLibrary>,
        clip: Option<&str>,
        role: BlendRole,
    ) -> Self {
        self.more_clips.push(BlendClip {
            clip: Arc::new(empty_clip()),
            role,
            source: Some(ClipSource {
                library,
                clip: clip.map(str::to_owned),
            }),
        });
        self.clip_ready = false;
        self
    }

    /// Where each clip that is an asset comes from: `(i, source)` for reference clip `i` ([`Self::clip_at`]).
    pub fn clip_sources(&self) -> impl Iterator<Item = (usize, &ClipSource)> {
        self.clip_source.iter().map(|s| (0, s)).chain(
            self.more_clips
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.source.as_ref().map(|s| (i + 1, s))),
        )
    }

    /// Add a gait clip of the same character (a run beside a walk): calibrated after the clips before it, and
    /// blended with the other gaits by how close the live finger cadence and amplitude are to its mimicry's.
    #[must_use]
    pub fn with_gait(mut self, clip: Arc<Clip>) -> Self {
        self.more_clips.push(BlendClip {
            clip: prepared(clip),
            role: BlendRole::Gait,
            source: None,
        });
        self
    }

    /// Add a hop clip of the same character: calibrated after the clips before it (mimicked with the hand
    /// bouncing), and shown while the wrist is raised past the hop threshold.
    #[must_use]
    pub fn with_hop(mut self, clip: Arc<Clip>) -> Self {
        self.more_clips.push(BlendClip {
            clip: prepared(clip),
            role: BlendRole::Hop,
            source: None,
        });
        self
    }

    /// How many reference clips it has ([`Self::clip`] and [`Self::more_clips`]).
    pub fn clip_count(&self) -> usize {
        1 + self.more_clips.len()
    }

    /// Reference clip `i` (0 is [`Self::clip`]) and its role.
    pub fn clip_at(&self, i: usize) -> Option<(&Arc<Clip>, BlendRole)> {
        if i == 0 {
            Some((&self.clip, BlendRole::Gait))
        } else {
            self.more_clips.get(i - 1).map(|c| (&c.clip, c.role))
        }
    }

    /// Replace reference clip `i` ([`Self::clip_at`]), prepared as [`Puppet::new`] prepares one.
    pub(crate) fn set_clip(&mut self, i: usize, clip: Arc<Clip>) {
        if i == 0 {
            self.clip = prepared(clip);
        } else if let Some(c) = self.more_clips.get_mut(i - 1) {
            c.clip = prepared(clip);
        }
    }
}

/// The clip an asset clip holds until it has loaded.
fn empty_clip() -> Clip {
    Clip {
        name: String::new(),
        skeleton: puppetry_core::Skeleton {
            joints: Vec::new(),
            parent_frame: None,
        },
        frame_time: 1.0 / 30.0,
        frames: Vec::new(),
        raw_channels: None,
    }
}

/// A clip that does not loop (a motion-capture take) replaced by its best loop of whole cycles
/// ([`puppetry_core::prepare_reference`]); a clip that loops, or cannot be prepared, as it is.
fn prepared(clip: Arc<Clip>) -> Arc<Clip> {
    match puppetry_core::prepare_reference((*clip).clone(), Default::default(), &Default::default())
    {
        Ok(r) if !r.cut.unchanged || !r.notes.is_empty() => Arc::new(r.clip),
        _ => clip,
    }
}

/// What the puppet asks of the game's character controller this frame.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq)]
pub struct LocomotionIntent {
    /// Forward speed, metres per second (stride / current finger cycle; 0 when the fingers stop).
    pub speed: f32,
    /// Turn rate, radians per second, positive to the left (from the wrist's yaw).
    pub turn_rate: f32,
    /// Wrist rise above its calibration height when it signals a hop, metres (0 otherwise).
    pub hop: f32,
    /// Whether the fingers are cycling.
    pub moving: bool,
    /// Whether the glove is connected and sending.
    pub glove_active: bool,
}

/// A calibration-stage step.
#[derive(Clone, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq)]
pub enum StageStep {
    /// Measuring the bend range: the player holds the hand open (fingers straight); seconds left.
    OpenHand(f32),
    /// Measuring the bend range: the player makes a fist; seconds left.
    Fist(f32),
    /// The clip loops; recording starts when this reaches zero, seconds.
    Countdown(f32),
    /// Recording the mimicry: seconds recorded so far.
    Recording(f32),
    /// The recording is being fitted, off the frame (on the `AsyncComputeTaskPool`); the clip keeps looping.
    Fitting,
    /// Calibration failed with this message; waiting for [`PuppetCommand::Retry`].
    Failed(String),
    /// Calibration succeeded; waiting for [`PuppetCommand::Accept`] (or accepted automatically).
    Review(String),
}

/// Where a puppet is: in the calibration stage or under control.
///
/// Reflected as one opaque value: its stage and controller are the core's data, without Bevy.
#[derive(Component, Default, Clone, Reflect)]
#[reflect(opaque, Component, Default)]
pub enum PuppetMode {
    /// Waiting for its joints, glove or saved calibration.
    #[default]
    Starting,
    /// The calibration stage.
    Calibrating(Box<Stage>),
    /// Live control.
    Controlling(Box<Control>),
}

impl PuppetMode {
    /// The player's bend range the puppet knows (measured in the stage or loaded with the profile).
    pub fn bend_range(&self) -> Option<BendRange> {
        match self {
            PuppetMode::Starting => None,
            PuppetMode::Calibrating(s) => s.bend_range,
            PuppetMode::Controlling(c) => c.bend_range,
        }
    }
}

/// The calibration stage of one puppet.
#[derive(Clone)]
pub struct Stage {
    /// The current step.
    pub step: StageStep,
    /// Seconds since the clip started looping (clip time is this modulo its duration).
    pub clip_time: f64,
    /// Samples recorded, timed on the clip's clock: a sample at time t saw clip time t mod its duration (the
    /// glove recording format's convention).
    pub recording: Vec<GloveSample>,
    /// The glove clock at the start of recording.
    pub(crate) record_origin: Option<f64>,
    /// The calibration awaiting acceptance.
    pub(crate) pending: Option<Calibration>,
    /// The clip's gait period, seconds.
    pub(crate) period: f64,
    /// Clip time at which recording started.
    pub(crate) record_start: f64,
    /// Whether the clip has started advancing (it shows frame 0 in the stage's first frame).
    pub(crate) running: bool,
    /// Which of the puppet's clips this stage calibrates (0: [`Puppet::clip`]).
    pub clip_index: usize,
    /// The calibrations accepted earlier in this stage, one per clip before [`Self::clip_index`] (or loaded
    /// from the profile).
    pub(crate) accepted: Vec<Option<Calibration>>,
    /// The bend range measured in this stage or loaded from the profile.
    pub bend_range: Option<BendRange>,
    /// The bend-range measurement's extremes so far.
    pub(crate) bend_recorder: glove_device::BendRangeRecorder,
    /// The clip's pose this frame (a reused buffer).
    pub(crate) pose: puppetry_core::Pose,
    /// The clip's mean horizontal root position, where the looping clip is shown (in place).
    pub(crate) root_xz: [f64; 2],
    /// The puppet's glove over the last few seconds, for the stage's live trace.
    pub trace: FingerTrace,
}

/// One point of a [`FingerTrace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Clip time of the sample, seconds (the stage's clock: the newest sample of a frame is that frame's clip
    /// time, earlier ones of the same frame are placed back by their own timestamps).
    pub time: f64,
    /// Index finger bend, 0..1.
    pub index: f32,
    /// Middle finger bend, 0..1.
    pub middle: f32,
    /// Wrist height, metres (`None` when the wrist was not tracked).
    pub wrist_height: Option<f32>,
}

/// The glove's recent fingers and wrist height, on the calibration stage's clock: what the stage shows live
/// beside the looping clip, so the player sees whether the fingers follow it. Keeps the last `window` seconds
/// in a buffer allocated once.
#[derive(Clone, Debug)]
pub struct FingerTrace {
    points: std::collections::VecDeque<TracePoint>,
    window: f64,
}

impl FingerTrace {
    /// An empty trace keeping `window` seconds.
    pub fn new(window: f64) -> Self {
        FingerTrace {
            // Up to 240 samples a second.
            points: std::collections::VecDeque::with_capacity((window * 240.0).ceil() as usize + 1),
            window,
        }
    }

    /// Seconds kept.
    pub fn window(&self) -> f64 {
        self.window
    }

    /// Add a sample at clip time `time`, and forget what is older than the window before it.
    pub fn push(&mut self, time: f64, sample: &GloveSample) {
        self.points.push_back(TracePoint {
            time,
            index: sample.bends[glove_device::Finger::Index as usize],
            middle: sample.bends[glove_device::Finger::Middle as usize],
            wrist_height: sample.wrist.map(|w| w.position[1]),
        });
        while self
            .points
            .front()
            .is_some_and(|p| p.time < time - self.window)
        {
            self.points.pop_front();
        }
    }

    /// The points, oldest first.
    pub fn points(&self) -> impl ExactSizeIterator<Item = &TracePoint> {
        self.points.iter()
    }
}

impl Stage {
    /// The calibration awaiting acceptance, if the last recording calibrated.
    pub fn pending(&self) -> Option<&Calibration> {
        self.pending.as_ref()
    }

    /// The clip's gait period, seconds.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The calibrations accepted so far, by clip index (`None`: not yet).
    pub fn accepted(&self) -> &[Option<Calibration>] {
        &self.accepted
    }

    /// A stage starting at `step` for clip `clip_index` of a puppet, whose clip is `clip`.
    pub(crate) fn for_clip(step: StageStep, clip: &Clip, clip_index: usize) -> Self {
        let period = puppetry_core::analysis::analyse_clip(clip, &Default::default())
            .map_or(clip.duration(), |a| a.period);
        let root = clip.mean_translation(0);
        let root_xz = [root[0], root[2]];
        Stage {
            root_xz,
            step,
            clip_index,
            accepted: Vec::new(),
            bend_range: None,
            bend_recorder: Default::default(),
            clip_time: 0.0,
            recording: Vec::new(),
            record_origin: None,
            pending: None,
            period,
            record_start: 0.0,
            running: false,
            pose: puppetry_core::Pose {
                translations: Vec::new(),
                rotations: Vec::new(),
            },
            // Two gait cycles, at least 3 s and at most 8 s.
            trace: FingerTrace::new((2.0 * period).clamp(3.0, 8.0)),
        }
    }
}

/// The fit of a puppet's recording, running on the `AsyncComputeTaskPool` while its stage shows
/// [`StageStep::Fitting`]. Dropping it (a retry, a despawn) cancels the fit.
#[derive(Component)]
pub(crate) struct CalibrationFit(pub(crate) bevy::tasks::Task<FitResult>);

/// What a fit gives.
pub(crate) type FitResult = Result<puppetry_core::Calibration, puppetry_core::CalibrationError>;

/// Live control of one puppet.
#[derive(Clone)]
pub struct Control {
    /// The controller: the puppet's clips blended (one clip: that clip's controller alone).
    pub controller: BlendController,
    /// The player's bend range, given to the puppet's glove.
    pub bend_range: Option<BendRange>,
    /// The glove's last sample.
    pub(crate) last: Option<GloveSample>,
    /// App time of the last new sample.
    pub(crate) last_seen: f64,
}

impl Control {
    /// The controller's latest output.
    pub fn output(&self) -> &ControlOutput {
        self.controller.output()
    }
}

/// The joint entities of a puppet, by skeleton joint index.
#[derive(Component, Debug, Default, Clone, Reflect)]
#[reflect(Component, Default, Debug)]
pub struct PuppetJoints(pub Vec<Option<Entity>>);

/// Settings of the calibration stage.
#[derive(Resource, Clone, Debug, Reflect)]
#[reflect(Resource, Debug, Default)]
pub struct PuppetrySettings {
    /// Seconds of the clip looping before recording starts.
    pub countdown: f32,
    /// Gait cycles of mimicry to record.
    pub record_cycles: f32,
    /// Accept a successful calibration without waiting for [`PuppetCommand::Accept`].
    pub auto_accept: bool,
    /// With no new glove sample for this long, the puppet settles to rest, seconds.
    pub glove_timeout: f32,
    /// Seconds of each bend-range step ("open your hand", "make a fist") a puppet with a profile to save runs
    /// before its first calibration when it has no bend range yet (0: never measure).
    pub bend_range_seconds: f32,
    /// Fit the mapping on the `AsyncComputeTaskPool`, so that frames keep coming while it runs (the default).
    /// Off: fit within the frame that ends the recording, as a headless run that must give the same result
    /// every time wants.
    pub fit_off_frame: bool,
    /// Hold each foot where it landed while the clip's foot is on the ground (two-bone IK on the leg, in the
    /// controller: the pose written to the joints has it the same frame). `None`: as each calibration's
    /// `ControlSettings::plant_feet` says (off unless calibrated with it).
    pub plant_feet: Option<bool>,
}

impl Default for PuppetrySettings {
    fn default() -> Self {
        PuppetrySettings {
            countdown: 3.0,
            record_cycles: 8.0,
            auto_accept: false,
            glove_timeout: 0.25,
            bend_range_seconds: 1.5,
            fit_off_frame: true,
            plant_feet: None,
        }
    }
}

/// The calibration stage started (or restarted) a clip of a puppet: the clip loops and the player is to mimic
/// it. Written again for each of a puppet's clips.
#[derive(Message, Clone, Debug, Reflect)]
#[reflect(Debug)]
pub struct CalibrationStarted {
    /// The puppet.
    pub puppet: Entity,
    /// The name of the clip to mimic now.
    pub clip: String,
}

/// Calibration of one clip succeeded; `report` is the plain-words report.
#[derive(Message, Clone, Debug, Reflect)]
#[reflect(Debug)]
pub struct CalibrationFinished {
    /// The puppet.
    pub puppet: Entity,
    /// The clip calibrated.
    pub clip: String,
    /// The report.
    pub report: String,
    /// RMS error of the mapping on the calibration recording, degrees.
    pub quality_degrees: f64,
}

/// Calibration failed; `error` says what was wrong and what to do.
#[derive(Message, Clone, Debug, Reflect)]
#[reflect(Debug)]
pub struct CalibrationFailed {
    /// The puppet.
    pub puppet: Entity,
    /// The message.
    pub error: String,
}

/// What the player decides in the calibration stage (buttons in the UI, keys, or glove buttons).
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq, Reflect)]
#[reflect(Debug, PartialEq)]
pub enum PuppetCommand {
    /// Accept the calibration: save the profile and start control.
    Accept(Entity),
    /// Record again.
    Retry(Entity),
    /// Go back to the calibration stage from control.
    Recalibrate(Entity),
}
