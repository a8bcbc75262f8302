//! One validation for a glove sample, wherever it comes from (a CSV recording, a UDP datagram, a P5 report, a
//! replay, a synthetic glove or a simulated player): the same ranges ([`GloveSample::check`]) and the same time
//! rules ([`SampleClock`]), so that whatever the project records it can read back and use.
//!
//! The recording reader ([`crate::recording`]) applies the same limits per column, to name the column and the
//! line of a bad value; [`crate::Recording::validate`] applies these to a recording in memory before it is saved.

use crate::sample::{GloveSample, RAW_BEND_MAX};

/// The longest gap between two consecutive samples a recording may hold, seconds: longer ones are refused (a
/// glove that was away that long is two recordings).
pub const MAX_GAP_S: f64 = 60.0;
/// The largest timestamp a recording holds, seconds (about 116 days): larger ones are epoch times.
pub const MAX_TIME_S: f64 = 1e7;
/// The largest wrist coordinate accepted, metres.
pub const MAX_POSITION_M: f64 = 100.0;
/// The largest wrist angle accepted, degrees.
pub const MAX_ANGLE_DEG: f64 = 3600.0;

/// Why a sample is not one the project keeps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// The time is `NaN` or infinite.
    #[error("time {0} is not a finite number of seconds")]
    TimeNotFinite(f64),
    /// The time is beyond [`MAX_TIME_S`] (an epoch timestamp), where a recording needs seconds from its start.
    #[error(
        "time {0:.6e} s is beyond {MAX_TIME_S:.0e} s: it looks like an epoch timestamp; use seconds from the start"
    )]
    TimeTooLarge(f64),
    /// A normalized bend is not finite or outside 0..=1.
    #[error("bend {value} of finger {finger} is not within 0..=1")]
    Bend {
        /// The finger's index (thumb 0).
        finger: usize,
        /// The value.
        value: f32,
    },
    /// A raw bend is above 63.
    #[error("raw bend {value} of finger {finger} is above 63")]
    RawBend {
        /// The finger's index (thumb 0).
        finger: usize,
        /// The value.
        value: u8,
    },
    /// A wrist coordinate is not finite or beyond [`MAX_POSITION_M`].
    #[error("wrist position {0:.3e} m is not finite or beyond {MAX_POSITION_M} m")]
    Position(f32),
    /// A wrist angle is not finite or beyond [`MAX_ANGLE_DEG`].
    #[error("wrist angle {0:.3e} degrees is not finite or beyond {MAX_ANGLE_DEG}")]
    Angle(f32),
    /// A joystick axis is not finite or outside -1..=1.
    #[error("joystick axis {0} is not within -1..=1")]
    Joystick(f32),
    /// The time goes back from the previous sample's.
    #[error("time {time} s goes back from the previous sample's {previous} s")]
    Backwards {
        /// This sample's time.
        time: f64,
        /// The previous sample's.
        previous: f64,
    },
    /// The time comes more than [`MAX_GAP_S`] after the previous sample's.
    #[error("time {time:.3} s comes {:.1} s after the previous sample, more than the {MAX_GAP_S:.0} s a recording may skip", time - previous)]
    Gap {
        /// This sample's time.
        time: f64,
        /// The previous sample's.
        previous: f64,
    },
}

