use crate::{GloveId, GloveSource, RawGloveEvent};
use bevy::input::keyboard::KeyCode;
use bevy::input::mouse::AccumulatedMouseMotion;
use bevy::prelude::*;
use crossbeam_channel::Receiver;
use glove_device::transport::DeviceEvent;
use glove_device::{
    Buttons, GloveSample, Recording, RecordingError, Replayer, SyntheticGlove, SyntheticSettings,
    VirtualGlove, WristPose,
};
use std::path::PathBuf;

/// Anything that hands out [`DeviceEvent`]s on a channel from a background thread: the P5 service, the network
/// source, or a game's own.
pub trait ThreadedSource: Send + Sync + 'static {
    /// The channel, drained without blocking each frame.
    fn events(&self) -> &Receiver<DeviceEvent>;
}

impl ThreadedSource for glove_device::P5Service {
    fn events(&self) -> &Receiver<DeviceEvent> {
        glove_device::P5Service::events(self)
    }
}

impl ThreadedSource for glove_device::NetworkSource {
    fn events(&self) -> &Receiver<DeviceEvent> {
        glove_device::NetworkSource::events(self)
    }
}

#[cfg(feature = "serial")]
impl ThreadedSource for glove_device::serial::SerialService {
    fn events(&self) -> &Receiver<DeviceEvent> {
        glove_device::serial::SerialService::events(self)
    }
}

impl ThreadedSource for Receiver<DeviceEvent> {
    fn events(&self) -> &Receiver<DeviceEvent> {
        self
    }
}

/// The threaded sources the backend drains every frame. Add your own with [`ThreadedSources::add`].
///
/// Reflected for inspectors by name only: its receivers are not data.
#[derive(Resource, Default, Reflect)]
#[reflect(Resource, Default)]
pub struct ThreadedSources {
    #[reflect(ignore)]
    sources: Vec<(GloveSource, Box<dyn ThreadedSource>)>,
}

impl ThreadedSources {
    /// Drain `events` every frame; its gloves get ids of `source`.
    pub fn add(&mut self, source: GloveSource, events: impl ThreadedSource) {
        self.sources.push((source, Box::new(events)));
    }

    /// Number of sources.
    pub fn len(&self) -> usize {
        self.sources.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }
}

pub(crate) fn drain_threaded_sources(
    sources: Res<ThreadedSources>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    for (source, channel) in &sources.sources {
        for event in channel.events().try_iter() {
            let id = |slot| GloveId {
                source: *source,
                slot,
            };
            match event {
                DeviceEvent::Connected { slot, info } => {
                    info!("{} connected ({})", id(slot), info.path);
                    if !info.defaults_used.is_empty() {
                        warn!(
                            "{} did not answer {}; using defaults",
                            id(slot),
                            info.defaults_used.join(", ")
                        );
                    }
                    raw.write(RawGloveEvent::Connected {
                        id: id(slot),
                        description: info.path,
                    });
                }
                DeviceEvent::Disconnected { slot, reason } => {
                    raw.write(RawGloveEvent::Disconnected {
                        id: id(slot),
                        reason,
                    });
                }
                DeviceEvent::Sample { slot, sample } => {
                    raw.write(RawGloveEvent::Sample {
                        id: id(slot),
                        sample,
                    });
                }
                DeviceEvent::BadReport { slot, error } => {
                    debug!("{}: bad report skipped: {error}", id(slot));
                    raw.write(RawGloveEvent::BadReport {
                        id: id(slot),
                        error,
                    });
                }
                DeviceEvent::OpenFailed { path, error } => match error.hint() {
                    Some(hint) => warn!("found a glove at {path} but {error}; {hint}"),
                    None => warn!("found a glove at {path} but {error}"),
                },
                DeviceEvent::BackendFailed { error } => debug!("glove backend: {error}"),
            }
        }
    }
}

/// How to replay a recording as a glove.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayConfig {
    /// The recording.
    pub path: PathBuf,
    /// Start again at the end.
    pub looping: bool,
    /// At the recording's own pace (`true`), or one sample per frame (`false`).
    pub real_time: bool,
}

