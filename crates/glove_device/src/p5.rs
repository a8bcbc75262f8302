//! The Essential Reality P5's USB HID protocol: input report 1 and the feature reports, decoded from their
//! documented byte layout, and the wrist tracker that turns LED readings into a pose.
//!
//! Layout facts: `shared/reference/p5-protocol.md` (bits numbered MSB-first from bit 7 of byte 0).

use crate::rigid::{centroid, rotation_from_point_pairs, to_yaw_pitch_roll};
use crate::sample::{Buttons, FINGER_COUNT, GloveSample, Hand, Orientation, WristPose};
use glam::{DMat3, DVec3};
use serde::Serialize;
use thiserror::Error;

/// USB vendor id of the P5.
pub const VENDOR_ID: u16 = 0x0D7F;
/// USB product id of the P5.
pub const PRODUCT_ID: u16 = 0x0100;
/// HID usage page of the glove collection.
pub const USAGE_PAGE: u16 = 0x8C;
/// USB interface that carries the 24-byte glove reports.
pub const GLOVE_INTERFACE: i32 = 1;
/// Length of input report 1, including the report id byte.
pub const INPUT_REPORT_LEN: usize = 24;
/// Id of the input report.
pub const INPUT_REPORT_ID: u8 = 1;
/// Number of LED slots per input report.
pub const LED_SLOTS: usize = 4;
/// Number of tracking LEDs on the glove.
pub const LED_COUNT: usize = 8;
/// Feature report 12 (glove type and LED geometry): id and length.
pub const FEATURE_GEOMETRY: (u8, usize) = (0x0C, 62);
/// Feature report 6 (tracker head corrections and separation): id and length.
pub const FEATURE_HEAD: (u8, usize) = (0x06, 6);
/// Feature report 9 (firmware version): id and length.
pub const FEATURE_FIRMWARE: (u8, usize) = (0x09, 3);
/// Tangent scale of the tracker values: 512 is 45 degrees.
pub const TAN_SCALE: f64 = 512.0;

/// Metres per 1/100 inch (the unit of the LED geometry).
const METRES_PER_CENTI_INCH: f64 = 0.000_254;

/// Why a P5 report could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    /// The report had the wrong number of bytes.
    #[error(
        "P5 report {report_id:#04x} must be {expected} bytes, got {got}; is this the glove's 24-byte interface?"
    )]
    WrongLength {
        /// Which report was expected.
        report_id: u8,
        /// The length the protocol documents.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// The first byte was not the expected report id.
    #[error("expected P5 report id {expected:#04x}, got {got:#04x}")]
    WrongReportId {
        /// The expected id.
        expected: u8,
        /// The id received.
        got: u8,
    },
    /// Feature report 12 named a glove type other than right (0) or left (1).
    #[error("unknown P5 glove type {0} in feature report 12 (expected 0 = right or 1 = left)")]
    UnknownGloveType(u8),
    /// Feature report 6 gave a head separation of zero.
    #[error(
        "P5 feature report 6 gives a tracker head separation of 0; the tracker cannot measure depth"
    )]
    ZeroHeadSeparation,
    /// A hex string could not be parsed.
    #[error("not a hex byte string: {0}")]
    BadHex(String),
}

/// One tracking LED as seen in one input report slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LedReading {
    /// LED index 0..=7 (0 wrist-top, 1 pinky-right, 2 pinky-left, 3 back of hand, 4 index, 5 thumb-top,
    /// 6 wrist-bottom, 7 thumb-bottom).
    pub led: u8,
    /// Vertical angle at the upper sensor, tangent x 512 (signed 10-bit).
    pub upper_vertical: i16,
    /// Vertical angle at the lower sensor, tangent x 512 (signed 10-bit).
    pub lower_vertical: i16,
    /// Horizontal angle at the upper sensor, tangent x 512 (signed 10-bit).
    pub horizontal: i16,
}

/// A decoded input report 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct InputReport {
    /// Raw bends 0..=63 in [`crate::Finger`] order (thumb, index, middle, ring, pinky).
    pub bends: [u8; FINGER_COUNT],
    /// Buttons held.
    pub buttons: u8,
    /// The four LED slots, in the glove's quality order; `None` for an empty slot, and for slots dropped
    /// because they named an LED another slot also named.
    pub slots: [Option<LedReading>; LED_SLOTS],
    /// Slots dropped because two or more slots named the same LED (which reading is right cannot be told; the
    /// report's bends and buttons are kept).
    pub conflicting_slots: u8,
}

