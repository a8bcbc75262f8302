//! The 1€ filter (Casiez, Roussel & Vogel, CHI 2012) for bends and wrist pose.
//!
//! A first-order low-pass filter whose cutoff rises with the signal's speed: at rest it removes jitter
//! (cutoff `min_cutoff`), in motion it follows closely (cutoff `min_cutoff + beta * |speed|`), so a finger that
//! starts moving is not held back.

use crate::sample::{FINGER_COUNT, GloveSample, Orientation, WristPose};
use serde::{Deserialize, Serialize};

/// The two parameters of the 1€ filter, and the cutoff of its speed estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct OneEuroParams {
    /// Cutoff at rest, Hz. Lower removes more jitter when still.
    pub min_cutoff: f64,
    /// Speed coefficient, cutoff Hz per (unit / s). Higher follows fast motion more closely.
    pub beta: f64,
    /// Cutoff of the speed estimate, Hz.
    pub derivative_cutoff: f64,
}

impl OneEuroParams {
    /// Settings for normalized bends (0..=1), tuned so that a finger starting to move from rest lags the raw
    /// signal by at most one sample at 60 Hz (see the `rest_to_motion_lag` test and docs/benchmarks.md).
    pub const BENDS: OneEuroParams = OneEuroParams {
        min_cutoff: 1.5,
        beta: 30.0,
        derivative_cutoff: 10.0,
    };
    /// Settings for wrist position in metres.
    pub const POSITION: OneEuroParams = OneEuroParams {
        min_cutoff: 1.0,
        beta: 60.0,
        derivative_cutoff: 10.0,
    };
    /// Settings for wrist angles in degrees.
    pub const ANGLES: OneEuroParams = OneEuroParams {
        min_cutoff: 1.0,
        beta: 0.3,
        derivative_cutoff: 10.0,
    };
}

/// Smoothing factor of a first-order low-pass at `cutoff` Hz for a step of `dt` seconds.
fn alpha(cutoff: f64, dt: f64) -> f64 {
    let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff.max(1e-6));
    1.0 / (1.0 + tau / dt)
}

/// A 1€ filter for one scalar signal.
#[derive(Clone, Copy, Debug)]
pub struct OneEuroFilter {
    /// Its parameters; may be changed between samples.
    pub params: OneEuroParams,
    state: Option<(f64, f64, f64)>, // (last time, filtered value, filtered speed)
}

impl OneEuroFilter {
    /// A filter with no history.
    pub fn new(params: OneEuroParams) -> Self {
        OneEuroFilter {
            params,
            state: None,
        }
    }

    /// Forget the history (the next value passes through unchanged).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Filter `value` observed at `time` seconds. A non-increasing time is treated as a 1/60 s step; a
    /// non-finite value is ignored and the last output returned.
    pub fn filter(&mut self, time: f64, value: f64) -> f64 {
        let Some((t0, x0, dx0)) = self.state else {
            if value.is_finite() {
                self.state = Some((time, value, 0.0));
            }
            return value;
        };
        if !value.is_finite() {
            return x0;
        }
        let dt = if time > t0 { time - t0 } else { 1.0 / 60.0 };
        let dx = (value - x0) / dt;
        let edx = dx0 + alpha(self.params.derivative_cutoff, dt) * (dx - dx0);
        let cutoff = self.params.min_cutoff + self.params.beta * edx.abs();
        let x = x0 + alpha(cutoff, dt) * (value - x0);
        self.state = Some((t0.max(time), x, edx));
        x
    }
}

/// Which parts of a sample to smooth, and how.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct FilterSettings {
    /// Whether filtering is on at all.
    pub enabled: bool,
    /// For normalized bends.
    pub bends: OneEuroParams,
    /// For wrist position.
    pub position: OneEuroParams,
    /// For wrist yaw, pitch and roll.
    pub angles: OneEuroParams,
}

impl Default for FilterSettings {
    fn default() -> Self {
        FilterSettings {
            enabled: true,
            bends: OneEuroParams::BENDS,
            position: OneEuroParams::POSITION,
            angles: OneEuroParams::ANGLES,
        }
    }
}

/// Filters every channel of a glove's samples: five bends, wrist position and orientation.
#[derive(Clone, Debug)]
pub struct GloveFilter {
    settings: FilterSettings,
    bends: [OneEuroFilter; FINGER_COUNT],
    position: [OneEuroFilter; 3],
    angles: [OneEuroFilter; 3],
    last_angles: Option<[f64; 3]>,
}

