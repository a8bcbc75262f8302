//! The calibration file: RON, versioned, validated whole on reading, written atomically.

use super::model::{CALIBRATION_VERSION, Calibration};
use thiserror::Error;

/// The `version` of a calibration file, read by deserializing the file's top-level fields (every field but
/// `version` is skipped unparsed), so that an old or newer file says so rather than failing on a field it
/// does not know. `None` when the text is not a calibration-shaped RON struct with a numeric `version`.
pub(crate) fn read_version(text: &str) -> Option<u32> {
    /// A calibration's head: its version alone. The name lets a file that spells `Calibration(...)` parse too.
    #[derive(serde::Deserialize)]
    #[serde(rename = "Calibration")]
    struct Head {
        version: u32,
    }
    ron::from_str::<Head>(text).ok().map(|h| h.version)
}

/// Why a calibration file could not be read or written.
#[derive(Debug, Error)]
pub enum CalibrationFileError {
    /// I/O.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Not valid RON, or not a calibration.
    #[error(
        "{path}: not a valid calibration file: {message}; calibrate again with `puppetry calibrate`"
    )]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A version this build does not read.
    #[error(
        "{path}: calibration format version {found}, this build reads version {CALIBRATION_VERSION}; calibrate again"
    )]
    Version {
        /// The file.
        path: String,
        /// The version found.
        found: u32,
    },
    /// Internally inconsistent.
    #[error("{path}: inconsistent calibration ({message}); calibrate again")]
    Invalid {
        /// The file.
        path: String,
        /// What is inconsistent.
        message: String,
    },
}

impl Calibration {
    /// As RON text.
    ///
    /// # Errors
    /// A value RON cannot write (it has none today; the error is kept rather than an empty text).
    pub fn to_ron(&self) -> Result<String, ron::Error> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(4))
    }

    /// From RON text; `path` names it in errors.
    ///
    /// # Errors
    /// Parse errors, an unsupported version, or an inconsistent calibration.
    pub fn from_ron(text: &str, path: &str) -> Result<Calibration, CalibrationFileError> {
        // The version is checked first, so an old or newer file says so rather than failing on a field.
        if let Some(found) = read_version(text)
            && found != CALIBRATION_VERSION
        {
            return Err(CalibrationFileError::Version {
                path: path.into(),
                found,
            });
        }
        let cal: Calibration = ron::from_str(text).map_err(|e| CalibrationFileError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        cal.validate()
            .map_err(|message| CalibrationFileError::Invalid {
                path: path.into(),
                message,
            })?;
        Ok(cal)
    }

    /// Save as RON (atomically: a crash leaves the old file or the new one; see `glove_data::files`). Nothing
    /// is written when the calibration cannot be serialized.
    ///
    /// # Errors
    /// I/O or serialization errors.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), CalibrationFileError> {
        let path = path.as_ref();
        let io = |message: String| CalibrationFileError::Io {
            path: path.display().to_string(),
            message,
        };
        let text = self
            .to_ron()
            .map_err(|e| io(format!("could not write the calibration as RON: {e}")))?;
        glove_data::files::write_file(path, text.as_bytes()).map_err(|e| io(e.to_string()))
    }

    /// Load from a RON file.
    ///
    /// # Errors
    /// As [`Calibration::from_ron`], plus I/O errors.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Calibration, CalibrationFileError> {
        let path = path.as_ref();
        let text =
            glove_data::files::read_document(path).map_err(|e| CalibrationFileError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        Calibration::from_ron(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::read_version;

    #[test]
    fn the_version_is_the_top_level_field_not_the_first_text_that_says_so() {
        // A comment and a nested field that say "version:" do not decide; the top-level field does.
        let text = "// written by version: 9 of a tool\n(clip_name: \"version: 3\", inner: (version: 4), version: 2)";
        assert_eq!(read_version(text), Some(2));
        assert_eq!(read_version("Calibration(version: 1)"), Some(1));
        // Another type's name, no version, or not RON at all: none.
        assert_eq!(read_version("Profile(version: 1)"), None);
        assert_eq!(read_version("(clip_name: \"x\")"), None);
        assert_eq!(read_version("version: 1"), None);
    }
}
