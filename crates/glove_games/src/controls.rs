//! How the character is driven: a glove through the puppetry plugin, the keyboard (the paper's baseline), or a
//! bot that plays either (for tests, benchmarks and demos), or a recorded glove trial replayed.
//!
//! The character itself (its model, puppet and keyboard-mode playback) is [`crate::character`].

use crate::character::{CharacterClips, ModelVisuals};
pub use crate::character::{CharacterKind, CharacterModel, ClipPlayer, clip_speed};
use crate::game::{
    CharacterInput, CharacterMotion, GameSystems, Player, Trial, TrialPhase, heading_vector,
    wrap_radians,
};
use crate::level::{GameKind, Level};
use bevy::prelude::*;
use glove_device::{Buttons, GloveSample, Orientation, Recording, WristPose};
use glove_input::{GloveButtonEvent, GloveId, GloveInputSystems, GloveSource, RawGloveEvent};
use puppetry::prelude::*;
use puppetry_core::{Calibration, Clip, Profile};
use std::path::PathBuf;
use std::sync::Arc;

/// Which input drives the character.
#[derive(Clone, Debug)]
pub enum ControlMode {
    /// Arrow keys (configurable): the paper's keyboard baseline.
    Keyboard,
    /// A bot that presses the keyboard mode's keys to follow the level's `bot_path`.
    KeyboardBot,
    /// A glove from `GloveInputPlugin` (P5, virtual, network, replay source); the puppet calibrates on screen
    /// unless a calibration is given.
    Glove,
    /// A simulated player that mimics the clip with its fingers, steers with its wrist and hops with its hand.
    GloveBot(GloveBotSettings),
    /// A recorded trial's glove samples, replayed on the trial's clock.
    Replay(Arc<Recording>),
}

impl ControlMode {
    /// The name written in results.
    pub fn name(&self) -> &'static str {
        match self {
            ControlMode::Keyboard => "keyboard",
            ControlMode::KeyboardBot => "keyboard-bot",
            ControlMode::Glove => "glove",
            ControlMode::GloveBot(_) => "glove-bot",
            ControlMode::Replay(_) => "replay",
        }
    }

    /// The condition a results table groups this input under.
    pub fn condition(&self) -> &'static str {
        match self {
            ControlMode::Keyboard | ControlMode::KeyboardBot => "keyboard",
            _ => "glove",
        }
    }

    /// Whether the puppetry plugin drives the character.
    pub fn uses_glove(&self) -> bool {
        !matches!(self, ControlMode::Keyboard | ControlMode::KeyboardBot)
    }
}

/// The glove bot's habits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GloveBotSettings {
    /// Seed of the mimicry it calibrated with (noise, tempo jitter).
    pub seed: u64,
    /// Finger tempo relative to the clip.
    pub tempo: f64,
    /// Distance before a hop obstacle's centre at which it raises its hand, metres (0.65 is on time at its
    /// walking speed: the peak of the hop comes over the obstacle).
    pub hop_lead: f32,
    /// Seconds it holds the hand up.
    pub hop_hold: f32,
}

impl Default for GloveBotSettings {
    fn default() -> Self {
        GloveBotSettings {
            seed: 1,
            tempo: 1.0,
            hop_lead: 0.65,
            hop_hold: 0.6,
        }
    }
}

/// Configurable keys of keyboard mode.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyBindings {
    /// Speed up.
    pub faster: KeyCode,
    /// Slow down.
    pub slower: KeyCode,
    /// Turn left.
    pub left: KeyCode,
    /// Turn right.
    pub right: KeyCode,
    /// Hop (held).
    pub hop: KeyCode,
    /// Fire.
    pub fire: KeyCode,
}

impl Default for KeyBindings {
    fn default() -> Self {
        KeyBindings {
            faster: KeyCode::ArrowUp,
            slower: KeyCode::ArrowDown,
            left: KeyCode::ArrowLeft,
            right: KeyCode::ArrowRight,
            hop: KeyCode::ShiftRight,
            fire: KeyCode::Enter,
        }
    }
}