impl ReplayConfig {
    /// Replay `path` at real time, once.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        ReplayConfig {
            path: path.into(),
            looping: false,
            real_time: true,
        }
    }
}

/// A recording being replayed (glove `Replay` 0), paced by `Time`: a file ([`ReplaySource::load`]), a bot's
/// mimicry during a calibration, or a saved trial replayed on its own clock
/// ([`ReplaySource::on_recorded_clock`]).
///
/// Its clock starts when the resource is inserted; insert a new one to start over. Reflected without its
/// replayer (the recording being played), and not as a reflected resource: it cannot be made from reflected
/// data.
#[derive(Resource, Reflect)]
#[reflect(from_reflect = false)]
pub struct ReplaySource {
    #[reflect(ignore)]
    replayer: Replayer,
    real_time: bool,
    stay_connected: bool,
    started: bool,
    ended: bool,
    elapsed: f64,
}

impl ReplaySource {
    /// The glove a replay appears as.
    pub const ID: GloveId = GloveId {
        source: GloveSource::Replay,
        slot: 0,
    };

    /// Load a recording.
    ///
    /// # Errors
    /// When the file is missing or not a valid recording.
    pub fn load(config: &ReplayConfig) -> Result<Self, RecordingError> {
        let rec = Recording::load(&config.path)?;
        Ok(Self::from_recording(rec, config.looping, config.real_time))
    }

    /// Replay a recording already in memory.
    pub fn from_recording(recording: Recording, looping: bool, real_time: bool) -> Self {
        ReplaySource {
            replayer: Replayer::new(recording, looping),
            real_time,
            stay_connected: false,
            started: false,
            ended: false,
            elapsed: 0.0,
        }
    }

    /// Hand out each sample when the replay's clock reaches its time stamp, keeping the stamp (a saved trial
    /// replays on the trial's clock, to the frame), instead of starting at the first sample.
    #[must_use]
    pub fn on_recorded_clock(mut self) -> Self {
        self.replayer = self.replayer.on_recorded_clock();
        self
    }

    /// Keep the glove connected after the last sample (holding it), instead of disconnecting it: a trial's
    /// replay ends with the trial, not with a lost glove.
    #[must_use]
    pub fn staying_connected(mut self) -> Self {
        self.stay_connected = true;
        self
    }

    /// Seconds of replay so far.
    pub fn elapsed(&self) -> f64 {
        self.elapsed
    }
}

pub(crate) fn tick_replay(
    time: Res<Time>,
    source: Option<ResMut<ReplaySource>>,
    mut raw: MessageWriter<RawGloveEvent>,
    mut connected: Local<bool>,
) {
    let Some(mut src) = source else {
        disconnect_removed(&mut connected, ReplaySource::ID, &mut raw);
        return;
    };
    if src.ended {
        return;
    }
    if !src.started {
        src.started = true;
        *connected = true;
        raw.write(RawGloveEvent::Connected {
            id: ReplaySource::ID,
            description: "recording".into(),
        });
    }
    if src.real_time {
        src.elapsed += time.delta_secs_f64();
        let elapsed = src.elapsed;
        while let Some(sample) = src.replayer.next_due(elapsed) {
            raw.write(RawGloveEvent::Sample {
                id: ReplaySource::ID,
                sample,
            });
        }
    } else if let Some(sample) = src.replayer.next_sample() {
        raw.write(RawGloveEvent::Sample {
            id: ReplaySource::ID,
            sample,
        });
    }
    if src.replayer.finished() && !src.stay_connected {
        src.ended = true;
        *connected = false;
        raw.write(RawGloveEvent::Disconnected {
            id: ReplaySource::ID,
            reason: "end of recording".into(),
        });
    }
}

/// A source resource that announced its glove and is gone (the app removed it: a game's bot stops playing, a
/// replay is taken away): its glove disconnects, once, as an unplugged one does.
fn disconnect_removed(connected: &mut bool, id: GloveId, raw: &mut MessageWriter<RawGloveEvent>) {
    if std::mem::take(connected) {
        raw.write(RawGloveEvent::Disconnected {
            id,
            reason: "the source was stopped".into(),
        });
    }
}

