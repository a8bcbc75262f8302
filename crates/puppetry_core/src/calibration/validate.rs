//! Checking a calibration whole: each part validates itself, and the calibration checks how the parts refer
//! to each other. A hand-edited or corrupt file says which field is wrong (`coordinates[12].limits`).

use super::model::{
    CYCLE_SAMPLES, CalibratedDriver, Calibration, ControlSettings, CoordinateMapping,
    DelayedDriver, DriverCycle, EffectorMatch, Quality, SHAPE_SAMPLES,
};
use crate::checks::{finite, inside, within};

impl Calibration {
    /// Check a calibration whole: every index in range, sizes consistent, every number finite and plausible,
    /// limits ordered. The message names the field (`coordinates[12].limits`), so a hand-edited or corrupt file says
    /// where it is wrong.
    ///
    /// # Errors
    /// What is wrong, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        self.skeleton.validate().map_err(inside("skeleton"))?;
        let joints = self.skeleton.len();
        self.basis.validate(joints).map_err(inside("basis"))?;
        if self.coordinates.len() != self.basis.coordinates.len() {
            return Err(format!(
                "{} coordinates in basis.coordinates but {} in coordinates",
                self.basis.coordinates.len(),
                self.coordinates.len()
            ));
        }
        if self.travel_joint >= joints {
            return Err(format!(
                "travel_joint is {}, the skeleton has {joints} joints",
                self.travel_joint
            ));
        }
        within(self.clip_period, 1e-3, 1e3, "clip_period")?;
        within(self.stride_length, 0.0, 1e9, "stride_length")?;
        within(self.user_lag, -10.0, 10.0, "user_lag")?;
        within(self.wrist_yaw, -1e4, 1e4, "wrist_yaw")?;
        within(self.wrist_height, -1e3, 1e3, "wrist_height")?;
        for (k, v) in self
            .heading
            .forward
            .iter()
            .chain(&self.heading.left)
            .enumerate()
        {
            within(*v, -1.0 - 1e-6, 1.0 + 1e-6, &format!("heading[{k}]"))?;
        }
        self.settings.validate().map_err(inside("settings"))?;
        self.quality.validate().map_err(inside("quality"))?;
        if self.drivers.is_empty() {
            return Err("drivers is empty".into());
        }
        for (i, d) in self.drivers.iter().enumerate() {
            d.validate().map_err(|m| format!("drivers[{i}].{m}"))?;
        }
        for (i, c) in self.delayed_drivers.iter().enumerate() {
            c.validate(self.drivers.len())
                .map_err(|m| format!("delayed_drivers[{i}].{m}"))?;
        }
        for (i, e) in self.effectors.iter().enumerate() {
            e.validate(joints, self.drivers.len())
                .map_err(|m| format!("effectors[{i}].{m}"))?;
        }
        for (i, f) in self.feet.iter().enumerate() {
            f.validate(&self.skeleton, self.delayed_drivers.len())
                .map_err(|m| format!("feet[{i}].{m}"))?;
        }
        for (k, d) in self.coordinates.iter().enumerate() {
            if d.kind != self.basis.coordinates[k] {
                return Err(format!(
                    "coordinates[{k}].kind differs from basis.coordinates[{k}]"
                ));
            }
            d.validate(self.delayed_drivers.len())
                .map_err(|m| format!("coordinates[{k}].{m}"))?;
        }
        Ok(())
    }
}

impl ControlSettings {
    /// Every setting within its documented range.
    ///
    /// # Errors
    /// The setting that is out of range.
    pub fn validate(&self) -> Result<(), String> {
        within(self.extrapolation, 0.0, 1.0, "extrapolation")?;
        within(self.hysteresis, 0.0, 0.5, "hysteresis")?;
        within(self.stop_after_cycles, 0.1, 100.0, "stop_after_cycles")?;
        within(self.rest_time_constant, 0.0, 100.0, "rest_time_constant")?;
        within(self.turn_gain, -1e3, 1e3, "turn_gain")?;
        within(self.yaw_deadzone, 0.0, 180.0, "yaw_deadzone")?;
        within(self.hop_threshold, -10.0, 10.0, "hop_threshold")?;
        within(self.joystick_yaw, 0.0, 180.0, "joystick_yaw")?;
        within(self.button_hop_rise, 0.0, 10.0, "button_hop_rise")
    }
}

impl Quality {
    /// Every figure finite and not negative (a quality block is shown to the user as it is).
    ///
    /// # Errors
    /// The figure that is not.
    pub fn validate(&self) -> Result<(), String> {
        within(self.rms_degrees, 0.0, 1e6, "rms_degrees")?;
        within(self.speed_error, 0.0, 1e9, "speed_error")?;
        if let Some((_, w)) = &self.worst {
            within(*w, 0.0, 1e6, "worst")?;
        }
        for (i, (_, e)) in self.per_coordinate.iter().enumerate() {
            within(*e, 0.0, 1e6, &format!("per_coordinate[{i}]"))?;
        }
        Ok(())
    }
}

impl CalibratedDriver {
    /// A finite, non-empty range and a plausible period.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self) -> Result<(), String> {
        finite(self.lo, "lo")?;
        finite(self.hi, "hi")?;
        if self.hi <= self.lo {
            return Err(format!(
                "range ({}) is {:.4}..{:.4}: the end must be above the start",
                self.signal.describe(),
                self.lo,
                self.hi
            ));
        }
        within(self.period, 1e-3, 1e3, "period")?;
        if let Some(c) = &self.cycle {
            c.validate().map_err(inside("cycle"))?;
        }
        Ok(())
    }
}

