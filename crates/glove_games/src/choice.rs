//! What to play: the launcher's choice (level, character, input, profile, or a session and a participant) and
//! the requests that start it. Data only; the launcher UI ([`crate::launcher`]) edits it, the games' flow
//! ([`crate::session`]) applies it, and the command line sets it without either.

use crate::character::CharacterKind;
use crate::level::GameKind;
use bevy::prelude::*;
use std::path::PathBuf;

/// The launcher's choices.
#[derive(Resource, Clone, Debug)]
pub struct LauncherChoice {
    /// The level file.
    pub level: PathBuf,
    /// The character.
    pub character: CharacterKind,
    /// The input.
    pub input: InputChoice,
    /// A replay file for [`InputChoice::Replay`].
    pub replay: String,
    /// The port for [`InputChoice::Udp`].
    pub udp_port: u16,
    /// The serial port for [`InputChoice::Serial`]: `PATH[:BAUD[:MAX]]` (`/dev/ttyUSB0`, `COM3`).
    pub serial_port: String,
    /// The cadence for [`InputChoice::Synth`], Hz.
    pub synth_hz: f64,
    /// The player's profile name (calibrations are saved as `profiles/NAME.calibration.ron`).
    pub profile: String,
    /// Calibrate again even if the profile has a calibration.
    pub recalibrate: bool,
    /// An evaluation session file.
    pub session: String,
    /// The participant to run in the session.
    pub participant: usize,
    /// Write the session's results here instead of its own results file (a rehearsal).
    pub session_results: Option<PathBuf>,
    /// Do not ask the session's questionnaires (a headless rehearsal: a bot has no opinion to give).
    pub skip_questionnaires: bool,
    /// The last error to show.
    pub error: Option<String>,
}

/// Inputs the launcher offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputChoice {
    /// Arrow keys.
    Keyboard,
    /// A P5 glove.
    P5,
    /// A LucidGloves or other OpenGloves glove on a serial port (no tracked wrist: the joystick steers).
    Serial,
    /// The keyboard/mouse glove (J/K walk, mouse turns, Space hops).
    Virtual,
    /// A glove recording, looped.
    Replay,
    /// A hand tracker sending UDP JSON samples (docs/formats.md).
    Udp,
    /// A synthetic glove walking at a steady cadence.
    Synth,
    /// The glove bot.
    Bot,
    /// The keyboard bot.
    KeyboardBot,
    /// A simulated participant with the glove ([`crate::participant`]); in a session, with both inputs.
    ParticipantBot,
    /// A simulated participant at the keyboard.
    ParticipantKeyboardBot,
}

impl InputChoice {
    /// Every input, in the launcher's order.
    pub const ALL: [InputChoice; 11] = [
        InputChoice::Keyboard,
        InputChoice::P5,
        InputChoice::Serial,
        InputChoice::Virtual,
        InputChoice::Replay,
        InputChoice::Udp,
        InputChoice::Synth,
        InputChoice::Bot,
        InputChoice::KeyboardBot,
        InputChoice::ParticipantBot,
        InputChoice::ParticipantKeyboardBot,
    ];

    /// The launcher's label.
    pub fn label(self) -> &'static str {
        match self {
            InputChoice::Keyboard => "Keyboard (arrows)",
            InputChoice::P5 => "P5 glove",
            InputChoice::Serial => "LucidGloves / OpenGloves (serial)",
            InputChoice::Virtual => "Virtual glove (J/K, mouse, Space)",
            InputChoice::Replay => "Glove recording (replay)",
            InputChoice::Udp => "Hand tracker (UDP)",
            InputChoice::Synth => "Synthetic glove",
            InputChoice::Bot => "Glove bot",
            InputChoice::KeyboardBot => "Keyboard bot",
            InputChoice::ParticipantBot => "Simulated participant (glove)",
            InputChoice::ParticipantKeyboardBot => "Simulated participant (keyboard)",
        }
    }

    /// Whether a person's glove (or a stand-in for one) is calibrated and saved in a profile.
    pub fn calibrates(self) -> bool {
        !self.is_bot() && self != InputChoice::Keyboard
    }

    /// Whether a program plays (the bots and the simulated participants).
    pub fn is_bot(self) -> bool {
        matches!(
            self,
            InputChoice::KeyboardBot
                | InputChoice::Bot
                | InputChoice::ParticipantBot
                | InputChoice::ParticipantKeyboardBot
        )
    }
}