impl InputReport {
    /// The LEDs seen, as a bit mask.
    pub fn leds_seen(&self) -> u8 {
        self.slots.iter().flatten().fold(0, |m, s| m | (1 << s.led))
    }
}

/// Read `len` bits (at most 16) starting at bit `start`, bits numbered MSB-first from bit 7 of byte 0.
fn get_bits(data: &[u8], start: usize, len: usize) -> u16 {
    let mut value = 0u16;
    for bit in start..start + len {
        let byte = data[bit / 8];
        let b = (byte >> (7 - bit % 8)) & 1;
        value = (value << 1) | u16::from(b);
    }
    value
}

/// Sign-extend a 10-bit two's complement value.
fn signed10(v: u16) -> i16 {
    let v = (v & 0x3FF) as i16;
    if v & 0x200 != 0 { v - 0x400 } else { v }
}

/// Decode input report 1 (24 bytes including the id).
///
/// # Errors
/// [`DecodeError::WrongLength`] or [`DecodeError::WrongReportId`]. A report whose slots name one LED twice
/// keeps its bends, buttons and other slots; the conflicting slots are dropped and counted in
/// [`InputReport::conflicting_slots`].
pub fn decode_input_report(data: &[u8]) -> Result<InputReport, DecodeError> {
    if data.len() != INPUT_REPORT_LEN {
        return Err(DecodeError::WrongLength {
            report_id: INPUT_REPORT_ID,
            expected: INPUT_REPORT_LEN,
            got: data.len(),
        });
    }
    if data[0] != INPUT_REPORT_ID {
        return Err(DecodeError::WrongReportId {
            expected: INPUT_REPORT_ID,
            got: data[0],
        });
    }
    // Bends are index, middle, ring, pinky, thumb on the wire; ours are thumb first.
    let wire: [u8; 5] = std::array::from_fn(|i| get_bits(data, 8 + 6 * i, 6) as u8);
    let bends = [wire[4], wire[0], wire[1], wire[2], wire[3]];
    let buttons = get_bits(data, 40, 4) as u8;
    let mut slots = [None; LED_SLOTS];
    let leds: [u8; LED_SLOTS] = std::array::from_fn(|i| get_bits(data, 44 + 4 * i, 4) as u8);
    let named = |led: u8| leds.iter().filter(|&&l| l == led).count();
    let mut conflicting_slots = 0u8;
    for (i, slot) in slots.iter_mut().enumerate() {
        let led = leds[i];
        if led & 0x8 != 0 {
            continue; // empty slot
        }
        if named(led) > 1 {
            conflicting_slots += 1;
            continue;
        }
        let base = 60 + 30 * i;
        *slot = Some(LedReading {
            led,
            upper_vertical: signed10(get_bits(data, base, 10)),
            lower_vertical: signed10(get_bits(data, base + 10, 10)),
            horizontal: signed10(get_bits(data, base + 20, 10)),
        });
    }
    Ok(InputReport {
        bends,
        buttons,
        slots,
        conflicting_slots,
    })
}

fn check_feature(data: &[u8], (id, len): (u8, usize)) -> Result<(), DecodeError> {
    if data.len() < len {
        return Err(DecodeError::WrongLength {
            report_id: id,
            expected: len,
            got: data.len(),
        });
    }
    if data[0] != id {
        return Err(DecodeError::WrongReportId {
            expected: id,
            got: data[0],
        });
    }
    Ok(())
}

/// Feature report 12: which hand, and where the LEDs sit on the glove.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GloveGeometry {
    /// Right or left glove.
    pub hand: Hand,
    /// LED positions in the glove's frame, metres (x negated from the wire, as the drivers do). Ten entries;
    /// the glove has eight LEDs and the last two are zero.
    pub leds: [[f64; 3]; 10],
}

impl GloveGeometry {
    /// Decode feature report 12 (62 bytes including the id; longer buffers are accepted).
    ///
    /// # Errors
    /// Wrong length or id, or a glove type other than 0 or 1.
    pub fn decode(data: &[u8]) -> Result<Self, DecodeError> {
        check_feature(data, FEATURE_GEOMETRY)?;
        let hand = match data[1] {
            0 => Hand::Right,
            1 => Hand::Left,
            other => return Err(DecodeError::UnknownGloveType(other)),
        };
        let mut leds = [[0.0; 3]; 10];
        for (i, led) in leds.iter_mut().enumerate() {
            let at = |k: usize| {
                let o = 2 + 6 * i + 2 * k;
                f64::from(i16::from_be_bytes([data[o], data[o + 1]]))
            };
            *led = [-at(0), at(1), at(2)];
        }
        for led in &mut leds {
            for c in led.iter_mut() {
                *c *= METRES_PER_CENTI_INCH;
            }
        }
        Ok(GloveGeometry { hand, leds })
    }

