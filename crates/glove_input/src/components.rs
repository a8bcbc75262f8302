use bevy::prelude::*;
use glove_device::{BendRange, FilterSettings, GloveFilter, GloveSample, GloveSlot};
use std::collections::HashMap;

/// Where a glove's samples come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Reflect)]
pub enum GloveSource {
    /// A real P5 over USB HID.
    P5,
    /// A LucidGloves or other OpenGloves glove on a serial port (`--source serial:PATH`); one slot per port.
    Serial,
    /// UDP JSON datagrams from a hand tracker (`--source udp`).
    Udp,
    /// A replayed recording.
    Replay,
    /// A synthetic finger-walking or hop generator (`--source synth`).
    Synth,
    /// The keyboard/mouse glove.
    Virtual,
    /// Gamepad triggers.
    Gamepad,
    /// Samples pushed by tests through [`crate::mock`], or by a game's own source.
    Mock,
    /// A simulated player looping a mimicked cycle, steered by the game ([`crate::BotGloveSource`]).
    Bot,
}

impl GloveSource {
    /// Whether this source's gloves may track the wrist. A serial glove never does: it steers with its
    /// joystick and hops with its joystick's click (see `puppetry_core`'s `ControlSettings`).
    pub const fn may_track_wrist(self) -> bool {
        !matches!(self, GloveSource::Serial)
    }

    /// Whether this source's gloves take force feedback ([`crate::GloveForceFeedback`]).
    pub const fn has_force_feedback(self) -> bool {
        matches!(self, GloveSource::Serial)
    }
}

/// Identity of a glove: its source and its number within that source. Stable across reconnects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Reflect)]
pub struct GloveId {
    /// The source.
    pub source: GloveSource,
    /// The glove's number within the source.
    pub slot: GloveSlot,
}

impl std::fmt::Display for GloveId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?} glove {}", self.source, self.slot)
    }
}

/// A glove entity. Spawned on first connection; never despawned by the plugin, so components a game adds
/// (and the glove's [`GloveSettings`]) survive a disconnect.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Reflect)]
#[require(GloveState, GloveSettings)]
#[reflect(Component, Debug, PartialEq)]
pub struct Glove {
    /// Its identity.
    pub id: GloveId,
}

impl std::fmt::Display for Glove {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.id.fmt(f)
    }
}

/// Marker present while the glove is connected.
#[derive(Component, Clone, Copy, Debug, Default, Reflect)]
#[reflect(Component, Default)]
pub struct GloveConnected;

/// The latest state of a glove.
#[derive(Component, Clone, Debug, Default, Reflect)]
#[reflect(Component, Default, Debug)]
pub struct GloveState {
    /// The latest sample, normalized by its bend range and filtered.
    pub sample: GloveSample,
    /// The latest sample as the source gave it.
    pub raw: GloveSample,
    /// Whether the glove is connected now.
    pub connected: bool,
    /// Samples received since the glove was first seen.
    pub samples: u64,
    /// Reports that could not be decoded and were skipped.
    pub bad_reports: u64,
    /// Times the glove has connected.
    pub connections: u32,
    /// Why it last disconnected.
    pub last_disconnect: Option<String>,
    /// `Time::elapsed_secs_f64` of the frame that delivered the latest sample.
    pub updated_at: f64,
}

/// Per-glove processing settings; kept across disconnects.
#[derive(Component, Clone, Debug, Default, Reflect)]
#[reflect(Component, Default, Debug)]
pub struct GloveSettings {
    /// The 1€ filter's settings.
    pub filter: FilterSettings,
    /// The user's bend ranges; `None` uses raw / 63.
    pub bend_range: Option<BendRange>,
}

/// The settings new glove entities start with.
#[derive(Resource, Clone, Debug, Default, Reflect)]
#[reflect(Resource, Default, Debug)]
pub struct DefaultGloveSettings(pub GloveSettings);

/// The filter state of a glove (reset on reconnect).
#[derive(Component, Clone, Debug, Default)]
pub(crate) struct GloveFilterState(pub GloveFilter);

/// Which entity is which glove.
#[derive(Resource, Debug, Default, Reflect)]
#[reflect(Resource, Default, Debug)]
pub struct GloveRegistry {
    pub(crate) entities: HashMap<GloveId, Entity>,
}

impl GloveRegistry {
    /// The entity of a glove, if it has ever connected.
    pub fn entity(&self, id: GloveId) -> Option<Entity> {
        self.entities.get(&id).copied()
    }

    /// Every known glove.
    pub fn iter(&self) -> impl Iterator<Item = (GloveId, Entity)> + '_ {
        self.entities.iter().map(|(k, v)| (*k, *v))
    }
}
