use crate::GloveId;
use bevy::prelude::*;
use glove_device::GloveSample;

/// What a source reports, before processing. Written by [`crate::GloveInputSystems::Backend`]; a game's own
/// source may write these too.
#[derive(Message, Clone, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq)]
pub enum RawGloveEvent {
    /// A glove connected.
    Connected {
        /// Which.
        id: GloveId,
        /// A description (device path, address).
        description: String,
    },
    /// A glove disconnected.
    Disconnected {
        /// Which.
        id: GloveId,
        /// Why.
        reason: String,
    },
    /// A sample.
    Sample {
        /// Which glove.
        id: GloveId,
        /// The sample as the source gave it.
        sample: GloveSample,
    },
    /// A report that could not be decoded.
    BadReport {
        /// Which glove (for network sources, possibly unknown: slot `u32::MAX`).
        id: GloveId,
        /// What was wrong.
        error: String,
    },
}

/// A glove connected or disconnected.
#[derive(Message, Clone, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq)]
pub struct GloveConnectionEvent {
    /// The glove's entity.
    pub entity: Entity,
    /// Its identity.
    pub id: GloveId,
    /// Connected (`true`) or disconnected.
    pub connected: bool,
    /// Device description on connection, reason on disconnection.
    pub detail: String,
}

/// A processed (calibrated, filtered) sample.
#[derive(Message, Clone, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq)]
pub struct GloveSampleEvent {
    /// The glove's entity.
    pub entity: Entity,
    /// The sample.
    pub sample: GloveSample,
}

/// A glove button changed.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq, Reflect)]
#[reflect(Debug, PartialEq)]
pub struct GloveButtonEvent {
    /// The glove's entity.
    pub entity: Entity,
    /// The button's bit (`glove_device::Buttons::A` ...).
    pub button: u8,
    /// Pressed (`true`) or released.
    pub pressed: bool,
}

/// Force feedback for a glove that has it (a serial glove's servos): how hard each finger is held, thumb
/// first, 0 free ..= 1 held. Send zeros to release. Gloves without force feedback ignore it.
#[derive(Message, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq)]
pub struct GloveForceFeedback {
    /// The glove's entity.
    pub entity: Entity,
    /// The forces, thumb first, each 0..=1 (clamped; `NaN` is free).
    pub forces: [f32; glove_device::FINGER_COUNT],
}