    /// LED position in 1/100 inch, as the report carries it (after negating x), for display and tests.
    pub fn led_centi_inches(&self, led: usize) -> [i32; 3] {
        self.leds[led].map(|c| (c / METRES_PER_CENTI_INCH).round() as i32)
    }
}

impl Default for GloveGeometry {
    /// The geometry of the real right glove captured in the protocol notes, used when a glove does not
    /// answer feature report 12.
    fn default() -> Self {
        const CAPTURED: [[i32; 3]; 8] = [
            [255, 12, 173],
            [243, -27, -28],
            [176, 30, -49],
            [36, 102, -10],
            [-169, -17, -91],
            [-204, 3, 214],
            [278, -63, 155],
            [-198, -72, 217],
        ];
        let mut leds = [[0.0; 3]; 10];
        for (dst, src) in leds.iter_mut().zip(CAPTURED) {
            *dst = src.map(|c| f64::from(c) * METRES_PER_CENTI_INCH);
        }
        GloveGeometry {
            hand: Hand::Right,
            leds,
        }
    }
}

/// Feature report 6: factory corrections of the two tracker heads and their separation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HeadCorrections {
    /// Raw corrections in 1/32 degree: lower head vertical, lower head horizontal, upper head vertical, upper
    /// head horizontal.
    pub raw: [i8; 4],
    /// Head separation in 1/10 inch.
    pub separation_tenth_inch: u8,
}

impl HeadCorrections {
    /// Decode feature report 6 (6 bytes including the id).
    ///
    /// # Errors
    /// Wrong length or id, or a zero separation.
    pub fn decode(data: &[u8]) -> Result<Self, DecodeError> {
        check_feature(data, FEATURE_HEAD)?;
        if data[5] == 0 {
            return Err(DecodeError::ZeroHeadSeparation);
        }
        Ok(HeadCorrections {
            raw: [data[1] as i8, data[2] as i8, data[3] as i8, data[4] as i8],
            separation_tenth_inch: data[5],
        })
    }

    /// Head separation in metres.
    pub fn separation_m(&self) -> f64 {
        f64::from(self.separation_tenth_inch) * 0.1 * 0.0254
    }

    /// Lower head's vertical angle offset, radians: its correction plus its +17 degree tilt.
    fn lower_vertical(&self) -> f64 {
        (f64::from(self.raw[0]) / 32.0 + 17.0).to_radians()
    }

    /// Upper head's vertical angle offset, radians: its correction plus its -10 degree tilt.
    fn upper_vertical(&self) -> f64 {
        (f64::from(self.raw[2]) / 32.0 - 10.0).to_radians()
    }

    /// Upper head's horizontal angle offset, radians.
    fn upper_horizontal(&self) -> f64 {
        (f64::from(self.raw[3]) / 32.0).to_radians()
    }
}

impl Default for HeadCorrections {
    /// The values captured from a real tower (`06 ed ed b3 1d 4f`), for gloves that do not answer.
    fn default() -> Self {
        HeadCorrections {
            raw: [-19, -19, -77, 29],
            separation_tenth_inch: 79,
        }
    }
}

/// Feature report 9: firmware version.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Firmware {
    /// Major version.
    pub major: u8,
    /// Minor version.
    pub minor: u8,
}

impl Firmware {
    /// Decode feature report 9.
    ///
    /// # Errors
    /// Wrong length or id.
    pub fn decode(data: &[u8]) -> Result<Self, DecodeError> {
        check_feature(data, FEATURE_FIRMWARE)?;
        Ok(Firmware {
            major: data[1],
            minor: data[2],
        })
    }
}

/// Parse a hex byte string such as `"01 29 47"` or `"012947"` (spaces, colons and commas ignored).
///
/// # Errors
/// [`DecodeError::BadHex`] on odd length or a non-hex character.
pub fn parse_hex(text: &str) -> Result<Vec<u8>, DecodeError> {
    let digits: String = text
        .chars()
        .filter(|c| !c.is_whitespace() && *c != ':' && *c != ',')
        .collect();
    let digits = digits.strip_prefix("0x").unwrap_or(&digits);
    if !digits.len().is_multiple_of(2) || !digits.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(DecodeError::BadHex(text.chars().take(80).collect()));
    }
    Ok((0..digits.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&digits[i..i + 2], 16).unwrap_or(0))
        .collect())
}