impl DriverCycle {
    /// Clip times and share in range, the shapes of [`SHAPE_SAMPLES`] finite bends each.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self) -> Result<(), String> {
        within(self.pit, 0.0, 1e3, "pit")?;
        within(self.tip, 0.0, 1e3, "tip")?;
        within(self.rising_share, 0.0, 1.0, "rising_share")?;
        within(self.swing, 0.0, 1e3, "swing")?;
        within(self.swing_spread, 0.0, 1.0, "swing_spread")?;
        within(self.timing_spread, 0.0, 10.0, "timing_spread")?;
        for (shape, name) in [(&self.rising, "rising"), (&self.falling, "falling")] {
            if shape.len() != SHAPE_SAMPLES {
                return Err(format!(
                    "{name} holds {} bends, a shape holds {SHAPE_SAMPLES}",
                    shape.len()
                ));
            }
            for v in shape.iter() {
                within(*v, -100.0, 100.0, name)?;
            }
        }
        Ok(())
    }
}

impl DelayedDriver {
    /// A driver among `drivers` and a plausible delay.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self, drivers: usize) -> Result<(), String> {
        if self.driver >= drivers {
            return Err(format!(
                "driver is {}, there are {drivers} drivers",
                self.driver
            ));
        }
        within(self.delay, 0.0, 1e3, "delay")
    }
}

impl EffectorMatch {
    /// A joint of a `joints`-joint skeleton, a driver among `drivers`, a finite score and a plausible delay.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self, joints: usize, drivers: usize) -> Result<(), String> {
        if self.joint >= joints || self.driver >= drivers {
            return Err(format!(
                "joint {} or driver {} is out of range",
                self.joint, self.driver
            ));
        }
        finite(self.score, "score")?;
        within(self.delay, 0.0, 1e3, "delay")
    }
}

impl CoordinateMapping {
    /// A delayed driver among `delayed_drivers`, finite values, ordered limits, usable mapping functions, finite samples.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(&self, delayed_drivers: usize) -> Result<(), String> {
        if self.delayed_driver.is_some_and(|c| c >= delayed_drivers) {
            return Err(format!(
                "delayed_driver names delayed driver {:?}, there are {delayed_drivers}",
                self.delayed_driver
            ));
        }
        within(self.rest, -1e9, 1e9, "rest")?;
        for (v, f) in [
            (self.clip_range.0, "clip_range"),
            (self.clip_range.1, "clip_range"),
            (self.limits.0, "limits"),
            (self.limits.1, "limits"),
        ] {
            within(v, -1e9, 1e9, f)?;
        }
        if self.limits.0 > self.limits.1 {
            return Err(format!(
                "limits are {:.4}..{:.4}: the lower limit is above the upper",
                self.limits.0, self.limits.1
            ));
        }
        for (f, name) in [(&self.inc, "inc"), (&self.dec, "dec")] {
            if let Some(f) = f {
                f.validate().map_err(inside(name))?;
            }
        }
        for (x, y) in self.samples_inc.iter().chain(&self.samples_dec) {
            finite(*x, "samples")?;
            finite(*y, "samples")?;
        }
        if !self.cycle.is_empty() && self.cycle.len() != CYCLE_SAMPLES {
            return Err(format!(
                "cycle holds {} values, a cycle holds {CYCLE_SAMPLES} (or none)",
                self.cycle.len()
            ));
        }
        for v in &self.cycle {
            within(*v, -1e9, 1e9, "cycle")?;
        }
        if let Some((a, b)) = self.held_out {
            within(a, 0.0, 1e9, "held_out")?;
            within(b, 0.0, 1e9, "held_out")?;
        }
        Ok(())
    }
}

impl crate::feet::FootContact {
    /// A leg of the skeleton (hip above knee above ankle), a delayed driver among `delayed_drivers`, contact
    /// weights of [`CYCLE_SAMPLES`] values in 0..1 and a horizontal unit ground direction.
    ///
    /// # Errors
    /// The field that is wrong.
    pub fn validate(
        &self,
        skeleton: &crate::skeleton::Skeleton,
        delayed_drivers: usize,
    ) -> Result<(), String> {
        let joints = skeleton.len();
        if self.toe >= joints || !skeleton.is_ancestor(self.ankle, self.toe) {
            return Err(format!(
                "toe {} is not the ankle {} or a joint below it",
                self.toe, self.ankle
            ));
        }
        if self.hip >= joints || self.knee >= joints || self.ankle >= joints {
            return Err(format!(
                "hip {}, knee {} or ankle {} is out of range ({joints} joints)",
                self.hip, self.knee, self.ankle
            ));
        }
        if self.hip == self.knee
            || self.knee == self.ankle
            || !skeleton.is_ancestor(self.hip, self.knee)
            || !skeleton.is_ancestor(self.knee, self.ankle)
        {
            return Err("hip, knee and ankle are not one chain down the leg".into());
        }
        if self.delayed_driver >= delayed_drivers {
            return Err(format!(
                "delayed_driver is {}, there are {delayed_drivers}",
                self.delayed_driver
            ));
        }
        if self.contact.len() != CYCLE_SAMPLES {
            return Err(format!(
                "contact holds {} weights, a cycle holds {CYCLE_SAMPLES}",
                self.contact.len()
            ));
        }
        for w in &self.contact {
            within(*w, 0.0, 1.0, "contact")?;
        }
        for v in self.ground {
            within(v, -1.0 - 1e-6, 1.0 + 1e-6, "ground")?;
        }
        let g = self.ground;
        if (g[0] * g[0] + g[2] * g[2] - 1.0).abs() > 1e-3 || g[1].abs() > 1e-6 {
            return Err("ground is not a horizontal unit vector".into());
        }
        Ok(())
    }
}
