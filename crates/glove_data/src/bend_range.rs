//! Bend ranges: each finger's raw range, from the "open the hand, make a fist" step (stored per user by
//! `glove_device::BendRangeStore` and in puppetry profiles).

use crate::sample::{FINGER_COUNT, Finger, GloveSample, RAW_BEND_MAX};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

/// Smallest raw range (of 0..=63) a finger must cover for its bend range to be usable.
pub const MIN_BEND_RANGE: u8 = 8;

/// Version of the bend range file format.
pub const BEND_RANGE_VERSION: u32 = 1;

/// Per-finger raw bend range: `min` maps to 0, `max` to 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct BendRange {
    /// File format version.
    pub version: u32,
    /// Raw value of each finger held straight.
    pub min: [u8; FINGER_COUNT],
    /// Raw value of each finger fully bent.
    pub max: [u8; FINGER_COUNT],
}

impl Default for BendRange {
    /// The full 0..=63 range for every finger.
    fn default() -> Self {
        BendRange {
            version: BEND_RANGE_VERSION,
            min: [0; FINGER_COUNT],
            max: [RAW_BEND_MAX; FINGER_COUNT],
        }
    }
}

/// Why a bend range could not be made, read or written.
#[derive(Debug, Error)]
pub enum BendRangeError {
    /// No sample was observed.
    #[error(
        "no glove samples were recorded while measuring the bend range; check that the glove is connected"
    )]
    NoSamples,
    /// Some fingers hardly moved.
    #[error(
        "these fingers hardly moved while measuring the bend range: {}; make a tight fist, then open the hand fully, and try again",
        .0.iter().map(|(f, r)| format!("{f} (range {r} of 63)")).collect::<Vec<_>>().join(", ")
    )]
    FingersDidNotMove(Vec<(Finger, u8)>),
    /// A user name that cannot be a file name.
    #[error("invalid user name {0:?}: use letters, digits, '-' and '_' (1 to 64 characters)")]
    BadUserName(String),
    /// A bend range file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A bend range file is not valid.
    #[error(
        "{path}: not a valid bend range file ({message}); delete it and measure the bend range again"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

impl BendRange {
    /// Normalized bends (0..=1, clamped) of raw values under this bend range.
    pub fn normalize(&self, raw: [u8; FINGER_COUNT]) -> [f32; FINGER_COUNT] {
        std::array::from_fn(|i| {
            let lo = f32::from(self.min[i]);
            let hi = f32::from(self.max[i]);
            if hi <= lo {
                return 0.0;
            }
            ((f32::from(raw[i]) - lo) / (hi - lo)).clamp(0.0, 1.0)
        })
    }

    /// Rewrite a sample's normalized bends from its raw bends under this bend range.
    pub fn apply(&self, sample: &mut GloveSample) {
        sample.bends = self.normalize(sample.raw_bends);
    }

    /// Check a bend range read from a file: the supported version, and each finger's `min < max <= 63`.
    ///
    /// # Errors
    /// What is wrong, in words (the caller adds the file).
    pub fn validate(&self) -> Result<(), String> {
        if self.version != BEND_RANGE_VERSION {
            return Err(format!(
                "version {} is not the supported version {BEND_RANGE_VERSION}",
                self.version
            ));
        }
        for i in 0..FINGER_COUNT {
            if self.max[i] > RAW_BEND_MAX || self.min[i] >= self.max[i] {
                return Err(format!(
                    "finger {} has range {}..{}",
                    Finger::ALL[i],
                    self.min[i],
                    self.max[i]
                ));
            }
        }
        Ok(())
    }
}

/// Watches samples during the "make a fist, open the hand" step and produces a [`BendRange`].
#[derive(Clone, Debug, Default)]
pub struct BendRangeRecorder {
    range: Option<([u8; FINGER_COUNT], [u8; FINGER_COUNT])>,
    samples: usize,
}

impl BendRangeRecorder {
    /// A recorder that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Observe one sample.
    pub fn observe(&mut self, sample: &GloveSample) {
        self.samples += 1;
        let (lo, hi) = self
            .range
            .get_or_insert((sample.raw_bends, sample.raw_bends));
        for i in 0..FINGER_COUNT {
            lo[i] = lo[i].min(sample.raw_bends[i]);
            hi[i] = hi[i].max(sample.raw_bends[i]);
        }
    }

    /// Samples observed so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The bend range, or an error naming the fingers that did not move enough. Fingers listed in
    /// `optional` (e.g. a thumb the game does not use) fall back to the full range instead of failing.
    ///
    /// # Errors
    /// [`BendRangeError::NoSamples`] or [`BendRangeError::FingersDidNotMove`].
    pub fn finish(&self, optional: &[Finger]) -> Result<BendRange, BendRangeError> {
        let (lo, hi) = self.range.ok_or(BendRangeError::NoSamples)?;
        let mut range = BendRange::default();
        let mut still = Vec::new();
        for f in Finger::ALL {
            let i = f.index();
            let swing = hi[i] - lo[i];
            if swing >= MIN_BEND_RANGE {
                range.min[i] = lo[i];
                range.max[i] = hi[i];
            } else if !optional.contains(&f) {
                still.push((f, swing));
            }
        }
        if still.is_empty() {
            Ok(range)
        } else {
            Err(BendRangeError::FingersDidNotMove(still))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(raw: [u8; 5]) -> GloveSample {
        GloveSample::from_raw_bends(0.0, raw)
    }

    #[test]
    fn fist_and_open_hand_give_ranges() {
        let mut c = BendRangeRecorder::new();
        c.observe(&sample([5, 4, 6, 8, 10]));
        c.observe(&sample([50, 60, 58, 55, 40]));
        let range = c.finish(&[]).unwrap();
        assert_eq!(range.min, [5, 4, 6, 8, 10]);
        assert_eq!(range.max, [50, 60, 58, 55, 40]);
        assert_eq!(
            range.normalize([5, 60, 32, 0, 63]),
            [0.0, 1.0, 0.5, 0.0, 1.0]
        );
    }

    #[test]
    fn still_fingers_are_named() {
        let mut c = BendRangeRecorder::new();
        c.observe(&sample([5, 4, 6, 8, 10]));
        c.observe(&sample([7, 60, 58, 12, 40]));
        let err = c.finish(&[]).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("thumb (range 2 of 63)") && msg.contains("ring (range 4 of 63)"),
            "{msg}"
        );
        assert!(msg.contains("make a tight fist"));
        // An optional thumb falls back to the full range.
        let err = c.finish(&[Finger::Thumb]).unwrap_err().to_string();
        assert!(!err.contains("thumb"));
        assert!(matches!(
            BendRangeRecorder::new().finish(&[]),
            Err(BendRangeError::NoSamples)
        ));
    }
}