impl LauncherChoice {
    /// The glove source of the chosen input (`None` for the keyboard modes and the bot).
    ///
    /// # Errors
    /// A serial port that does not parse.
    pub fn glove_spec(&self) -> Result<Option<glove_device::GloveSourceSpec>, String> {
        use glove_device::GloveSourceSpec as Spec;
        Ok(Some(match self.input {
            InputChoice::Keyboard
            | InputChoice::KeyboardBot
            | InputChoice::Bot
            | InputChoice::ParticipantBot
            | InputChoice::ParticipantKeyboardBot => return Ok(None),
            InputChoice::P5 => Spec::P5,
            InputChoice::Serial => Spec::parse(&format!("serial:{}", self.serial_port))?,
            InputChoice::Virtual => Spec::Virtual,
            InputChoice::Udp => Spec::Udp(self.udp_port),
            InputChoice::Synth => Spec::Synth(self.synth_hz),
            InputChoice::Replay => Spec::Replay(self.replay.clone().into()),
        }))
    }

    /// Set the input from its command-line name: `keyboard`, `keyboard-bot`, `participant-bot`,
    /// `participant-keyboard-bot`, or a glove source
    /// ([`glove_device::SOURCE_FORMS`]; `bot`, or `glove-bot`, is the glove bot).
    ///
    /// # Errors
    /// A message listing the names.
    pub fn set_input(&mut self, text: &str) -> Result<(), String> {
        use glove_device::GloveSourceSpec as Spec;
        self.input = match text {
            "keyboard" => InputChoice::Keyboard,
            "keyboard-bot" => InputChoice::KeyboardBot,
            "participant-bot" => InputChoice::ParticipantBot,
            "participant-keyboard-bot" => InputChoice::ParticipantKeyboardBot,
            glove => match Spec::parse(glove).map_err(|_| {
                format!(
                    "unknown input {text:?}; use keyboard, keyboard-bot, participant-bot, participant-keyboard-bot or a glove: {}",
                    glove_device::SOURCE_FORMS
                )
            })? {
                Spec::P5 => InputChoice::P5,
                spec @ Spec::Serial { .. } => {
                    self.serial_port = spec.to_string()["serial:".len()..].to_owned();
                    InputChoice::Serial
                }
                Spec::Virtual => InputChoice::Virtual,
                Spec::Bot => InputChoice::Bot,
                Spec::Replay(file) => {
                    self.replay = file.display().to_string();
                    InputChoice::Replay
                }
                Spec::Udp(port) => {
                    self.udp_port = port;
                    InputChoice::Udp
                }
                Spec::Synth(hz) => {
                    self.synth_hz = hz;
                    InputChoice::Synth
                }
            },
        };
        Ok(())
    }
}

impl Default for LauncherChoice {
    fn default() -> Self {
        LauncherChoice {
            level: GameKind::Maze.default_level(),
            character: CharacterKind::default(),
            input: InputChoice::Keyboard,
            replay: String::new(),
            udp_port: glove_device::network::DEFAULT_PORT,
            serial_port: "/dev/ttyUSB0".into(),
            synth_hz: glove_device::GloveSourceSpec::DEFAULT_SYNTH_HZ,
            profile: "player".into(),
            recalibrate: false,
            session: crate::level::assets_dir()
                .join("sessions/pilot.ron")
                .display()
                .to_string(),
            participant: 0,
            session_results: None,
            skip_questionnaires: false,
            error: None,
        }
    }
}

/// Requests from the launcher UI, applied with world access.
#[derive(Resource)]
pub enum LauncherRequest {
    /// Play the chosen level with the chosen input.
    Play,
    /// Run the chosen session for the chosen participant.
    Session,
}
