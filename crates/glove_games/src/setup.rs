//! Who plays, with what: the input mode, the character and its clips, the calibrations and profile, and the
//! glove bot's habits. Data only; the plugins that act on it are [`crate::controls`] and [`crate::bots`].

use crate::character::{CharacterClips, CharacterKind};
use crate::participant::ParticipantTrial;
use bevy::prelude::*;
use glove_device::Recording;
use glove_input::{BotGloveSource, GloveId, ReplaySource};
use puppetry_core::tools::bot::bot_profile;
use puppetry_core::{Calibration, Clip, Profile};
use std::path::PathBuf;
use std::sync::Arc;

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
    /// A simulated participant with a glove: a realistic player's fingers
    /// ([`puppetry_core::tools::player`]), the wrist steered with a person's delay and noise
    /// ([`crate::participant`]).
    ParticipantGlove(Box<ParticipantTrial>),
    /// A simulated participant at the keyboard: keys pressed and released with a person's timing.
    ParticipantKeyboard(Box<ParticipantTrial>),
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
            ControlMode::ParticipantGlove(_) => "participant-bot",
            ControlMode::ParticipantKeyboard(_) => "participant-keyboard-bot",
        }
    }

    /// The condition a results table groups this input under.
    pub fn condition(&self) -> &'static str {
        match self {
            ControlMode::Keyboard
            | ControlMode::KeyboardBot
            | ControlMode::ParticipantKeyboard(_) => "keyboard",
            _ => "glove",
        }
    }

    /// Whether the puppetry plugin drives the character.
    pub fn uses_glove(&self) -> bool {
        !self.is_keyboard()
    }

    /// Whether the keyboard mode's keys drive the character (a person's, a bot's or a participant's).
    pub fn is_keyboard(&self) -> bool {
        matches!(
            self,
            ControlMode::Keyboard | ControlMode::KeyboardBot | ControlMode::ParticipantKeyboard(_)
        )
    }

    /// The simulated participant playing, if one is.
    pub fn participant(&self) -> Option<&ParticipantTrial> {
        match self {
            ControlMode::ParticipantGlove(t) | ControlMode::ParticipantKeyboard(t) => Some(t),
            _ => None,
        }
    }

    /// The glove the puppet follows: the bot's, the replay's, or `None` for the first glove connected.
    pub fn glove(&self) -> Option<GloveId> {
        match self {
            ControlMode::GloveBot(_) | ControlMode::ParticipantGlove(_) => Some(BotGloveSource::ID),
            ControlMode::Replay(_) => Some(ReplaySource::ID),
            _ => None,
        }
    }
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
    /// Whether the player's glove tracks the wrist. A serial glove does not: it steers with its joystick,
    /// hops with its joystick's click, and is not asked to mimic the hop clip ([`Self::without_wrist`]).
    pub wrist: bool,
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
            wrist: true,
        })
    }

    /// For a glove without a tracked wrist: the hop clip (mimicked by bouncing the wrist) is left out of the
    /// calibration; the character still hops, on the hop button.
    pub fn without_wrist(&mut self) {
        self.wrist = false;
        self.clips.hop = None;
    }

    /// A setup ready to play: the glove bot calibrates every clip with its own mimicry (deterministic for its
    /// seed), and a replay needs the calibrations of the trial it replays (set [`PlayerSetup::calibration`]).
    ///
    /// # Errors
    /// When the character's clips cannot be read, mimicked or calibrated.
    pub fn prepared(mode: ControlMode, character: CharacterKind) -> Result<Self, String> {
        let mut setup = PlayerSetup::new(mode, character)?;
        if let ControlMode::GloveBot(bot) = &setup.mode {
            let (profile, rec) = bot_profile(&setup.clips.with_roles(), bot.seed)?;
            setup.calibration = Some(Arc::new(profile));
            setup.mimicry = Some(Arc::new(rec));
        }
        if let ControlMode::ParticipantGlove(t) = &setup.mode {
            // Calibrated on the participant's take of each clip; it plays another take of the walk.
            let (profile, rec) = puppetry_core::tools::bot::player_profile(
                &setup.clips.with_roles(),
                &t.who.player,
                t.seed,
                0.02,
            )?;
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
