//! Reference clips as Bevy assets: a BVH file, or every animation of a glTF file, loaded through the
//! `AssetServer` as a [`ClipLibrary`], with hot reload.
//!
//! ```no_run
//! # use bevy::prelude::*;
//! # use puppetry::{ClipLibrary, Puppet};
//! fn spawn(mut commands: Commands, server: Res<AssetServer>) {
//!     // A BVH file: its extension picks the loader.
//!     let walk: Handle<ClipLibrary> = server.load("clips/walk.bvh");
//!     commands.spawn(Puppet::from_asset(walk, None));
//!     // A glTF file: ask for a `ClipLibrary` by type (Bevy's glTF loader keeps the scenes of the same file).
//!     let fox: Handle<ClipLibrary> = server.load("Fox.glb");
//!     commands.spawn(Puppet::from_asset(fox, Some("Walk")));
//! }
//! ```

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use puppetry_core::{BvhError, Clip, GltfError};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;
use thiserror::Error;

/// The clips of one file: a BVH file's one clip (named after the file), or every animation of a glTF file (by
/// name; `#INDEX` for unnamed ones), resampled at [`ClipLibrarySettings::fps`].
#[derive(Asset, TypePath, Debug, Clone)]
pub struct ClipLibrary {
    clips: Vec<(String, Arc<Clip>)>,
    skipped: Vec<(String, String)>,
}

impl ClipLibrary {
    /// A library of the given clips, in order.
    pub fn new(clips: Vec<(String, Arc<Clip>)>) -> Self {
        ClipLibrary {
            clips,
            skipped: Vec::new(),
        }
    }

    /// The file's animations that are not reference clips (they animate none of the skeleton's joints: a
    /// morph-target animation, say), with why.
    pub fn skipped(&self) -> &[(String, String)] {
        &self.skipped
    }

    /// The clip named `name`, or for `None` the first.
    pub fn get(&self, name: Option<&str>) -> Option<&Arc<Clip>> {
        match name {
            None => self.clips.first().map(|(_, c)| c),
            Some(n) => self.clips.iter().find(|(k, _)| k == n).map(|(_, c)| c),
        }
    }

    /// The clips' names, in the file's order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.clips.iter().map(|(n, _)| n.as_str())
    }
}

/// How a [`ClipLibrary`] is loaded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipLibrarySettings {
    /// The rate a glTF animation is resampled at, frames per second (BVH clips keep their own).
    pub fps: f64,
}

impl Default for ClipLibrarySettings {
    fn default() -> Self {
        ClipLibrarySettings { fps: 60.0 }
    }
}

/// Why a clip file could not be loaded as a [`ClipLibrary`]. The message names the file and says what to do.
#[derive(Debug, Error)]
pub enum ClipLoadError {
    /// Reading the file, or a buffer a `.gltf` names, failed.
    #[error("cannot read clip file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// A BVH file that is not valid.
    #[error(transparent)]
    Bvh(#[from] BvhError),
    /// A glTF file, or one of its animations, that cannot be used.
    #[error(transparent)]
    Gltf(#[from] GltfError),
    /// A glTF file without animations.
    #[error("{path}: the file has no animation to use as a reference clip{why}")]
    NoAnimation {
        /// The file.
        path: String,
        /// Why its animations were left out, if it has any.
        why: String,
    },
}

/// Loads `*.bvh` files, and glTF files asked for as a [`ClipLibrary`] (by type: the extension `glb` stays Bevy's
/// glTF loader's), telling them apart by their bytes.
#[derive(Default, TypePath)]
pub struct ClipLibraryLoader;

impl AssetLoader for ClipLibraryLoader {
    type Asset = ClipLibrary;
    type Settings = ClipLibrarySettings;
    type Error = ClipLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &ClipLibrarySettings,
        load_context: &mut LoadContext<'_>,
    ) -> Result<ClipLibrary, ClipLoadError> {
        let path = load_context.path().to_string();
        let io = |message: String| ClipLoadError::Io {
            path: path.clone(),
            message,
        };
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| io(e.to_string()))?;
        let first = bytes.iter().find(|b| !b.is_ascii_whitespace()).copied();
        if bytes.starts_with(b"glTF") || first == Some(b'{') {
            return load_gltf(&bytes, &path, settings, load_context).await;
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            io(format!(
                "not UTF-8 text at byte {} (neither a BVH nor a glTF file)",
                e.utf8_error().valid_up_to()
            ))
        })?;
        let clip = puppetry_core::parse_bvh(&text, &path, Default::default())?;
        Ok(ClipLibrary::new(vec![(clip.name.clone(), Arc::new(clip))]))
    }

    fn extensions(&self) -> &[&str] {
        &["bvh"]
    }
}

async fn load_gltf(
    bytes: &[u8],
    path: &str,
    settings: &ClipLibrarySettings,
    load_context: &mut LoadContext<'_>,
) -> Result<ClipLibrary, ClipLoadError> {
    // A `.gltf` names its buffers by URI, relative to itself: read them through the asset source first.
    let folder = load_context
        .path()
        .path()
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let mut buffers = HashMap::new();
    for uri in puppetry_core::gltf_import::gltf_buffer_uris(bytes, path)? {
        let data = load_context
            .read_asset_bytes(folder.join(&uri))
            .await
            .map_err(|e| ClipLoadError::Io {
                path: path.to_owned(),
                message: format!("buffer {uri}: {e}"),
            })?;
        buffers.insert(uri, data);
    }
    // The document is parsed once for all its clips, so each buffer is read (and copied) once.
    let mut read = |uri: &str| {
        buffers
            .get(uri)
            .cloned()
            .ok_or_else(|| format!("buffer {uri} was not read"))
    };
    let all = puppetry_core::gltf_import::load_gltf_clips_from_bytes(
        bytes,
        path,
        settings.fps,
        &mut read,
    )?;
    let (mut clips, mut skipped) = (Vec::with_capacity(all.len()), Vec::new());
    for (name, result) in all {
        match result {
            Ok(clip) => clips.push((name, Arc::new(clip))),
            Err(e @ GltfError::EmptyClip { .. }) => skipped.push((name, e.to_string())),
            Err(e) => return Err(e.into()),
        }
    }
    if clips.is_empty() {
        let why = skipped
            .iter()
            .map(|(_, e)| format!("; {e}"))
            .collect::<String>();
        return Err(ClipLoadError::NoAnimation {
            path: path.to_owned(),
            why,
        });
    }
    Ok(ClipLibrary { clips, skipped })
}
