//! The calibration's options: period detection, tolerances, the thresholds that decide whether the user
//! mimicked at all, and the control settings stored with the result.

use super::model::ControlSettings;
use crate::reference::PrepareOptions;
use crate::signal::PeriodSettings;

/// Calibration options.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// Period detection.
    pub periods: PeriodSettings,
    /// Control settings to store.
    pub control: ControlSettings,
    /// Tolerance on the period ratios for classification and for the finger-vs-clip check.
    pub period_tolerance: f64,
    /// How a clip given to [`calibrate`](crate::calibrate) is prepared as a reference.
    pub prepare: PrepareOptions,
    /// The lowest mean cosine between a finger's velocity and its primary limb's that counts as a match
    /// ([`MIN_MATCH_SCORE`]).
    pub min_match_score: f64,
    /// A finger moves when its bend swings by at least this (0..1, between the 3rd and 97th percentiles;
    /// default 4 steps of the P5's 63).
    pub min_finger_swing: f64,
    /// The wrist moves (a hop) when its height swings by at least this, metres (default 0.01).
    pub min_wrist_swing: f64,
    /// The user's lag behind the screen is searched over this range, in clip periods (default -0.15 to 0.35:
    /// a little ahead, up to a third of a cycle behind).
    pub lag_search: (f64, f64),
    /// Only limbs moving at least this fraction of the fastest limb's mean speed decide the lag and can be a
    /// finger's primary limb (default 0.3).
    pub limb_speed_fraction: f64,
    /// Standard deviation of the centred smoothing of the finger values the mapping functions are fitted to,
    /// seconds (default 0.025; 0 for none).
    pub fit_smoothing_s: f64,
    /// Whether the calibration also tries [`WIDER_TURN`] times the control's direction hysteresis (the width of
    /// the soft turn between the rising and falling mappings at a finger's tip and pit) and keeps it where
    /// that measures closer on cycles each fit never saw (default on). Off: `control.hysteresis` as given.
    pub choose_hysteresis: bool,
    /// Whether the calibration also tries carrying the limb through the fingers' turns
    /// ([`ControlSettings::carry_turns`]), at the hysteresis chosen, and keeps it where that measures closer on
    /// cycles each fit never saw (default on). Off: `control.carry_turns` as given.
    pub choose_carry: bool,
}

/// The wider turn the calibration tries ([`CalibrationOptions::choose_hysteresis`]): twice the given
/// hysteresis, at most [`MAX_CHOSEN_HYSTERESIS`].
pub const WIDER_TURN: f64 = 2.0;

/// The widest hysteresis the choice gives, as a fraction of the finger's range.
pub const MAX_CHOSEN_HYSTERESIS: f64 = 0.3;

/// The default [`CalibrationOptions::min_match_score`]: a finger whose best limb agrees with it in direction
/// less than this on average (1 is always the same direction, 0 unrelated) followed nothing on screen.
pub const MIN_MATCH_SCORE: f64 = 0.3;

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            periods: PeriodSettings::default(),
            control: ControlSettings::default(),
            period_tolerance: 0.15,
            prepare: PrepareOptions::default(),
            min_match_score: MIN_MATCH_SCORE,
            min_finger_swing: 4.0 / 63.0,
            min_wrist_swing: 0.01,
            lag_search: (-0.15, 0.35),
            limb_speed_fraction: 0.3,
            fit_smoothing_s: 0.025,
            choose_hysteresis: true,
            choose_carry: true,
        }
    }
}
