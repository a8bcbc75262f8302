//! The recording format's header and why a recording could not be read or written.

use std::path::PathBuf;
use thiserror::Error;

/// The header the writer produces.
pub const HEADER: &str =
    "time_s,thumb,index,middle,ring,pinky,x,y,z,yaw,pitch,roll,buttons,joy_x,joy_y";

/// Why a recording could not be read or written.
#[derive(Debug, Error)]
pub enum RecordingError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The file has no header row.
    #[error("{path}: empty file; a glove recording starts with the header row `{HEADER}`")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A required column is missing from the header.
    #[error(
        "{path}:{line}: header has no `{column}` column; a glove recording needs time_s and the five finger columns ({HEADER})"
    )]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The header's line number.
        line: usize,
        /// The missing column.
        column: String,
    },
    /// A row has a bad value.
    #[error("{path}:{line}: column `{column}`: {problem}")]
    BadValue {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// The column.
        column: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The recording has a header but no rows.
    #[error("{path}: the recording has no samples")]
    NoSamples {
        /// The file.
        path: PathBuf,
    },
    /// The header is not comma-separated.
    #[error(
        "{path}:{line}: the header is separated by {separator}; a glove recording is comma-separated (CSV): \
         save it with commas, e.g. `tr '{raw}' ','`"
    )]
    Separator {
        /// The file.
        path: PathBuf,
        /// The header's line number.
        line: usize,
        /// The separator found, in words.
        separator: String,
        /// The separator character.
        raw: char,
    },
    /// A sample in memory that a recording cannot hold (found before saving: nothing is written).
    #[error("{path}: sample {index} (row {}) cannot be saved: {problem}; nothing was written", index + 2)]
    Unsavable {
        /// The file that was to be written.
        path: PathBuf,
        /// The sample's index, from 0.
        index: usize,
        /// What is wrong with it.
        problem: crate::validity::SampleError,
    },
    /// The timestamps are not in seconds.
    #[error("{path}: {problem}")]
    Timing {
        /// The file.
        path: PathBuf,
        /// What is wrong, and the likely cause.
        problem: String,
    },
}