/// What the game asks of a [`BotGloveSource`] this frame: how fast the fingers go round their cycle, where the
/// wrist is, which buttons are down. Set it before [`crate::GloveInputSystems::Backend`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BotSteer {
    /// Cycles of the mimicry per cycle of the clip (1 is the clip's tempo; 0 holds the fingers still).
    pub tempo: f64,
    /// The wrist's pose (turned to steer, raised to hop), or `None` for a glove without a tracker.
    pub wrist: Option<WristPose>,
    /// Buttons held.
    pub buttons: Buttons,
}

impl Default for BotSteer {
    fn default() -> Self {
        BotSteer {
            tempo: 1.0,
            wrist: None,
            buttons: Buttons::default(),
        }
    }
}

/// A simulated player (glove `Bot` 0): it loops whole cycles of a recording of someone mimicking a clip
/// ([`glove_device::CycleWindow`]), one sample per frame stamped mid-frame and written as a recording keeps it
/// (so a saved trial replays exactly), with the wrist and buttons the game sets in [`BotGloveSource::steer`].
///
/// Used by the games' glove bot, by benchmarks and by tests; its clock starts when the resource is inserted.
#[derive(Resource, Reflect)]
#[reflect(from_reflect = false)]
pub struct BotGloveSource {
    #[reflect(ignore)]
    replayer: Replayer,
    #[reflect(ignore)]
    window: glove_device::CycleWindow,
    /// What the game asks of the bot this frame.
    #[reflect(ignore)]
    pub steer: BotSteer,
    phase: f64,
    clock: f64,
    announced: bool,
}

impl BotGloveSource {
    /// The glove the bot appears as.
    pub const ID: GloveId = GloveId {
        source: GloveSource::Bot,
        slot: 0,
    };

    /// A bot that plays `mimicry`, a recording of mimicking a clip whose cycle takes `period` seconds.
    pub fn new(mimicry: Recording, period: f64) -> Self {
        let window = glove_device::CycleWindow::whole_cycles(mimicry.duration(), period);
        BotGloveSource {
            replayer: Replayer::new(mimicry, true),
            window,
            steer: BotSteer::default(),
            phase: 0.0,
            clock: 0.0,
            announced: false,
        }
    }

    /// Seconds since the bot started (the clock of its samples).
    pub fn clock(&self) -> f64 {
        self.clock
    }
}

pub(crate) fn tick_bot(
    time: Res<Time>,
    source: Option<ResMut<BotGloveSource>>,
    mut raw: MessageWriter<RawGloveEvent>,
    mut connected: Local<bool>,
) {
    let Some(mut bot) = source else {
        disconnect_removed(&mut connected, BotGloveSource::ID, &mut raw);
        return;
    };
    let dt = time.delta_secs_f64();
    bot.clock += dt;
    if !bot.announced {
        bot.announced = true;
        *connected = true;
        raw.write(RawGloveEvent::Connected {
            id: BotGloveSource::ID,
            description: "glove bot".into(),
        });
    }
    bot.phase += dt * bot.steer.tempo;
    let Some(cycle) = bot.replayer.cycle_sample(bot.window, bot.phase) else {
        return;
    };
    let mut sample = GloveSample::from_bends(bot.clock - 0.5 * dt, cycle.bends);
    sample.wrist = bot.steer.wrist;
    sample.buttons = bot.steer.buttons;
    raw.write(RawGloveEvent::Sample {
        id: BotGloveSource::ID,
        sample: glove_device::recording::as_written(&sample),
    });
}

/// Synthetic gloves (`Synthetic` 0, 1, ...), paced by `Time`.
#[derive(Resource, Default, Reflect)]
#[reflect(Resource, Default)]
pub struct SyntheticSources {
    #[reflect(ignore)]
    gloves: Vec<(SyntheticGlove, bool)>,
    elapsed: f64,
}

impl SyntheticSources {
    /// Gloves from settings.
    pub fn new(settings: &[SyntheticSettings]) -> Self {
        SyntheticSources {
            gloves: settings
                .iter()
                .map(|s| (SyntheticGlove::new(s.clone()), false))
                .collect(),
            elapsed: 0.0,
        }
    }