/// How much of the wrist the tracker could see in one report.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Tracking {
    /// No usable LED: the wrist is not tracked.
    NotTracked,
    /// One or two usable LEDs: position only.
    PositionOnly,
    /// Three or more usable LEDs: position and orientation.
    Full,
}

/// Turns a stream of input reports into [`GloveSample`]s: tangent overflow fix, LED triangulation, outlier
/// rejection, and wrist pose.
#[derive(Clone, Debug)]
pub struct P5Tracker {
    geometry: GloveGeometry,
    head: HeadCorrections,
    previous: [Option<[i32; 3]>; LED_COUNT],
    last_tracking: Tracking,
}

/// Tangent values past this magnitude may have wrapped (Kenner's overflow fix).
const OVERFLOW_EDGE: i32 = 409;
/// A jump at least this large from the previous value means the value wrapped.
const OVERFLOW_JUMP: i32 = 670;
/// LEDs whose raw readings differ by this much from every other visible LED are dropped as reflections.
const OUTLIER_RAW_DISTANCE: f64 = 200.0;
/// Relative tolerance of measured pairwise LED distances against the glove geometry.
const GEOMETRY_TOLERANCE: f64 = 0.2;

impl P5Tracker {
    /// A tracker for a glove with the given geometry (feature 12) and tower corrections (feature 6).
    pub fn new(geometry: GloveGeometry, head: HeadCorrections) -> Self {
        P5Tracker {
            geometry,
            head,
            previous: [None; LED_COUNT],
            last_tracking: Tracking::NotTracked,
        }
    }

    /// The glove's geometry.
    pub fn geometry(&self) -> &GloveGeometry {
        &self.geometry
    }

    /// How much was tracked in the last processed report.
    pub fn last_tracking(&self) -> Tracking {
        self.last_tracking
    }

    /// Undo tangent wrap-around past +-512 using the previous value of the same LED and axis.
    fn fix_overflow(&mut self, reading: &LedReading) -> [i32; 3] {
        let raw = [
            i32::from(reading.upper_vertical),
            i32::from(reading.lower_vertical),
            i32::from(reading.horizontal),
        ];
        let slot = &mut self.previous[usize::from(reading.led)];
        let mut fixed = raw;
        if let Some(prev) = slot {
            for k in 0..3 {
                let v = raw[k];
                if v <= -OVERFLOW_EDGE && prev[k] - v >= OVERFLOW_JUMP {
                    fixed[k] = v + 1024;
                } else if v >= OVERFLOW_EDGE && prev[k] - v <= -OVERFLOW_JUMP {
                    fixed[k] = v - 1024;
                }
            }
        }
        *slot = Some(fixed);
        fixed
    }

    /// Position of one LED in the tower's frame (metres) from its three fixed tangent values, or `None` when
    /// the two vertical rays do not meet in front of the tower.
    pub fn led_position(&self, values: [i32; 3]) -> Option<DVec3> {
        let d = self.head.separation_m();
        let a_up = (f64::from(values[0]) / TAN_SCALE).atan() + self.head.upper_vertical();
        let a_low = (f64::from(values[1]) / TAN_SCALE).atan() + self.head.lower_vertical();
        let h = (f64::from(values[2]) / TAN_SCALE).atan() + self.head.upper_horizontal();
        let denom = a_low.tan() - a_up.tan();
        if denom.abs() < 1e-9 {
            return None;
        }
        let zp = d / denom;
        if !(zp.is_finite() && zp > 0.0) {
            return None;
        }
        Some(DVec3::new(
            -h.sin() * zp,
            a_low.tan() * zp - d / 2.0,
            h.cos() * zp - 2.0 * d,
        ))
    }

    /// The tangent values a LED at `position` (tower frame, metres) would produce: the inverse of
    /// [`Self::led_position`], used by tests and by the synthetic P5.
    pub fn led_values_for(&self, position: DVec3) -> [i32; 3] {
        let d = self.head.separation_m();
        let zp = (position.x * position.x + (position.z + 2.0 * d).powi(2)).sqrt();
        let h = (-position.x).atan2(position.z + 2.0 * d);
        let tan_low = (position.y + d / 2.0) / zp;
        let tan_up = tan_low - d / zp;
        let a_low = tan_low.atan() - self.head.lower_vertical();
        let a_up = tan_up.atan() - self.head.upper_vertical();
        let hh = h - self.head.upper_horizontal();
        [a_up, a_low, hh].map(|a| (a.tan() * TAN_SCALE).round() as i32)
    }

