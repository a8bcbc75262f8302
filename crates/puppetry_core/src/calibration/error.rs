//! Why calibration failed, in words for the user.

use crate::analysis::ClipError;
use glove_data::Finger;
use thiserror::Error;

/// Why calibration failed, in words for the user.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// The reference clip is unusable.
    #[error(transparent)]
    Clip(#[from] ClipError),
    /// The recording is too short.
    #[error(
        "the recording is only {seconds:.1} s long; mimic the clip for at least {needed:.1} s (a few cycles)"
    )]
    TooShort {
        /// Its length.
        seconds: f64,
        /// What is needed.
        needed: f64,
    },
    /// Nothing moved.
    #[error(
        "the glove barely moved during calibration (largest finger swing {finger_range:.0} of 63, wrist {wrist_mm:.0} mm); \
         mimic the character's walk: move the index and middle fingers back and forth like its legs"
    )]
    FlatSignal {
        /// Largest raw finger range.
        finger_range: f64,
        /// Wrist height range, mm.
        wrist_mm: f64,
    },
    /// Only one finger moved.
    #[error(
        "only the {0} finger moved rhythmically; walk two fingers alternately (index and middle), one per leg, \
         following the character on screen"
    )]
    OneFingerOnly(Finger),
    /// Fingers moved, but with no rhythm.
    #[error(
        "the fingers moved, but with no regular rhythm; follow the character's steps on screen, one finger step per \
         leg step, for several cycles"
    )]
    NoPeriod,
    /// The rhythm does not match the clip.
    #[error(
        "your fingers moved with a period of {finger:.2} s, but the clip's gait cycle is {clip:.2} s; follow the \
         character on screen: one full back-and-forth of each finger per cycle of its legs"
    )]
    PeriodMismatch {
        /// The fingers' period.
        finger: f64,
        /// The clip's.
        clip: f64,
    },
    /// Not enough cycles.
    #[error(
        "the recording holds only {cycles:.1} cycles of mimicry; record at least 2 (5 or more is better)"
    )]
    TooFewCycles {
        /// Cycles found.
        cycles: f64,
    },
    /// A finger matched no limb.
    #[error(
        "the {0} finger's motion matched none of the character's limbs; move the fingers like the legs: extend a finger \
         as its leg swings forward"
    )]
    UnmatchedFinger(Finger),
    /// The best limb a finger matched agrees with it too little.
    #[error(
        "the {finger} finger's motion agrees with its best limb ({limb}) only {score:.2} on average (at least \
         {needed:.2} is needed; 1 is the same direction throughout); extend the finger as that leg swings forward \
         and bend it as the leg pushes back, in time with the character"
    )]
    WeakMatch {
        /// The finger.
        finger: Finger,
        /// Its best limb.
        limb: String,
        /// The mean cosine.
        score: f64,
        /// The threshold.
        needed: f64,
    },
    /// No leg coordinate is driven: the profile would move nothing.
    #[error(
        "no coordinate of the legs ({limbs}) follows the fingers: the clip's leg joints have no period matching \
         the {period:.2} s gait cycle; use a clip of steady, cyclic locomotion (walk, run, trot, hop)"
    )]
    NothingDriven {
        /// The legs looked at.
        limbs: String,
        /// The gait cycle.
        period: f64,
    },
    /// The fitted calibration failed its own check (corrupt values in the recording or the clip).
    #[error(
        "the calibration came out invalid ({0}); the recording or the clip holds corrupt values: record again"
    )]
    Invalid(String),
    /// Synchronization failed.
    #[error(
        "could not line up the finger cycles with the clip's cycles; mimic more steadily and try again"
    )]
    NoSync,
}
