use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use puppetry_core::Calibration;
use thiserror::Error;

/// A saved calibration (`*.calibration.ron`), loaded through Bevy's asset system.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CalibrationAsset(pub Calibration);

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
        Ok(CalibrationAsset(Calibration::from_ron(&text, &path)?))
    }

    fn extensions(&self) -> &[&str] {
        &["calibration.ron"]
    }
}