    /// The LED slots a glove at `origin` (tower frame, metres) rotated by `rotation` would report for the
    /// given LEDs (at most four): the inverse of the tracker, for synthetic P5s, benchmarks and tests.
    pub fn led_slots_for_pose(
        &self,
        rotation: &DMat3,
        origin: DVec3,
        leds: &[usize],
    ) -> [Option<LedReading>; LED_SLOTS] {
        let mut slots = [None; LED_SLOTS];
        for (slot, &led) in slots
            .iter_mut()
            .zip(leds.iter().filter(|l| **l < LED_COUNT))
        {
            let p = origin + rotation.mul_vec3(DVec3::from(self.geometry.leds[led]));
            let v = self.led_values_for(p);
            *slot = Some(LedReading {
                led: led as u8,
                upper_vertical: v[0] as i16,
                lower_vertical: v[1] as i16,
                horizontal: v[2] as i16,
            });
        }
        slots
    }

    /// Process one decoded report into a sample at `time` (seconds).
    pub fn process(&mut self, report: &InputReport, time: f64) -> GloveSample {
        let mut sample = GloveSample::from_raw_bends(time, report.bends);
        sample.hand = self.geometry.hand;
        sample.buttons = Buttons(report.buttons);
        sample.leds_seen = report.leds_seen();

        // Fix overflow on every visible LED, then drop reflections (raw-value outliers).
        let mut raw: Vec<(usize, [i32; 3])> = Vec::with_capacity(LED_SLOTS);
        for reading in report.slots.iter().flatten() {
            if usize::from(reading.led) < LED_COUNT {
                raw.push((usize::from(reading.led), self.fix_overflow(reading)));
            }
        }
        if raw.len() >= 2 {
            let keep: Vec<bool> = raw
                .iter()
                .map(|(i, a)| {
                    raw.iter().any(|(j, b)| {
                        i != j && {
                            let d2: f64 = (0..3).map(|k| f64::from(a[k] - b[k]).powi(2)).sum();
                            d2.sqrt() < OUTLIER_RAW_DISTANCE
                        }
                    })
                })
                .collect();
            let mut k = keep.iter();
            raw.retain(|_| *k.next().unwrap_or(&true));
        }
        let mut points: Vec<(usize, DVec3)> = raw
            .iter()
            .filter_map(|(led, v)| self.led_position(*v).map(|p| (*led, p)))
            .collect();
        self.drop_inconsistent(&mut points);

        let (wrist, tracking) = self.pose(&points);
        self.last_tracking = tracking;
        sample.wrist = wrist;
        sample
    }

    /// Drop LEDs whose distances to the others disagree with the glove geometry by more than 20%, one at a
    /// time (the worst first), while at least three remain.
    fn drop_inconsistent(&self, points: &mut Vec<(usize, DVec3)>) {
        while points.len() >= 3 {
            let mut bad = vec![0usize; points.len()];
            for a in 0..points.len() {
                for b in a + 1..points.len() {
                    let measured = points[a].1.distance(points[b].1);
                    let reference = DVec3::from(self.geometry.leds[points[a].0])
                        .distance(DVec3::from(self.geometry.leds[points[b].0]));
                    if reference > 0.0
                        && ((measured - reference) / reference).abs() > GEOMETRY_TOLERANCE
                    {
                        bad[a] += 1;
                        bad[b] += 1;
                    }
                }
            }
            let (worst, count) = bad
                .iter()
                .enumerate()
                .max_by_key(|(_, c)| **c)
                .map(|(i, c)| (i, *c))
                .unwrap_or((0, 0));
            if count == 0 {
                return;
            }
            points.remove(worst);
        }
    }