impl GloveFilter {
    /// A filter with the given settings.
    pub fn new(settings: FilterSettings) -> Self {
        GloveFilter {
            settings,
            bends: [OneEuroFilter::new(settings.bends); FINGER_COUNT],
            position: [OneEuroFilter::new(settings.position); 3],
            angles: [OneEuroFilter::new(settings.angles); 3],
            last_angles: None,
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> FilterSettings {
        self.settings
    }

    /// Change the settings, keeping the history.
    pub fn set_settings(&mut self, settings: FilterSettings) {
        self.settings = settings;
        self.bends
            .iter_mut()
            .for_each(|f| f.params = settings.bends);
        self.position
            .iter_mut()
            .for_each(|f| f.params = settings.position);
        self.angles
            .iter_mut()
            .for_each(|f| f.params = settings.angles);
    }

    /// Forget the history (after a disconnect, or a jump in time).
    pub fn reset(&mut self) {
        self.bends.iter_mut().for_each(OneEuroFilter::reset);
        self.position.iter_mut().for_each(OneEuroFilter::reset);
        self.angles.iter_mut().for_each(OneEuroFilter::reset);
        self.last_angles = None;
    }

    /// Filter one sample. Raw bends are kept as reported; normalized bends and the wrist are smoothed.
    /// Angles are unwrapped before filtering so that yaw passing +-180 degrees does not swing through zero.
    pub fn apply(&mut self, sample: &GloveSample) -> GloveSample {
        if !self.settings.enabled {
            return *sample;
        }
        let mut out = *sample;
        let t = sample.time;
        for (i, f) in self.bends.iter_mut().enumerate() {
            out.bends[i] = f.filter(t, f64::from(sample.bends[i])).clamp(0.0, 1.0) as f32;
        }
        match sample.wrist {
            None => {
                // Tracking lost: start afresh when it returns, rather than sliding from a stale pose.
                self.position.iter_mut().for_each(OneEuroFilter::reset);
                self.angles.iter_mut().for_each(OneEuroFilter::reset);
                self.last_angles = None;
            }
            Some(w) => {
                let mut pose = WristPose {
                    position: w.position,
                    orientation: w.orientation,
                };
                for (k, f) in self.position.iter_mut().enumerate() {
                    pose.position[k] = f.filter(t, f64::from(w.position[k])) as f32;
                }
                if let Some(o) = w.orientation {
                    let mut a = [f64::from(o.yaw), f64::from(o.pitch), f64::from(o.roll)];
                    if let Some(prev) = self.last_angles {
                        for k in 0..3 {
                            while a[k] - prev[k] > 180.0 {
                                a[k] -= 360.0;
                            }
                            while a[k] - prev[k] < -180.0 {
                                a[k] += 360.0;
                            }
                        }
                    }
                    self.last_angles = Some(a);
                    let f: Vec<f64> = a
                        .iter()
                        .zip(self.angles.iter_mut())
                        .map(|(v, f)| f.filter(t, *v))
                        .collect();
                    let wrap = |d: f64| crate::angle::wrap_degrees(d) as f32;
                    pose.orientation = Some(Orientation {
                        yaw: wrap(f[0]),
                        pitch: wrap(f[1]),
                        roll: wrap(f[2]),
                    });
                }
                out.wrist = Some(pose);
            }
        }
        out
    }
}

impl Default for GloveFilter {
    fn default() -> Self {
        GloveFilter::new(FilterSettings::default())
    }
}

/// Lag, in samples, of a filter's response to a ramp that starts from rest: the worst over the first
/// `window` samples of motion of `(raw - filtered) / step`. Used to tune and check [`OneEuroParams`].
pub fn rest_to_motion_lag(
    params: OneEuroParams,
    rate_hz: f64,
    speed_per_s: f64,
    window: usize,
) -> f64 {
    let dt = 1.0 / rate_hz;
    let mut f = OneEuroFilter::new(params);
    for i in 0..60 {
        f.filter(i as f64 * dt, 0.2);
    }
    let step = speed_per_s * dt;
    let mut worst: f64 = 0.0;
    for k in 1..=window {
        let t = (60 + k) as f64 * dt;
        let raw = 0.2 + step * k as f64;
        let out = f.filter(t, raw);
        worst = worst.max((raw - out) / step);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_value_passes_and_constant_stays() {
        let mut f = OneEuroFilter::new(OneEuroParams::BENDS);
        assert_eq!(f.filter(0.0, 0.5), 0.5);
        for i in 1..100 {
            assert!((f.filter(i as f64 / 60.0, 0.5) - 0.5).abs() < 1e-12);
        }
        assert_eq!(f.filter(2.0, f64::NAN), 0.5);
    }

    #[test]
    fn removes_jitter_at_rest() {
        // One-step 6-bit quantization jitter around a still finger.
        let mut f = OneEuroFilter::new(OneEuroParams::BENDS);
        let mut spread: f64 = 0.0;
        for i in 0..600 {
            let raw = if i % 2 == 0 { 31.0 / 63.0 } else { 32.0 / 63.0 };
            let out = f.filter(i as f64 / 60.0, raw);
            if i > 120 {
                spread = spread.max((out - 31.5 / 63.0).abs());
            }
        }
        assert!(spread < 0.5 / 63.0 * 0.6, "jitter left: {spread}");
    }

    #[test]
    fn rest_to_motion_lag_is_at_most_one_sample() {
        // Finger walking moves a bend by about 0.6 in a quarter of a 1.5-3 Hz cycle: 3.6 to 7 per second;
        // slow mimicry goes down to about 1 per second.
        for speed in [1.0, 2.0, 4.0, 7.0] {
            for rate in [60.0, 120.0] {
                let lag = rest_to_motion_lag(OneEuroParams::BENDS, rate, speed, 30);
                assert!(lag <= 1.0, "lag {lag} samples at {speed}/s, {rate} Hz");
            }
        }
    }

    #[test]
    fn yaw_unwraps_across_180() {
        let mut g = GloveFilter::default();
        let mut last = 0.0;
        for i in 0..40 {
            let yaw = 170.0 + i as f32; // passes 180 -> -180
            let yaw = if yaw > 180.0 { yaw - 360.0 } else { yaw };
            let mut s = GloveSample::from_raw_bends(i as f64 / 60.0, [0; 5]);
            s.wrist = Some(WristPose {
                position: [0.0; 3],
                orientation: Some(Orientation {
                    yaw,
                    pitch: 0.0,
                    roll: 0.0,
                }),
            });
            let out = g.apply(&s).wrist.unwrap().orientation.unwrap().yaw;
            // Never swings toward zero.
            assert!(out.abs() > 150.0, "{out} at {i}");
            last = out;
        }
        assert!(last < -150.0);
    }

    #[test]
    fn disabled_is_identity() {
        let mut g = GloveFilter::new(FilterSettings {
            enabled: false,
            ..Default::default()
        });
        let s = GloveSample::from_raw_bends(0.0, [1, 2, 3, 4, 5]);
        assert_eq!(g.apply(&s), s);
    }
}