/// Key names accepted in `--keys`: letters `A`-`Z`, digits, `Up`, `Down`, `Left`, `Right`, `Space`, `Enter`,
/// `LShift`, `RShift`, `LCtrl`, `RCtrl`, `Tab`.
pub fn key_from_name(name: &str) -> Option<KeyCode> {
    let n = name.trim();
    let letters = [
        KeyCode::KeyA,
        KeyCode::KeyB,
        KeyCode::KeyC,
        KeyCode::KeyD,
        KeyCode::KeyE,
        KeyCode::KeyF,
        KeyCode::KeyG,
        KeyCode::KeyH,
        KeyCode::KeyI,
        KeyCode::KeyJ,
        KeyCode::KeyK,
        KeyCode::KeyL,
        KeyCode::KeyM,
        KeyCode::KeyN,
        KeyCode::KeyO,
        KeyCode::KeyP,
        KeyCode::KeyQ,
        KeyCode::KeyR,
        KeyCode::KeyS,
        KeyCode::KeyT,
        KeyCode::KeyU,
        KeyCode::KeyV,
        KeyCode::KeyW,
        KeyCode::KeyX,
        KeyCode::KeyY,
        KeyCode::KeyZ,
    ];
    let digits = [
        KeyCode::Digit0,
        KeyCode::Digit1,
        KeyCode::Digit2,
        KeyCode::Digit3,
        KeyCode::Digit4,
        KeyCode::Digit5,
        KeyCode::Digit6,
        KeyCode::Digit7,
        KeyCode::Digit8,
        KeyCode::Digit9,
    ];
    let mut chars = n.chars();
    if let (Some(c), None) = (chars.next(), chars.next()) {
        if c.is_ascii_alphabetic() {
            return Some(letters[(c.to_ascii_uppercase() as u8 - b'A') as usize]);
        }
        if let Some(d) = c.to_digit(10) {
            return Some(digits[d as usize]);
        }
    }
    Some(match n.to_ascii_lowercase().as_str() {
        "up" => KeyCode::ArrowUp,
        "down" => KeyCode::ArrowDown,
        "left" => KeyCode::ArrowLeft,
        "right" => KeyCode::ArrowRight,
        "space" => KeyCode::Space,
        "enter" | "return" => KeyCode::Enter,
        "lshift" => KeyCode::ShiftLeft,
        "rshift" => KeyCode::ShiftRight,
        "lctrl" => KeyCode::ControlLeft,
        "rctrl" => KeyCode::ControlRight,
        "tab" => KeyCode::Tab,
        _ => return None,
    })
}

impl KeyBindings {
    /// Parse `faster=Up,slower=Down,left=Left,right=Right,hop=RShift,fire=Enter` (any subset; the rest keep
    /// their defaults).
    ///
    /// # Errors
    /// Which entry is wrong and the accepted names.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut keys = KeyBindings::default();
        for entry in text.split(',').filter(|e| !e.trim().is_empty()) {
            let (action, key) = entry
                .split_once('=')
                .ok_or_else(|| format!("key binding {entry:?}: use ACTION=KEY, e.g. fire=Space"))?;
            let code = key_from_name(key).ok_or_else(|| {
                format!("key binding {entry:?}: unknown key {key:?}; use a letter, a digit, Up, Down, Left, Right, Space, Enter, LShift, RShift, LCtrl, RCtrl or Tab")
            })?;
            let slot = match action.trim() {
                "faster" => &mut keys.faster,
                "slower" => &mut keys.slower,
                "left" => &mut keys.left,
                "right" => &mut keys.right,
                "hop" => &mut keys.hop,
                "fire" => &mut keys.fire,
                other => {
                    return Err(format!(
                        "key binding {entry:?}: unknown action {other:?}; the actions are faster, slower, left, right, hop and fire"
                    ));
                }
            };
            *slot = code;
        }
        Ok(keys)
    }
}