    fn pose(&self, points: &[(usize, DVec3)]) -> (Option<WristPose>, Tracking) {
        if points.is_empty() {
            return (None, Tracking::NotTracked);
        }
        let reference: Vec<DVec3> = points
            .iter()
            .map(|(i, _)| DVec3::from(self.geometry.leds[*i]))
            .collect();
        let measured: Vec<DVec3> = points.iter().map(|(_, p)| *p).collect();
        if points.len() >= 3
            && let Some(rotation) = rotation_from_point_pairs(&reference, &measured)
        {
            let c_ref = centroid(&reference);
            let c_meas = centroid(&measured);
            let origin = c_meas - rotation.mul_vec3(c_ref);
            let (yaw, pitch, roll) = to_yaw_pitch_roll(&rotation);
            let pose = WristPose {
                position: origin.as_vec3().to_array(),
                orientation: Some(Orientation {
                    yaw: yaw.to_degrees() as f32,
                    pitch: pitch.to_degrees() as f32,
                    roll: roll.to_degrees() as f32,
                }),
            };
            return (Some(pose), Tracking::Full);
        }
        // Too few LEDs for a rotation: assume the reference orientation.
        let offset = centroid(&measured) - centroid(&reference);
        (
            Some(WristPose {
                position: offset.as_vec3().to_array(),
                orientation: None,
            }),
            Tracking::PositionOnly,
        )
    }
}

impl Default for P5Tracker {
    fn default() -> Self {
        P5Tracker::new(GloveGeometry::default(), HeadCorrections::default())
    }
}

