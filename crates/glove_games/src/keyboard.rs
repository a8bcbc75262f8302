//! Keyboard mode, the paper's baseline: configurable keys to speed up, slow down, turn, hop and fire, with the
//! feel of a character that accelerates and turns at set rates. The keys held are the player's [`KeyState`],
//! written by `read_keys` from the keyboard or by the keyboard bot (`crate::bots`), which presses the same
//! keys.

use crate::game::{CharacterInput, PlayerCharacter};
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;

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

/// The keyboard mode's keys held this frame (from the keyboard or the keyboard bot), on the player.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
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

/// Keyboard mode: the player's keys from Bevy's keyboard input (none held without one).
pub(crate) fn read_keys(
    setup: Res<PlayerSetup>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    bindings: Res<KeyBindings>,
    mut characters: Query<&mut KeyState, With<PlayerCharacter>>,
) {
    if !matches!(setup.mode, ControlMode::Keyboard) {
        return;
    }
    for mut state in &mut characters {
        *state = keys.as_ref().map_or(KeyState::default(), |k| KeyState {
            faster: k.pressed(bindings.faster),
            slower: k.pressed(bindings.slower),
            left: k.pressed(bindings.left),
            right: k.pressed(bindings.right),
            hop: k.pressed(bindings.hop),
            fire: k.just_pressed(bindings.fire),
        });
    }
}

/// Keyboard modes (a person or the keyboard bot): the keys held drive the character with the keyboard's feel.
pub(crate) fn keyboard_control(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    feel: Res<KeyboardFeel>,
    mut characters: Query<(&KeyState, &mut CharacterInput), With<PlayerCharacter>>,
) {
    if !setup.mode.is_keyboard() {
        return;
    }
    let dt = time.delta_secs();
    for (state, mut input) in &mut characters {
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