/// Keyboard mode's feel.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct KeyboardFeel {
    /// Speed gained per second while the faster key is held, m/s².
    pub acceleration: f32,
    /// Speed lost per second while the slower key is held, m/s².
    pub deceleration: f32,
    /// Top speed, m/s.
    pub max_speed: f32,
    /// Turn rate while a turn key is held, degrees per second.
    pub turn_rate: f32,
    /// Feet height while the hop key is held, metres.
    pub hop_height: f32,
}

impl Default for KeyboardFeel {
    fn default() -> Self {
        KeyboardFeel {
            acceleration: 1.5,
            deceleration: 3.0,
            max_speed: 2.4,
            turn_rate: 90.0,
            hop_height: 1.0,
        }
    }
}

/// The keyboard mode's keys held this frame (from the keyboard or the keyboard bot).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KeyState {
    /// Faster held.
    pub faster: bool,
    /// Slower held.
    pub slower: bool,
    /// Left held.
    pub left: bool,
    /// Right held.
    pub right: bool,
    /// Hop held.
    pub hop: bool,
    /// Fire pressed this frame.
    pub fire: bool,
}

/// What the players' setup is: which input, which character.
#[derive(Resource, Clone, Debug)]
pub struct PlayerSetup {
    /// The input.
    pub mode: ControlMode,
    /// The character.
    pub character: CharacterKind,
    /// Its walk (the clip that names its calibration).
    pub clip: Arc<Clip>,
    /// All its clips (the walk, and a run and a hop where it has them).
    pub clips: CharacterClips,
    /// The calibrations to use (glove modes), one per clip, with the player's bend range; `None` calibrates on
    /// screen.
    pub calibration: Option<Arc<Profile>>,
    /// Where an accepted calibration is saved (the player's profile).
    pub profile: Option<PathBuf>,
    /// Seconds of countdown before a keyboard trial starts (0 headless).
    pub countdown: f32,
    /// The glove bot's mimicry of the walk (from [`bot_profile`]).
    pub mimicry: Option<Arc<Recording>>,
}

impl PlayerSetup {
    /// A setup for `mode` on `character`, with no calibration yet.
    ///
    /// # Errors
    /// When the character's clips cannot be read (RobotExpressive's file missing).
    pub fn new(mode: ControlMode, character: CharacterKind) -> Result<Self, String> {
        let clips = character.clips()?;
        Ok(PlayerSetup {
            mode,
            character,
            clip: clips.walk.clone(),
            clips,
            calibration: None,
            profile: None,
            countdown: 0.0,
            mimicry: None,
        })
    }

    /// A setup ready to play: the glove bot calibrates every clip with its own mimicry (deterministic for its
    /// seed), and a replay needs the calibrations of the trial it replays (set [`PlayerSetup::calibration`]).
    ///
    /// # Errors
    /// When the character's clips cannot be read, mimicked or calibrated.
    pub fn prepared(mode: ControlMode, character: CharacterKind) -> Result<Self, String> {
        let mut setup = PlayerSetup::new(mode, character)?;
        if let ControlMode::GloveBot(bot) = &setup.mode {
            let (profile, rec) = bot_profile(&setup.clips, bot.seed)?;
            setup.calibration = Some(Arc::new(profile));
            setup.mimicry = Some(Arc::new(rec));
        }
        Ok(setup)
    }

    /// The first calibration (the walk's), if there is one.
    pub fn walk_calibration(&self) -> Option<&Calibration> {
        self.calibration
            .as_ref()
            .and_then(|p| p.calibrations.first())
    }
}

/// The bots' progress along the level's `bot_path`.
#[derive(Component, Debug, Default, Clone, Copy)]
pub struct BotNav {
    /// Index of the waypoint it heads for.
    pub next: usize,
    /// Seconds left of the current hop.
    pub hop_left: f32,
    /// Index of the hop obstacle it last hopped for.
    pub hopped_for: Option<usize>,
    /// It has reached the end of its path (it stays there).
    pub arrived: bool,
    /// Where it was last frame (to notice it is stuck against something).
    pub last_position: Vec2,
}

