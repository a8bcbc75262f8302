//! What a sensing glove produces, independent of any device or engine.
//!
//! The vocabulary shared by the device layer (`glove_device`), the puppetry core (`puppetry_core`) and the
//! Bevy plugins:
//!
//! - [`GloveSample`]: one reading of a glove (finger bends, wrist pose, buttons), whatever produced it.
//! - [`recording`]: the glove recording CSV format, a reader with line-numbered errors, a writer and replay.
//! - [`filter`]: the 1€ filter for bends and wrist pose.
//! - [`script`]: values scripted over time (a tempo, a turn) for synthetic gloves and simulated players.
//! - [`random`]: a seeded generator, so that synthetic runs repeat exactly.
//! - [`angle`]: angle wrapping.
//! - [`bend_range`]: each finger's raw range, measured per user, that normalizes its bends.
//! - [`validity`]: the one set of ranges and time rules every sample the project keeps must meet.
//! - [`files`]: writes that never leave a partial file or overwrite an input.
//! - [`options`]: command-line numbers checked where they are parsed (finite, in range, with the unit).

pub mod angle;
pub mod bend_range;
pub mod files;
pub mod filter;
pub mod options;
pub mod random;
pub mod recording;
pub mod sample;
pub mod script;
pub mod validity;

pub use bend_range::{BendRange, BendRangeError, BendRangeRecorder};
pub use filter::{FilterSettings, GloveFilter, OneEuroFilter, OneEuroParams};
pub use random::SplitMix64;
pub use recording::{CycleWindow, Recording, RecordingError, RecordingWriter, Replayer};
pub use sample::{
    Buttons, FINGER_COUNT, Finger, GloveSample, Hand, Orientation, RAW_BEND_MAX, WristPose,
};
pub use script::{Script, ScriptParseError};
pub use validity::{SampleClock, SampleError};