/// Encode an input report from its fields: the inverse of [`decode_input_report`], for synthetic gloves,
/// scripted transports and tests. Bends are in [`crate::Finger`] order and clamped to 0..=63; tangent values
/// are wrapped to 10 bits.
pub fn encode_input_report(
    bends: [u8; FINGER_COUNT],
    buttons: u8,
    slots: &[Option<LedReading>; LED_SLOTS],
) -> [u8; INPUT_REPORT_LEN] {
    let mut out = [0u8; INPUT_REPORT_LEN];
    out[0] = INPUT_REPORT_ID;
    let mut put = |start: usize, len: usize, value: u16| {
        for k in 0..len {
            let bit = (value >> (len - 1 - k)) & 1;
            let pos = start + k;
            if bit == 1 {
                out[pos / 8] |= 1 << (7 - pos % 8);
            }
        }
    };
    let wire = [bends[1], bends[2], bends[3], bends[4], bends[0]];
    for (i, b) in wire.iter().enumerate() {
        put(8 + 6 * i, 6, u16::from((*b).min(63)));
    }
    put(40, 4, u16::from(buttons & 0xF));
    for (i, slot) in slots.iter().enumerate() {
        match slot {
            None => put(44 + 4 * i, 4, 0xF),
            Some(r) => {
                put(44 + 4 * i, 4, u16::from(r.led & 0x7));
                let base = 60 + 30 * i;
                put(base, 10, (r.upper_vertical as u16) & 0x3FF);
                put(base + 10, 10, (r.lower_vertical as u16) & 0x3FF);
                put(base + 20, 10, (r.horizontal as u16) & 0x3FF);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid::from_yaw_pitch_roll;

    const VECTOR: &str = "01 29 47 A8 C8 53 FF F1 93 9C 7F C0 00 00 00 00 00 00 00 00 00 00 00 00";
    const FEATURE_12: &str = "0c 00 ff 01 00 0c 00 ad ff 0d ff e5 ff e4 ff 50 00 1e ff cf ff dc 00 66 ff f6 00 a9 ff ef \
                              ff a5 00 cc 00 03 00 d6 fe ea ff c1 00 9b 00 c6 ff b8 00 d9 00 00 00 00 00 00 00 00 00 00 00 00";

    #[test]
    fn decodes_the_documented_input_vector() {
        let report = decode_input_report(&parse_hex(VECTOR).unwrap()).unwrap();
        // index 10, middle 20, ring 30, pinky 40, thumb 50; ours are thumb first.
        assert_eq!(report.bends, [50, 10, 20, 30, 40]);
        assert_eq!(report.buttons, 0x5);
        assert_eq!(
            report.slots[0],
            Some(LedReading {
                led: 3,
                upper_vertical: 100,
                lower_vertical: -100,
                horizontal: 511
            })
        );
        assert_eq!(report.slots[1..], [None, None, None]);
        assert_eq!(report.leds_seen(), 1 << 3);
    }

    #[test]
    fn encode_is_the_inverse_of_decode() {
        let bytes = parse_hex(VECTOR).unwrap();
        let report = decode_input_report(&bytes).unwrap();
        assert_eq!(
            encode_input_report(report.bends, report.buttons, &report.slots).to_vec(),
            bytes
        );
    }

    #[test]
    fn decodes_the_captured_geometry() {
        let g = GloveGeometry::decode(&parse_hex(FEATURE_12).unwrap()).unwrap();
        assert_eq!(g.hand, Hand::Right);
        let expected = [
            [255, 12, 173],
            [243, -27, -28],
            [176, 30, -49],
            [36, 102, -10],
            [-169, -17, -91],
            [-204, 3, 214],
            [278, -63, 155],
            [-198, -72, 217],
            [0, 0, 0],
            [0, 0, 0],
        ];
        for (i, e) in expected.iter().enumerate() {
            assert_eq!(&g.led_centi_inches(i), e, "LED {i}");
        }
        assert_eq!(g, GloveGeometry::default());
    }

    #[test]
    fn decodes_head_and_small_features() {
        let h = HeadCorrections::decode(&parse_hex("06 ed ed b3 1d 4f").unwrap()).unwrap();
        assert_eq!(h.raw, [-19, -19, -77, 29]);
        assert_eq!(h.separation_tenth_inch, 79);
        assert!((h.separation_m() - 0.200_66).abs() < 1e-4);
        assert_eq!(
            Firmware::decode(&[9, 4, 3]).unwrap(),
            Firmware { major: 4, minor: 3 }
        );
        assert_eq!(
            HeadCorrections::decode(&[6, 0, 0, 0, 0, 0]),
            Err(DecodeError::ZeroHeadSeparation)
        );
    }

    #[test]
    fn rejects_malformed_reports() {
        assert!(matches!(
            decode_input_report(&[1; 3]),
            Err(DecodeError::WrongLength { got: 3, .. })
        ));
        let mut bytes = parse_hex(VECTOR).unwrap();
        bytes[0] = 2;
        assert_eq!(
            decode_input_report(&bytes),
            Err(DecodeError::WrongReportId {
                expected: 1,
                got: 2
            })
        );
        // Two slots naming LED 3: the bends and buttons are kept, both conflicting slots dropped and counted.
        let good = decode_input_report(&parse_hex(VECTOR).unwrap()).unwrap();
        let mut dup = parse_hex(VECTOR).unwrap();
        dup[6] = 0x3F;
        let r = decode_input_report(&dup).unwrap();
        assert_eq!((r.bends, r.buttons), (good.bends, good.buttons));
        assert_eq!(r.conflicting_slots, 2);
        assert!(r.slots.iter().flatten().all(|l| l.led != 3));
        let mut g = parse_hex(FEATURE_12).unwrap();
        g[1] = 7;
        assert_eq!(
            GloveGeometry::decode(&g),
            Err(DecodeError::UnknownGloveType(7))
        );
        assert!(GloveGeometry::decode(&g[..20]).is_err());
        assert!(parse_hex("0g").is_err());
        assert!(parse_hex("123").is_err());
    }

    #[test]
    fn overflow_fix_unwraps_past_512() {
        let mut t = P5Tracker::default();
        let r = |v: i16| LedReading {
            led: 0,
            upper_vertical: v,
            lower_vertical: 0,
            horizontal: 0,
        };
        assert_eq!(t.fix_overflow(&r(500))[0], 500);
        // 600 wraps to 600 - 1024 = -424 on the wire.
        assert_eq!(t.fix_overflow(&r(-424))[0], 600);
        assert_eq!(t.fix_overflow(&r(-500 + 1024 - 1024))[0], -500 + 1024);
        // And from the other side.
        let mut t = P5Tracker::default();
        assert_eq!(t.fix_overflow(&r(-500))[0], -500);
        assert_eq!(t.fix_overflow(&r(424))[0], -600);
    }

    #[test]
    fn triangulation_round_trips() {
        let t = P5Tracker::default();
        for p in [
            DVec3::new(0.0, 0.0, 0.3),
            DVec3::new(0.1, -0.05, 0.2),
            DVec3::new(-0.15, 0.12, 0.45),
        ] {
            let v = t.led_values_for(p);
            let back = t.led_position(v).unwrap();
            assert!(back.distance(p) < 0.01, "{p:?} -> {v:?} -> {back:?}");
        }
    }

    /// Render the glove at a known pose into an input report, then recover the pose.
    #[test]
    fn recovers_wrist_pose_from_three_leds() {
        let mut t = P5Tracker::default();
        let rotation =
            from_yaw_pitch_roll(25f64.to_radians(), -10f64.to_radians(), 5f64.to_radians());
        let origin = DVec3::new(0.05, 0.02, 0.35);
        let slots = t.led_slots_for_pose(&rotation, origin, &[3, 4, 5, 0]);
        let bytes = encode_input_report([1, 2, 3, 4, 5], 0, &slots);
        let report = decode_input_report(&bytes).unwrap();
        let sample = t.process(&report, 0.5);
        assert_eq!(t.last_tracking(), Tracking::Full);
        let wrist = sample.wrist.unwrap();
        let o = wrist.orientation.unwrap();
        assert!((o.yaw - 25.0).abs() < 3.0, "{o:?}");
        assert!((o.pitch + 10.0).abs() < 3.0, "{o:?}");
        assert!((o.roll - 5.0).abs() < 3.0, "{o:?}");
        let pos = DVec3::new(
            f64::from(wrist.position[0]),
            f64::from(wrist.position[1]),
            f64::from(wrist.position[2]),
        );
        assert!(pos.distance(origin) < 0.02, "{pos:?}");
        assert_eq!(sample.raw_bends, [1, 2, 3, 4, 5]);
    }

    /// A million random byte strings (biased toward the right length and id, so the decoder's inner paths
    /// run too) never panic: each decodes or is rejected with a typed error.
    #[test]
    fn a_million_random_reports_never_panic() {
        let mut rng = crate::synthetic::SplitMix64::new(0x5EED);
        let mut tracker = P5Tracker::default();
        let mut buf = [0u8; 80];
        let (mut ok, mut rejected) = (0u32, 0u32);
        for i in 0..1_000_000u32 {
            let r = rng.next_u64();
            let len = match r % 4 {
                0 | 1 => INPUT_REPORT_LEN,
                2 => (r >> 8) as usize % 80,
                _ => FEATURE_GEOMETRY.1,
            };
            for chunk in buf[..len].chunks_mut(8) {
                let bytes = rng.next_u64().to_le_bytes();
                chunk.copy_from_slice(&bytes[..chunk.len()]);
            }
            if len > 0 && !(r >> 16).is_multiple_of(3) {
                buf[0] =
                    [INPUT_REPORT_ID, FEATURE_GEOMETRY.0, FEATURE_HEAD.0][(r >> 20) as usize % 3];
            }
            let data = &buf[..len];
            match decode_input_report(data) {
                Ok(report) => {
                    ok += 1;
                    let s = tracker.process(&report, f64::from(i));
                    assert!(s.raw_bends.iter().all(|b| *b <= 63));
                    if let Some(w) = s.wrist {
                        assert!(w.position.iter().all(|c| c.is_finite()), "{report:?}");
                    }
                }
                Err(_) => rejected += 1,
            }
            let _ = GloveGeometry::decode(data);
            let _ = HeadCorrections::decode(data);
            let _ = Firmware::decode(data);
        }
        assert!(
            ok > 50_000 && rejected > 100_000,
            "ok {ok}, rejected {rejected}"
        );
    }

    proptest::proptest! {
        /// Any well-formed report survives encode then decode unchanged.
        #[test]
        fn encode_decode_round_trips(
            bends in proptest::array::uniform5(0u8..64),
            buttons in 0u8..16,
            leds in proptest::sample::subsequence(vec![0u8, 1, 2, 3, 4, 5, 6, 7], 0..=4),
            values in proptest::collection::vec((-512i16..512, -512i16..512, -512i16..512), 4),
        ) {
            let mut slots = [None; LED_SLOTS];
            for (i, led) in leds.iter().enumerate() {
                let (a, b, c) = values[i];
                slots[i] = Some(LedReading { led: *led, upper_vertical: a, lower_vertical: b, horizontal: c });
            }
            let bytes = encode_input_report(bends, buttons, &slots);
            let report = decode_input_report(&bytes).unwrap();
            proptest::prop_assert_eq!(report.bends, bends);
            proptest::prop_assert_eq!(report.buttons, buttons);
            proptest::prop_assert_eq!(report.slots, slots);
        }
    }

    #[test]
    fn no_leds_means_not_tracked() {
        let mut t = P5Tracker::default();
        let bytes = encode_input_report([0; 5], 0, &[None; LED_SLOTS]);
        let s = t.process(&decode_input_report(&bytes).unwrap(), 0.0);
        assert_eq!(s.wrist, None);
        assert_eq!(t.last_tracking(), Tracking::NotTracked);
        // One LED: position only.
        let bytes = parse_hex(VECTOR).unwrap();
        let s = t.process(&decode_input_report(&bytes).unwrap(), 0.0);
        assert_eq!(t.last_tracking(), Tracking::PositionOnly);
        assert!(s.wrist.unwrap().orientation.is_none());
    }
}