/// Seconds the trial has waited for a keyboard countdown.
#[derive(Resource, Default, Debug)]
pub struct Countdown(pub f32);

/// The glove bot's and the replay's state.
#[derive(Resource)]
pub struct BotGlove {
    recording: Arc<Recording>,
    loop_start: f64,
    loop_len: f64,
    phase_time: f64,
    next_replay: usize,
    announced: bool,
    /// Seconds since the trial was set up (the clock of recorded samples).
    pub clock: f64,
}

/// The glove samples a trial received (trial clock), for saving with the trial.
#[derive(Resource, Default, Debug)]
pub struct GloveLog(pub Vec<GloveSample>);

/// Adds the controls for the [`PlayerSetup`] resource's mode.
pub struct ControlsPlugin;

impl Plugin for ControlsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<KeyBindings>()
            .init_resource::<KeyboardFeel>()
            .init_resource::<Countdown>()
            .init_resource::<GloveLog>()
            .add_systems(
                Update,
                attach_character
                    .after(crate::game::GameSystems::Spawn)
                    .before(GameSystems::Input),
            )
            .add_systems(
                Update,
                (start_when_ready, keyboard_control, glove_control)
                    .chain()
                    .in_set(GameSystems::Input),
            )
            .add_systems(
                Update,
                crate::character::play_clips.in_set(GameSystems::Move),
            )
            .add_systems(
                PreUpdate,
                (
                    drive_bot_glove.in_set(GloveInputSystems::Backend),
                    log_glove_samples
                        .after(GloveInputSystems::Backend)
                        .before(GloveInputSystems::Process),
                ),
            );
    }
}

/// The mock glove slot the bot and the replay use.
pub const BOT_GLOVE: GloveId = GloveId {
    source: GloveSource::Mock,
    slot: 0,
};