    /// Add a glove; returns its slot.
    pub fn add(&mut self, settings: SyntheticSettings) -> u32 {
        self.gloves.push((SyntheticGlove::new(settings), false));
        (self.gloves.len() - 1) as u32
    }

    /// Replace a glove's settings (e.g. a bot changing tempo), keeping its phase continuous is not attempted:
    /// the new glove starts at the current time.
    pub fn glove_mut(&mut self, slot: u32) -> Option<&mut SyntheticGlove> {
        self.gloves.get_mut(slot as usize).map(|(g, _)| g)
    }
}

pub(crate) fn tick_synthetic(
    time: Res<Time>,
    mut sources: ResMut<SyntheticSources>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    sources.elapsed += time.delta_secs_f64();
    let now = sources.elapsed;
    for (slot, (glove, announced)) in sources.gloves.iter_mut().enumerate() {
        let id = GloveId {
            source: GloveSource::Synth,
            slot: slot as u32,
        };
        if !*announced {
            *announced = true;
            raw.write(RawGloveEvent::Connected {
                id,
                description: "synthetic glove".into(),
            });
        }
        let step = 1.0 / glove.settings().rate_hz.max(1.0);
        while glove.time() + step <= now + 1e-9 {
            let sample = glove.next_sample();
            raw.write(RawGloveEvent::Sample { id, sample });
        }
    }
}

/// Keys of the virtual glove.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Reflect)]
#[reflect(Debug, PartialEq, Default)]
pub struct VirtualKeys {
    /// Bends the index finger while held (default J).
    pub index: KeyCode,
    /// Bends the middle finger while held (default K).
    pub middle: KeyCode,
    /// Raises the wrist (a hop) while held (default Space).
    pub hop: KeyCode,
    /// Glove button A (default F).
    pub button: KeyCode,
}

impl Default for VirtualKeys {
    fn default() -> Self {
        VirtualKeys {
            index: KeyCode::KeyJ,
            middle: KeyCode::KeyK,
            hop: KeyCode::Space,
            button: KeyCode::KeyF,
        }
    }
}

/// The keyboard/mouse glove: alternate the index and middle keys to walk, move the mouse sideways to turn the
/// wrist, hold the hop key to raise the hand.
#[derive(Clone, Debug, Default, Reflect)]
#[reflect(Debug, Default)]
pub struct VirtualGloveConfig {
    /// The keys.
    pub keys: VirtualKeys,
    /// Finger dynamics and mouse sensitivity.
    pub settings: glove_device::VirtualGloveSettings,
}

/// The virtual glove's state (glove `Virtual` 0).
#[derive(Resource, Reflect)]
#[reflect(Resource)]
pub struct VirtualGloveSource {
    config: VirtualGloveConfig,
    #[reflect(ignore)]
    glove: VirtualGlove,
    announced: bool,
}

impl VirtualGloveSource {
    /// A glove with the given keys and settings.
    pub fn new(config: VirtualGloveConfig) -> Self {
        let glove = VirtualGlove::new(config.settings);
        VirtualGloveSource {
            config,
            glove,
            announced: false,
        }
    }
}

pub(crate) fn tick_virtual_glove(
    time: Res<Time>,
    source: Option<ResMut<VirtualGloveSource>>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    mouse: Option<Res<AccumulatedMouseMotion>>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    let Some(mut src) = source else { return };
    let id = GloveId {
        source: GloveSource::Virtual,
        slot: 0,
    };
    if !src.announced {
        src.announced = true;
        raw.write(RawGloveEvent::Connected {
            id,
            description: "keyboard and mouse".into(),
        });
    }
    let k = src.config.keys;
    let held = |key| keys.as_ref().is_some_and(|b| b.pressed(key));
    let input = glove_device::VirtualGloveInput {
        index: held(k.index),
        middle: held(k.middle),
        hop: held(k.hop),
        button: held(k.button),
        mouse_dx: mouse.map_or(0.0, |m| m.delta.x),
    };
    let sample = src.glove.update(time.delta_secs_f64(), input);
    raw.write(RawGloveEvent::Sample { id, sample });
}