impl GloveSample {
    /// Check the sample's values against the project's one set of ranges: a finite time, bends within
    /// 0..=1, raw bends within 0..=63, joystick axes within -1..=1, a wrist within [`MAX_POSITION_M`] and [`MAX_ANGLE_DEG`]. (The time's
    /// size and order are [`SampleClock`]'s.)
    ///
    /// # Errors
    /// The first value out of range.
    pub fn check(&self) -> Result<(), SampleError> {
        if !self.time.is_finite() {
            return Err(SampleError::TimeNotFinite(self.time));
        }
        for (finger, &value) in self.bends.iter().enumerate() {
            if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
                return Err(SampleError::Bend { finger, value });
            }
        }
        for (finger, &value) in self.raw_bends.iter().enumerate() {
            if value > RAW_BEND_MAX {
                return Err(SampleError::RawBend { finger, value });
            }
        }
        if let Some(j) = &self.joystick
            && let Some(&v) = j
                .iter()
                .find(|v| !(v.is_finite() && (-1.0..=1.0).contains(*v)))
        {
            return Err(SampleError::Joystick(v));
        }
        if let Some(w) = &self.wrist {
            for &v in &w.position {
                if !(v.is_finite() && f64::from(v.abs()) <= MAX_POSITION_M) {
                    return Err(SampleError::Position(v));
                }
            }
            if let Some(o) = &w.orientation {
                for v in [o.yaw, o.pitch, o.roll] {
                    if !(v.is_finite() && f64::from(v.abs()) <= MAX_ANGLE_DEG) {
                        return Err(SampleError::Angle(v));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The time rules between the consecutive samples of one recording: at most [`MAX_TIME_S`], never back, no
/// gap over [`MAX_GAP_S`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleClock {
    last: Option<f64>,
}

impl SampleClock {
    /// A clock that has admitted nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The last time admitted.
    pub fn last(&self) -> Option<f64> {
        self.last
    }

    /// Admit a sample's time (the sample's values are [`GloveSample::check`]ed too).
    ///
    /// # Errors
    /// A bad value, a time beyond [`MAX_TIME_S`], going back, or a gap over [`MAX_GAP_S`]; the clock is then
    /// unchanged.
    pub fn admit(&mut self, sample: &GloveSample) -> Result<(), SampleError> {
        sample.check()?;
        self.admit_time(sample.time)
    }

    /// Admit the time of a sample whose values were already [`GloveSample::check`]ed.
    ///
    /// # Errors
    /// A time that is not finite or beyond [`MAX_TIME_S`], going back, or a gap over [`MAX_GAP_S`]; the clock
    /// is then unchanged.
    pub fn admit_time(&mut self, time: f64) -> Result<(), SampleError> {
        if !time.is_finite() {
            return Err(SampleError::TimeNotFinite(time));
        }
        if time.abs() > MAX_TIME_S {
            return Err(SampleError::TimeTooLarge(time));
        }
        if let Some(previous) = self.last {
            if time < previous {
                return Err(SampleError::Backwards { time, previous });
            }
            if time - previous > MAX_GAP_S {
                return Err(SampleError::Gap { time, previous });
            }
        }
        self.last = Some(time);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{Orientation, WristPose};

    #[test]
    fn each_range_and_time_rule_refuses_what_the_reader_refuses() {
        let good = GloveSample::from_bends(1.0, [0.5; 5]);
        assert_eq!(good.check(), Ok(()));
        let mut s = good;
        s.time = f64::INFINITY;
        assert!(matches!(s.check(), Err(SampleError::TimeNotFinite(_))));
        let mut s = good;
        s.bends[2] = f32::NAN;
        assert!(matches!(
            s.check(),
            Err(SampleError::Bend { finger: 2, .. })
        ));
        let mut s = good;
        s.raw_bends[4] = 64;
        assert!(matches!(s.check(), Err(SampleError::RawBend { .. })));
        let mut s = good;
        s.wrist = Some(WristPose {
            position: [0.0, 101.0, 0.0],
            orientation: None,
        });
        assert!(matches!(s.check(), Err(SampleError::Position(_))));
        s.wrist = Some(WristPose {
            position: [0.0; 3],
            orientation: Some(Orientation {
                yaw: 3601.0,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        assert!(matches!(s.check(), Err(SampleError::Angle(_))));

        let mut clock = SampleClock::new();
        let at = |t: f64| GloveSample::from_bends(t, [0.5; 5]);
        assert!(clock.admit(&at(2e7)).is_err());
        clock.admit(&at(10.0)).unwrap();
        assert!(matches!(
            clock.admit(&at(9.0)),
            Err(SampleError::Backwards { .. })
        ));
        assert!(matches!(
            clock.admit(&at(71.0)),
            Err(SampleError::Gap { .. })
        ));
        assert_eq!(clock.last(), Some(10.0));
        clock.admit(&at(10.0)).unwrap();
        clock.admit(&at(70.0)).unwrap();
    }
}