/// A simulated player's mimicry of each of a character's clips, in order: a gait with the fingers (with
/// several gaits, a longer stride with a wider swing, [`puppetry_core::mimic::gain_for_stride`], as a player
/// mimics a run beside a walk; a lone gait with `base`'s swing), a hop with the hand bouncing. Clip `i` is
/// mimicked with `base` and the seed `seed_of(i)`.
///
/// # Errors
/// When a clip cannot be analysed or mimicked.
pub fn mimic_clips(
    clips: &[(Arc<Clip>, puppetry::BlendRole)],
    base: &puppetry_core::mimic::MimicSettings,
    seed_of: impl Fn(usize) -> u64,
) -> Result<Vec<Recording>, String> {
    use puppetry::BlendRole;
    let analyses = clips
        .iter()
        .map(|(c, _)| {
            puppetry_core::analysis::analyse_clip(c, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let gait_strides: Vec<f64> = clips
        .iter()
        .zip(&analyses)
        .filter(|((_, role), _)| *role == BlendRole::Gait)
        .map(|(_, a)| a.stride_length)
        .collect();
    let longest = gait_strides.iter().cloned().fold(0.0, f64::max);
    clips
        .iter()
        .zip(&analyses)
        .enumerate()
        .map(|(i, ((clip, role), analysis))| {
            let hop = *role == BlendRole::Hop;
            let gain = if hop || gait_strides.len() < 2 {
                base.gain
            } else {
                puppetry_core::mimic::gain_for_stride(analysis.stride_length, longest)
            };
            let settings = puppetry_core::mimic::MimicSettings {
                wrist: hop,
                gain,
                seed: seed_of(i),
                ..base.clone()
            };
            puppetry_core::mimic::synthesize_mimic(clip, analysis, &settings)
        })
        .collect()
}

/// The glove bot's profile: every clip of the character calibrated from its own 16 s mimicry
/// ([`mimic_clips`]; the walk's with seed `seed`, the others with the seeds after it), and the walk's
/// mimicry, which the bot plays.
///
/// # Errors
/// When a clip cannot be mimicked or calibrated.
pub fn bot_profile(clips: &CharacterClips, seed: u64) -> Result<(Profile, Recording), String> {
    let all: Vec<(Arc<Clip>, puppetry::BlendRole)> =
        std::iter::once((clips.walk.clone(), puppetry::BlendRole::Gait))
            .chain(clips.more())
            .collect();
    let base = puppetry_core::mimic::MimicSettings {
        seconds: 16.0,
        ..Default::default()
    };
    let mimicry = mimic_clips(&all, &base, |i| seed + i as u64)?;
    let calibrations = all
        .iter()
        .zip(&mimicry)
        .map(|((clip, _), rec)| {
            puppetry_core::calibrate(clip, rec, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let walk = mimicry.into_iter().next().expect("the walk's mimicry");
    Ok((Profile::new(None, calibrations), walk))
}

impl BotGlove {
    /// A bot that plays `mimicry` (a recording of mimicking the clip whose period is `period`), looping whole
    /// cycles from its third.
    pub fn mimic(mimicry: Arc<Recording>, period: f64) -> Self {
        let duration = mimicry.duration();
        let start = (2.0 * period).min(duration * 0.25);
        let cycles = ((duration - start) / period).floor().max(1.0);
        BotGlove {
            recording: mimicry,
            loop_start: start,
            loop_len: cycles * period,
            phase_time: 0.0,
            next_replay: 0,
            announced: false,
            clock: 0.0,
        }
    }

    /// A replay of a trial's glove samples.
    pub fn replay(recording: Arc<Recording>) -> Self {
        BotGlove {
            recording,
            loop_start: 0.0,
            loop_len: 0.0,
            phase_time: 0.0,
            next_replay: 0,
            announced: false,
            clock: 0.0,
        }
    }

    fn bends_at(&self, t: f64) -> [f32; 5] {
        let s = &self.recording.samples;
        let t0 = s[0].time;
        let local = self.loop_start + (t).rem_euclid(self.loop_len.max(1e-6));
        let want = t0 + local;
        let i = s.partition_point(|x| x.time <= want).clamp(1, s.len() - 1);
        let (a, b) = (&s[i - 1], &s[i]);
        let f = if b.time > a.time {
            ((want - a.time) / (b.time - a.time)).clamp(0.0, 1.0) as f32
        } else {
            0.0
        };
        std::array::from_fn(|k| {
            let v = a.bends[k] + (b.bends[k] - a.bends[k]) * f;
            f32::from(glove_device::sample::quantize_bend(v)) / 63.0
        })
    }
}

/// Round a sample to what the recording CSV keeps, so a saved trial replays exactly.
fn as_recorded(sample: GloveSample) -> GloveSample {
    let mut w = glove_device::RecordingWriter::new(Vec::new()).expect("writing to memory");
    w.write(&sample).expect("writing to memory");
    let bytes = w.into_inner();
    let rec = Recording::read(std::io::Cursor::new(bytes), std::path::Path::new("memory"))
        .expect("a row this build wrote reads back");
    rec.samples[0]
}

/// Where the bot heads: the heading error to its waypoint (radians) and whether it is at the end of its path.
pub fn steer(level: &Level, nav: &mut BotNav, position: Vec2, heading: f32) -> (f32, bool) {
    let path = &level.bot_path;
    let p = |i: usize| Vec2::new(path[i].0, path[i].1);
    while nav.next + 1 < path.len() && position.distance(p(nav.next)) < 0.9 {
        nav.next += 1;
    }
    let last = nav.next + 1 == path.len();
    let target = p(nav.next);
    let radius = match (level.game, level.fire_zone) {
        (GameKind::Zigzag, Some(zone)) => 0.5 * zone.radius,
        _ => 0.35,
    };
    nav.arrived |= last && position.distance(target) < radius;
    let done = nav.arrived;
    let aim = if done && level.game == GameKind::Zigzag {
        level
            .target
            .map_or(target, |t| Vec2::new(t.position.0, t.position.1))
    } else {
        target
    };
    let d = aim - position;
    let desired = d.x.atan2(d.y);
    (wrap_radians(desired - heading), done)
}

/// Whether a bot should have its hand (or the hop key) up: the next hop obstacle ahead is within `lead`.
fn want_hop(
    level: &Level,
    trial: &Trial,
    nav: &mut BotNav,
    position: Vec2,
    lead: f32,
    hold: f32,
    dt: f32,
) -> bool {
    if level.game != GameKind::Hop {
        return false;
    }
    let track = heading_vector(level.start.heading.to_radians());
    let track = Vec2::new(track.x, track.z);
    let next = level
        .hop_obstacles()
        .enumerate()
        .filter(|(i, _)| !trial.passed.get(*i).copied().unwrap_or(true))
        .map(|(i, p)| (i, (Vec2::new(p.0, p.1) - position).dot(track)))
        .filter(|(_, d)| *d > -0.5)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    // A hop that did not get it over (it is still ahead after landing) is tried again.
    if nav.hop_left < -0.5 {
        nav.hopped_for = None;
    }
    // Stuck against it (it came too close without hopping): hop now, as a player would.
    let stuck = position.distance(nav.last_position) < 0.002;
    nav.last_position = position;
    if let Some((i, d)) = next
        && (d <= lead || (stuck && d < 0.8))
        && nav.hopped_for != Some(i)
    {
        nav.hopped_for = Some(i);
        nav.hop_left = hold;
    }
    nav.hop_left -= dt;
    nav.hop_left > 0.0
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn attach_character(
    mut commands: Commands,
    setup: Res<PlayerSetup>,
    players: Query<Entity, Added<Player>>,
    mut calibrations: ResMut<Assets<CalibrationAsset>>,
    assets: Option<Res<AssetServer>>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut materials: Option<ResMut<Assets<StandardMaterial>>>,
    mut log: ResMut<GloveLog>,
    mut countdown: ResMut<Countdown>,
    bot: Option<Res<BotGlove>>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    for player in &players {
        let bot_mode = matches!(
            setup.mode,
            ControlMode::GloveBot(_) | ControlMode::Replay(_)
        );
        if bot.is_some() && !bot_mode {
            // A real player takes over from a bot: its mock glove goes away.
            commands.remove_resource::<BotGlove>();
            raw.write(RawGloveEvent::Disconnected {
                id: BOT_GLOVE,
                reason: "the bot stopped playing".into(),
            });
        }
        log.0.clear();
        countdown.0 = 0.0;
        let visuals = match (
            assets.as_deref(),
            meshes.as_deref_mut(),
            materials.as_deref_mut(),
        ) {
            (Some(assets), Some(meshes), Some(materials)) => Some(ModelVisuals {
                assets,
                meshes,
                materials,
            }),
            _ => None,
        };
        let holder = crate::character::spawn_model(
            &mut commands,
            setup.character,
            &setup.clip,
            player,
            visuals,
        );
        if setup.mode.uses_glove() {
            let mut puppet = crate::character::puppet_of(&setup.clips, setup.character);
            puppet.profile.clone_from(&setup.profile);
            if let Some(profile) = &setup.calibration {
                puppet.calibration =
                    Some(calibrations.add(CalibrationAsset::from_profile((**profile).clone())));
            }
            if !matches!(setup.mode, ControlMode::Glove) {
                puppet.glove = PuppetGlove::Id(BOT_GLOVE);
            }
            commands.entity(holder).insert(puppet);
        } else {
            commands
                .entity(holder)
                .insert(ClipPlayer::new(setup.clip.clone(), setup.character.scale()));
        }
        commands.entity(player).insert(BotNav::default());
        if let (ControlMode::GloveBot(_), Some(rec), Some(cal)) =
            (&setup.mode, &setup.mimicry, setup.walk_calibration())
        {
            commands.insert_resource(BotGlove::mimic(rec.clone(), cal.clip_period));
        }
        if let ControlMode::Replay(rec) = &setup.mode {
            commands.insert_resource(BotGlove::replay(rec.clone()));
        }
    }
}

fn start_when_ready(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    mut trial: ResMut<Trial>,
    mut countdown: ResMut<Countdown>,
    puppets: Query<&PuppetMode, With<CharacterModel>>,
) {
    if trial.phase != TrialPhase::Waiting {
        return;
    }
    let ready = if setup.mode.uses_glove() {
        puppets
            .iter()
            .any(|m| matches!(m, PuppetMode::Controlling(_)))
    } else {
        countdown.0 += time.delta_secs();
        countdown.0 >= setup.countdown
    };
    if ready {
        trial.phase = TrialPhase::Running;
        trial.message = None;
    }
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn keyboard_control(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    bindings: Res<KeyBindings>,
    feel: Res<KeyboardFeel>,
    level: Res<crate::game::ActiveLevel>,
    trial: Res<Trial>,
    mut players: Query<
        (
            &Transform,
            &CharacterMotion,
            &mut CharacterInput,
            &mut BotNav,
        ),
        With<Player>,
    >,
) {
    let dt = time.delta_secs();
    for (tf, motion, mut input, mut nav) in &mut players {
        let state = match setup.mode {
            ControlMode::Keyboard => keys.as_ref().map_or(KeyState::default(), |k| KeyState {
                faster: k.pressed(bindings.faster),
                slower: k.pressed(bindings.slower),
                left: k.pressed(bindings.left),
                right: k.pressed(bindings.right),
                hop: k.pressed(bindings.hop),
                fire: k.just_pressed(bindings.fire),
            }),
            ControlMode::KeyboardBot => {
                let pos = Vec2::new(tf.translation.x, tf.translation.z);
                let (err, done) = steer(&level.0, &mut nav, pos, motion.heading);
                let hop = want_hop(&level.0, &trial, &mut nav, pos, 0.65, 0.6, dt);
                let aimed = err.abs() < 2f32.to_radians();
                KeyState {
                    faster: !done && err.abs() < 0.5 && motion.speed < 1.8,
                    slower: done || err.abs() > 0.9,
                    // Fine turns (a tap of the key is 1.5 degrees) when aiming.
                    left: err > if done { 0.02 } else { 0.06 },
                    right: err < if done { -0.02 } else { -0.06 },
                    hop,
                    fire: done && aimed && motion.speed < 0.05,
                }
            }
            _ => continue,
        };
        let mut speed = input.speed;
        if state.faster {
            speed += feel.acceleration * dt;
        }
        if state.slower {
            speed -= feel.deceleration * dt;
        }
        let turn = match (state.left, state.right) {
            (true, false) => feel.turn_rate.to_radians(),
            (false, true) => -feel.turn_rate.to_radians(),
            _ => 0.0,
        };
        *input = CharacterInput {
            speed: speed.clamp(0.0, feel.max_speed),
            turn_rate: turn,
            hop_height: if state.hop { feel.hop_height } else { 0.0 },
            fire: state.fire,
        };
    }
}

fn glove_control(
    setup: Res<PlayerSetup>,
    level: Res<crate::game::ActiveLevel>,
    puppets: Query<(&LocomotionIntent, &ChildOf), With<CharacterModel>>,
    mut players: Query<&mut CharacterInput, With<Player>>,
    mut buttons: MessageReader<GloveButtonEvent>,
    mut trial: ResMut<Trial>,
) {
    if !setup.mode.uses_glove() {
        buttons.clear();
        trial.input_lost = false;
        return;
    }
    let fire = buttons.read().any(|b| b.pressed);
    for (intent, parent) in &puppets {
        if trial.phase == TrialPhase::Running {
            trial.input_lost = !intent.glove_active;
        }
        if let Ok(mut input) = players.get_mut(parent.parent()) {
            *input = CharacterInput {
                speed: intent.speed,
                turn_rate: intent.turn_rate,
                hop_height: intent.hop * level.0.hop_gain,
                fire,
            };
        }
    }
}

fn drive_bot_glove(
    time: Res<Time>,
    setup: Option<Res<PlayerSetup>>,
    bot: Option<ResMut<BotGlove>>,
    level: Option<Res<crate::game::ActiveLevel>>,
    trial: Option<Res<Trial>>,
    mut players: Query<(&Transform, &CharacterMotion, &mut BotNav), With<Player>>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    let (Some(setup), Some(mut bot), Some(level), Some(trial)) = (setup, bot, level, trial) else {
        return;
    };
    let dt = time.delta_secs_f64();
    bot.clock += dt;
    if !bot.announced {
        bot.announced = true;
        raw.write(RawGloveEvent::Connected {
            id: BOT_GLOVE,
            description: setup.mode.name().into(),
        });
    }
    match &setup.mode {
        ControlMode::Replay(_) => {
            let rec = bot.recording.clone();
            while let Some(s) = rec.samples.get(bot.next_replay)
                && s.time <= bot.clock + 1e-9
            {
                raw.write(RawGloveEvent::Sample {
                    id: BOT_GLOVE,
                    sample: *s,
                });
                bot.next_replay += 1;
            }
        }
        ControlMode::GloveBot(settings) => {
            let Ok((tf, motion, mut nav)) = players.single_mut() else {
                return;
            };
            let (wrist_height, wrist_yaw, deadzone) =
                setup.walk_calibration().map_or((0.0, 0.0, 5.0), |c| {
                    (c.wrist_height, c.wrist_yaw, c.settings.yaw_deadzone as f32)
                });
            let pos = Vec2::new(tf.translation.x, tf.translation.z);
            let (err, done) = steer(&level.0, &mut nav, pos, motion.heading);
            let hop = want_hop(
                &level.0,
                &trial,
                &mut nav,
                pos,
                settings.hop_lead,
                settings.hop_hold,
                dt as f32,
            );
            let running = trial.phase == TrialPhase::Running;
            if running && !done {
                bot.phase_time += dt * settings.tempo;
            }
            let bends = bot.bends_at(bot.phase_time);
            // Turn the wrist towards the waypoint, as far as a wrist turns comfortably; when aiming, past the
            // controller's dead zone so that small errors still turn.
            let e = err.to_degrees();
            let yaw_off = if done {
                (e.signum() * (deadzone + 3.0 * e.abs())).clamp(-45.0, 45.0)
            } else {
                (2.0 * e).clamp(-45.0, 45.0)
            };
            let aimed = err.abs() < 2f32.to_radians();
            let mut sample = GloveSample::from_bends(bot.clock - 0.5 * dt, bends);
            sample.wrist = Some(WristPose {
                position: [
                    0.0,
                    (wrist_height + if hop { 0.08 } else { 0.0 }) as f32,
                    glove_device::synthetic::SYNTHETIC_WRIST_DEPTH,
                ],
                orientation: Some(Orientation {
                    yaw: (wrist_yaw + f64::from(yaw_off)) as f32,
                    pitch: 0.0,
                    roll: 0.0,
                }),
            });
            if done && aimed && motion.speed < 0.05 && level.0.game == GameKind::Zigzag {
                sample.buttons = Buttons(Buttons::A);
            }
            raw.write(RawGloveEvent::Sample {
                id: BOT_GLOVE,
                sample: as_recorded(sample),
            });
        }
        _ => {}
    }
}

fn log_glove_samples(
    mut raw: MessageReader<RawGloveEvent>,
    mut log: ResMut<GloveLog>,
    bot: Option<Res<BotGlove>>,
    time: Res<Time>,
) {
    for e in raw.read() {
        if let RawGloveEvent::Sample { sample, .. } = e {
            let mut s = *sample;
            // Real gloves stamp samples on their own clock: keep them on the trial's.
            if bot.is_none() {
                s.time = time.elapsed_secs_f64();
            }
            log.0.push(s);
        }
    }
}
