use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use glove_device::BendRange;
use puppetry_core::{Calibration, CompiledCalibration, Profile};
use thiserror::Error;

/// Saved calibrations as an asset: a `*.calibration.ron` (one clip) or a player profile `*.profile.ron`
/// (every clip of a character and the player's bend range, [`Profile`]) loaded through Bevy's asset system,
/// or one made with [`CalibrationAsset::new`] or [`CalibrationAsset::from_profile`]. Each calibration is
/// compiled once, so every puppet started from one asset shares one copy of its mapping functions (as the
/// animation players of one clip share the clip).
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CalibrationAsset {
    compiled: Vec<CompiledCalibration>,
    bend_range: Option<BendRange>,
}

impl CalibrationAsset {
    /// Compile a calibration into an asset.
    pub fn new(calibration: Calibration) -> Self {
        CalibrationAsset {
            compiled: vec![CompiledCalibration::new(calibration)],
            bend_range: None,
        }
    }

    /// Compile a profile's calibrations into an asset that also carries its bend range.
    ///
    /// # Panics
    /// Never for a profile that [`Profile::validate`] accepts (one calibration at least), which every loaded
    /// profile is; an empty profile panics.
    pub fn from_profile(profile: Profile) -> Self {
        assert!(
            !profile.calibrations.is_empty(),
            "a profile holds one calibration at least"
        );
        CalibrationAsset {
            compiled: profile
                .calibrations
                .into_iter()
                .map(CompiledCalibration::new)
                .collect(),
            bend_range: profile.bend_range,
        }
    }

    /// The first calibration (the only one of a `*.calibration.ron`).
    pub fn calibration(&self) -> &Calibration {
        self.compiled[0].calibration()
    }

    /// The first calibration's compiled form that puppets' controllers share.
    pub fn compiled(&self) -> &CompiledCalibration {
        &self.compiled[0]
    }

    /// Every calibration, compiled.
    pub fn all_compiled(&self) -> &[CompiledCalibration] {
        &self.compiled
    }

    /// The compiled calibration of the clip named `clip_name`.
    pub fn compiled_for(&self, clip_name: &str) -> Option<&CompiledCalibration> {
        self.compiled
            .iter()
            .find(|c| c.calibration().clip_name == clip_name)
    }

    /// The player's bend range, if the profile has one.
    pub fn bend_range(&self) -> Option<BendRange> {
        self.bend_range
    }
}

impl From<Calibration> for CalibrationAsset {
    fn from(calibration: Calibration) -> Self {
        CalibrationAsset::new(calibration)
    }
}

/// Why a calibration asset could not be loaded.
#[derive(Debug, Error)]
pub enum CalibrationLoadError {
    /// Reading failed.
    #[error("cannot read calibration: {0}")]
    Io(#[from] std::io::Error),
    /// The file is not a valid calibration.
    #[error(transparent)]
    Invalid(#[from] puppetry_core::calibration::CalibrationFileError),
    /// The file is not a valid player profile.
    #[error(transparent)]
    InvalidProfile(#[from] puppetry_core::ProfileError),
}

/// Loads `*.calibration.ron` and `*.profile.ron` files (either kind, whatever the name says: the contents
/// tell).
#[derive(Default, TypePath)]
pub struct CalibrationAssetLoader;

impl AssetLoader for CalibrationAssetLoader {
    type Asset = CalibrationAsset;
    type Settings = ();
    type Error = CalibrationLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<CalibrationAsset, CalibrationLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let text = String::from_utf8_lossy(&bytes);
        let path = load_context.path().to_string();
        // A lone calibration's error stays a calibration error.
        match Profile::parse(&text, &path) {
            Ok(profile) => Ok(CalibrationAsset::from_profile(profile)),
            Err(puppetry_core::ProfileError::Calibration(e)) => Err(e.into()),
            Err(e) => Err(e.into()),
        }
    }

    fn extensions(&self) -> &[&str] {
        &["calibration.ron", "profile.ron"]
    }
}
