//! Glove puppetry for [Bevy]: a character with a [`Puppet`] component is calibrated on screen (the reference
//! clip loops while the player mimics it with the glove) and then driven live: each frame the calibrated
//! mapping turns the glove's fingers into joint rotations, written to the joint entities' `Transform`s by
//! name, and into a [`LocomotionIntent`] (speed, turn rate, hop) that the game applies with its own character
//! controller.
//!
//! The math is in [`puppetry_core`]; this crate converts and schedules.
//!
//! Systems run in `Update`, in the chained [`PuppetrySystems`] sets, after the glove input of `PreUpdate` and
//! before transform propagation: a glove sample that arrives before a frame's `PreUpdate` is in that frame's
//! pose.
//!
//! [Bevy]: https://bevy.org

mod asset;
pub mod clip_asset;
mod components;
pub mod convert;
mod stage;
mod systems;
#[cfg(feature = "ui")]
pub mod ui;

pub use asset::{CalibrationAsset, CalibrationAssetLoader, CalibrationLoadError};
pub use clip_asset::{ClipLibrary, ClipLibraryLoader, ClipLibrarySettings, ClipLoadError};
pub use components::StageStep;
pub use components::*;
pub use convert::ToBevy;
pub use puppetry_core;
pub use puppetry_core::blend::BlendRole;
pub use stage::StageEvent;
pub use systems::{find_joints, spawn_puppet, spawn_skeleton, spawn_skeleton_joints, write_pose};

use bevy::prelude::*;

/// Common imports.
pub mod prelude {
    pub use crate::{
        CalibrationAsset, CalibrationFailed, CalibrationFinished, CalibrationStarted,
        LocomotionIntent, Puppet, PuppetCommand, PuppetGlove, PuppetMode, PuppetryPlugin,
        PuppetrySettings, PuppetrySystems,
    };
}

/// The plugin's system sets in `Update`, chained.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PuppetrySystems {
    /// Bind puppets to their joint entities and calibrations.
    Setup,
    /// Run the calibration stage.
    Calibration,
    /// Run the controllers and write joint transforms and locomotion intents.
    Control,
}

/// Adds glove puppetry. Needs `GloveInputPlugin` and an `AssetPlugin` (for saved calibrations).
#[derive(Default)]
pub struct PuppetryPlugin {
    /// Settings of the calibration stage.
    pub settings: PuppetrySettings,
}

impl Plugin for PuppetryPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<CalibrationAsset>()
            .init_asset_loader::<CalibrationAssetLoader>()
            .init_asset::<ClipLibrary>()
            .init_asset_loader::<ClipLibraryLoader>()
            .insert_resource(self.settings.clone())
            .add_message::<CalibrationStarted>()
            .add_message::<CalibrationFinished>()
            .add_message::<CalibrationFailed>()
            .add_message::<PuppetCommand>()
            .configure_sets(
                Update,
                (
                    PuppetrySystems::Setup,
                    PuppetrySystems::Calibration,
                    PuppetrySystems::Control,
                )
                    .chain(),
            )
            .add_systems(
                Update,
                (
                    systems::resolve_clip_assets,
                    systems::bind_joints,
                    systems::load_calibrations,
                    systems::give_bend_ranges,
                )
                    .chain()
                    .in_set(PuppetrySystems::Setup),
            )
            .add_systems(
                Update,
                (systems::handle_commands, systems::run_calibration_stage)
                    .chain()
                    .in_set(PuppetrySystems::Calibration),
            )
            .add_systems(
                Update,
                (systems::run_controllers, systems::write_joint_transforms)
                    .chain()
                    .in_set(PuppetrySystems::Control),
            );
    }
}
