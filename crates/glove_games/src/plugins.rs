//! The games' plugins as one group, the same for the window and for headless runs.

use crate::controls::ControlsPlugin;
use crate::feedback::CollisionFeedbackPlugin;
use crate::game::GamePlugin;
use crate::hop::HopPlugin;
use crate::level::Level;
use crate::maze::MazePlugin;
use crate::sound::SoundCuePlugin;
use crate::zigzag::ZigzagPlugin;
use bevy::app::{PluginGroup, PluginGroupBuilder};
use glove_input::GloveInputPlugin;
use puppetry::{PuppetryPlugin, PuppetrySettings};

/// Everything a game needs besides Bevy's own plugins and the window: glove input (its sources added by the
/// games' flow), puppetry with `puppetry` settings, the simulation of `level`, the three games' rules, the
/// controls and the sound cues. The windowed app ([`crate::play`]) and the headless ones
/// ([`crate::headless`]) add this same group.
pub struct GamesPlugins {
    /// The level to play first.
    pub level: Level,
    /// The puppetry plugin's settings (the window counts down; headless runs accept calibrations and fit
    /// within the frame).
    pub puppetry: PuppetrySettings,
}

impl PluginGroup for GamesPlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(GloveInputPlugin::empty())
            .add(PuppetryPlugin {
                settings: self.puppetry,
            })
            .add(GamePlugin { level: self.level })
            .add(HopPlugin)
            .add(ZigzagPlugin)
            .add(MazePlugin)
            .add(ControlsPlugin)
            .add(CollisionFeedbackPlugin)
            .add(SoundCuePlugin)
    }
}
