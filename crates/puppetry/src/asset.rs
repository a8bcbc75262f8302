use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use puppetry_core::{Calibration, CompiledCalibration};
use thiserror::Error;

/// A calibration as an asset: a saved `*.calibration.ron` loaded through Bevy's asset system, or one added with
/// [`CalibrationAsset::new`]. It is compiled once, so every puppet started from one asset shares one copy of
/// its mapping functions (as the animation players of one clip share the clip).
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CalibrationAsset(CompiledCalibration);

impl CalibrationAsset {
    /// Compile a calibration into an asset.
    pub fn new(calibration: Calibration) -> Self {
        CalibrationAsset(CompiledCalibration::new(calibration))
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        self.0.calibration()
    }

    /// The compiled form that puppets' controllers share.
    pub fn compiled(&self) -> &CompiledCalibration {
        &self.0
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
}

/// Loads `*.calibration.ron` files.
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
        Ok(CalibrationAsset::new(Calibration::from_ron(&text, &path)?))
    }

    fn extensions(&self) -> &[&str] {
        &["calibration.ron"]
    }
}
