//! The OpenGloves serial protocol, as LucidGloves firmware speaks it: one text line per sample from the glove,
//! force-feedback lines to it. Pure decoding and encoding here (no port); [`crate::serial`] reads a port.
//!
//! Glove to host, the **alpha** encoding: a key, then its integer value, for each of
//! `A`..`E` (thumb..pinky curl), `F`/`G` (joystick x/y) and `P` (analog trigger); then flag letters that are
//! present only while true: `H` joystick click, `I` trigger button, `J` A button, `K` B button, `L` grab,
//! `M` pinch, `N` menu, `O` calibrate. Keys in parentheses (`(AB)` splay, `(AAA)` per joint) may follow. Keys
//! may be absent; unknown keys are skipped. The **legacy** encoding is 13 integers joined by `&`: five curls,
//! joystick x and y, then joystick click, trigger, A, B, grab and pinch as 0/1.
//!
//! Values are integers 0..=`ANALOG_MAX`: 1023 on AVR boards, 4095 on ESP32 boards ([`AnalogRange`]). The curl's
//! 0 is an open finger, `ANALOG_MAX` a closed one; the joystick's centre is half of it.
//!
//! Host to glove: force feedback `A<n>B<n>C<n>D<n>E<n>\n`, each 0 (free) ..= 1000 (held), thumb first
//! ([`encode_force_feedback`]).

use crate::sample::{Buttons, FINGER_COUNT, GloveSample};
use thiserror::Error;

/// The longest line accepted, bytes (a full alpha line with splay and per-joint keys is under 200).
pub const MAX_LINE_BYTES: usize = 512;
/// The largest value accepted in any field (a 16-bit converter's full scale); larger is a garbled line.
pub const MAX_VALUE: u32 = 65_535;
/// The most a force-feedback value may be: the drivers' scale, 0 free .. 1000 fully held.
pub const FORCE_FEEDBACK_MAX: u16 = 1000;

/// Extra button bits of a serial glove beyond the P5's four ([`Buttons::A`]..[`Buttons::D`]).
pub mod buttons {
    /// The glove's A button (`J`).
    pub const A: u8 = crate::Buttons::A;
    /// The glove's B button (`K`).
    pub const B: u8 = crate::Buttons::B;
    /// The joystick's click (`H`): a hop, for a glove without a tracked wrist.
    pub const JOYSTICK_CLICK: u8 = crate::Buttons::C;
    /// The trigger button (`I`).
    pub const TRIGGER: u8 = crate::Buttons::D;
    /// The grab gesture (`L`).
    pub const GRAB: u8 = 16;
    /// The pinch gesture (`M`).
    pub const PINCH: u8 = 32;
    /// The menu button (`N`).
    pub const MENU: u8 = 64;
    /// The calibrate button (`O`).
    pub const CALIBRATE: u8 = 128;
}

/// The flag letters and their [`buttons`] bits, in the order the firmware sends them.
const FLAGS: [(u8, u8); 8] = [
    (b'H', buttons::JOYSTICK_CLICK),
    (b'I', buttons::TRIGGER),
    (b'J', buttons::A),
    (b'K', buttons::B),
    (b'L', buttons::GRAB),
    (b'M', buttons::PINCH),
    (b'N', buttons::MENU),
    (b'O', buttons::CALIBRATE),
];

/// The legacy encoding's six 0/1 fields after the joystick, as [`buttons`] bits.
const LEGACY_FLAGS: [u8; 6] = [
    buttons::JOYSTICK_CLICK,
    buttons::TRIGGER,
    buttons::A,
    buttons::B,
    buttons::GRAB,
    buttons::PINCH,
];

/// The two line formats of OpenGloves firmware.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Keyed values: `A512B300...`.
    Alpha,
    /// Thirteen integers joined by `&`.
    Legacy,
}

/// A board's full-scale value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnalogRange {
    /// Decide from what arrives: 1023 (AVR) until a value above it arrives, then 4095 (ESP32), then the
    /// largest value seen rounded up to `2^n - 1`.
    Detect,
    /// A fixed full scale (1023 for AVR, 4095 for ESP32).
    Fixed(u16),
}

impl AnalogRange {
    /// AVR boards (Arduino Nano, Uno): 10-bit converters.
    pub const AVR: u16 = 1023;
    /// ESP32 boards: 12-bit converters.
    pub const ESP32: u16 = 4095;
}

/// One line, decoded but not yet scaled: what the glove said.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Frame {
    /// Curl per finger, thumb first, where the line has it.
    pub curls: [Option<u32>; FINGER_COUNT],
    /// Joystick x and y, where the line has them.
    pub joystick: [Option<u32>; 2],
    /// The analog trigger.
    pub trigger: Option<u32>,
    /// Flags present, as [`buttons`] bits.
    pub buttons: u8,
    /// Keys that this decoder does not know (skipped).
    pub unknown_keys: u16,
}

impl Frame {
    /// The largest value in the frame.
    fn largest(&self) -> u32 {
        self.curls
            .iter()
            .chain(&self.joystick)
            .chain(std::iter::once(&self.trigger))
            .flatten()
            .copied()
            .max()
            .unwrap_or(0)
    }
}

/// Why a line was dropped.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum LineError {
    /// Longer than [`MAX_LINE_BYTES`] (its bytes up to the next newline were discarded).
    #[error("a line of more than {MAX_LINE_BYTES} bytes (dropped up to its end)")]
    TooLong,
    /// Bytes that are not printable ASCII.
    #[error("byte 0x{0:02x} is not part of the OpenGloves protocol")]
    NotText(u8),
    /// A character where a key or a value should be.
    #[error("unexpected {0:?} at column {1}")]
    Unexpected(char, usize),
    /// A key that needs a number has none.
    #[error("key {0} has no value")]
    MissingValue(String),
    /// A flag letter with a number.
    #[error("flag {0} takes no value")]
    FlagWithValue(char),
    /// The same key twice in one line.
    #[error("key {0} appears twice")]
    Repeated(String),
    /// A number over [`MAX_VALUE`] or over the board's fixed range.
    #[error("value {value} of key {key} is over {max}")]
    OutOfRange {
        /// The key.
        key: String,
        /// Its value (saturated at `u32::MAX`).
        value: u32,
        /// The largest accepted.
        max: u32,
    },
    /// A legacy line without 13 fields.
    #[error("a legacy line has 13 values joined by '&', this one has {0}")]
    LegacyFields(usize),
    /// No finger curl in the line (a firmware line always has some).
    #[error("no finger curls (keys A to E)")]
    NoCurls,
}

/// Which encoding a line is in: legacy lines hold `&`, alpha lines start with a key.
pub fn encoding_of(line: &[u8]) -> Encoding {
    if line.contains(&b'&') {
        Encoding::Legacy
    } else {
        Encoding::Alpha
    }
}

/// Decode one line of either encoding (trailing `\r` and spaces ignored).
///
/// # Errors
/// A [`LineError`] saying what is wrong; nothing is guessed.
pub fn parse_line(line: &[u8]) -> Result<Frame, LineError> {
    if line.len() > MAX_LINE_BYTES {
        return Err(LineError::TooLong);
    }
    if let Some(&b) = line
        .iter()
        .find(|b| !(b.is_ascii_graphic() || matches!(b, b' ' | b'\r' | b'\n' | b'\t')))
    {
        return Err(LineError::NotText(b));
    }
    // Printable ASCII only, so this is valid UTF-8.
    let text = std::str::from_utf8(line).unwrap_or_default().trim();
    match encoding_of(text.as_bytes()) {
        Encoding::Legacy => parse_legacy(text),
        Encoding::Alpha => parse_alpha(text),
    }
}

fn parse_alpha(text: &str) -> Result<Frame, LineError> {
    let bytes = text.as_bytes();
    let mut frame = Frame::default();
    let mut seen: Vec<&str> = Vec::with_capacity(16);
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        let key = match bytes[i] {
            b'A'..=b'Z' => {
                i += 1;
                &text[start..i]
            }
            b'(' => {
                let close = text[i..]
                    .find(')')
                    .filter(|n| (2..=6).contains(n))
                    .ok_or(LineError::Unexpected('(', i + 1))?;
                let inner = &text[i + 1..i + close];
                if !inner.bytes().all(|b| b.is_ascii_uppercase()) {
                    return Err(LineError::Unexpected('(', i + 1));
                }
                i += close + 1;
                inner
            }
            b' ' | b'\t' => {
                i += 1;
                continue;
            }
            other => return Err(LineError::Unexpected(char::from(other), i + 1)),
        };
        let digits = bytes[i..].iter().take_while(|b| b.is_ascii_digit()).count();
        let value = (digits > 0).then(|| number(&text[i..i + digits]));
        i += digits;
        if seen.contains(&key) {
            return Err(LineError::Repeated(key.to_owned()));
        }
        seen.push(key);
        store(&mut frame, key, value)?;
    }
    Ok(frame)
}

/// A run of digits as a number, saturating (a huge number is then refused as out of range).
fn number(digits: &str) -> u32 {
    digits.bytes().fold(0u32, |n, d| {
        n.saturating_mul(10).saturating_add(u32::from(d - b'0'))
    })
}

fn store(frame: &mut Frame, key: &str, value: Option<u32>) -> Result<(), LineError> {
    if let Some(v) = value
        && v > MAX_VALUE
    {
        return Err(LineError::OutOfRange {
            key: key.to_owned(),
            value: v,
            max: MAX_VALUE,
        });
    }
    let need = || value.ok_or_else(|| LineError::MissingValue(key.to_owned()));
    match key.as_bytes() {
        [k @ b'A'..=b'E'] => frame.curls[usize::from(k - b'A')] = Some(need()?),
        [b'F'] => frame.joystick[0] = Some(need()?),
        [b'G'] => frame.joystick[1] = Some(need()?),
        [b'P'] => frame.trigger = Some(need()?),
        [flag @ b'H'..=b'O'] => {
            if value.is_some() {
                return Err(LineError::FlagWithValue(char::from(*flag)));
            }
            frame.buttons |= FLAGS
                .iter()
                .find(|(letter, _)| letter == flag)
                .map_or(0, |(_, bit)| *bit);
        }
        _ => frame.unknown_keys = frame.unknown_keys.saturating_add(1),
    }
    Ok(())
}

fn parse_legacy(text: &str) -> Result<Frame, LineError> {
    let fields: Vec<&str> = text.split('&').map(str::trim).collect();
    if fields.len() != 13 {
        return Err(LineError::LegacyFields(fields.len()));
    }
    let mut values = [0u32; 13];
    for (k, (field, value)) in fields.iter().zip(&mut values).enumerate() {
        if field.is_empty() || !field.bytes().all(|b| b.is_ascii_digit()) {
            let column = fields[..k].iter().map(|f| f.len() + 1).sum::<usize>() + 1;
            let c = field.chars().find(|c| !c.is_ascii_digit()).unwrap_or('&');
            return Err(LineError::Unexpected(c, column));
        }
        *value = number(field);
        if *value > MAX_VALUE {
            return Err(LineError::OutOfRange {
                key: format!("field {}", k + 1),
                value: *value,
                max: MAX_VALUE,
            });
        }
    }
    let mut frame = Frame::default();
    for (curl, v) in frame.curls.iter_mut().zip(&values[..5]) {
        *curl = Some(*v);
    }
    frame.joystick = [Some(values[5]), Some(values[6])];
    for (v, bit) in values[7..].iter().zip(LEGACY_FLAGS) {
        if *v != 0 {
            frame.buttons |= bit;
        }
    }
    Ok(frame)
}

/// Turns a glove's lines into [`GloveSample`]s: scales by the board's range, and keeps a finger's last curl
/// when a line leaves its key out (a line without any curl is refused: it carries no sample).
#[derive(Clone, Debug)]
pub struct Decoder {
    range: AnalogRange,
    full_scale: u32,
    curls: [Option<u32>; FINGER_COUNT],
    joystick: [Option<u32>; 2],
    encoding: Option<Encoding>,
}

impl Decoder {
    /// A decoder for a board of this range.
    pub fn new(range: AnalogRange) -> Self {
        let full_scale = match range {
            AnalogRange::Detect => u32::from(AnalogRange::AVR),
            AnalogRange::Fixed(max) => u32::from(max.max(1)),
        };
        Decoder {
            range,
            full_scale,
            curls: [None; FINGER_COUNT],
            joystick: [None; 2],
            encoding: None,
        }
    }

    /// The full scale in use (detected or fixed).
    pub fn full_scale(&self) -> u32 {
        self.full_scale
    }

    /// The encoding of the last line decoded.
    pub fn encoding(&self) -> Option<Encoding> {
        self.encoding
    }

    /// Forget the glove's last values (after a reconnect; a detected range is kept: it is the board's).
    pub fn reset(&mut self) {
        self.curls = [None; FINGER_COUNT];
        self.joystick = [None; 2];
    }

    /// Decode one line into a sample at `time` (the receiver's clock, seconds).
    ///
    /// # Errors
    /// A malformed line, a value over a fixed range, or a line without curls; the decoder's state is then
    /// unchanged.
    pub fn decode(&mut self, line: &[u8], time: f64) -> Result<GloveSample, LineError> {
        let frame = parse_line(line)?;
        let largest = frame.largest();
        let full_scale = match self.range {
            AnalogRange::Fixed(max) if largest > u32::from(max) => {
                return Err(LineError::OutOfRange {
                    key: "a value".into(),
                    value: largest,
                    max: u32::from(max),
                });
            }
            AnalogRange::Fixed(_) => self.full_scale,
            AnalogRange::Detect if largest <= self.full_scale => self.full_scale,
            AnalogRange::Detect if largest <= u32::from(AnalogRange::ESP32) => {
                u32::from(AnalogRange::ESP32)
            }
            AnalogRange::Detect => largest
                .saturating_add(1)
                .checked_next_power_of_two()
                .map_or(u32::MAX, |p| p - 1),
        };
        let full_scale = full_scale.max(largest);
        if frame.curls.iter().all(Option::is_none) {
            return Err(LineError::NoCurls);
        }
        let mut curls = self.curls;
        for (kept, new) in curls.iter_mut().zip(frame.curls) {
            *kept = new.or(*kept);
        }
        let mut joystick = self.joystick;
        for (kept, new) in joystick.iter_mut().zip(frame.joystick) {
            *kept = new.or(*kept);
        }
        self.full_scale = full_scale;
        self.curls = curls;
        self.joystick = joystick;
        self.encoding = Some(encoding_of(line));
        let scale = f64::from(full_scale);
        let bends = curls.map(|c| (f64::from(c.unwrap_or(0)) / scale).clamp(0.0, 1.0) as f32);
        let mut sample = GloveSample::from_bends(time, bends);
        sample.buttons = Buttons(frame.buttons);
        sample.joystick = match joystick {
            [Some(x), Some(y)] => {
                let axis = |v: u32| (f64::from(v) / scale * 2.0 - 1.0).clamp(-1.0, 1.0) as f32;
                Some([axis(x), axis(y)])
            }
            _ => None,
        };
        Ok(sample)
    }
}

/// Assembles lines from the bytes a port hands out, in whatever pieces they come: a line longer than
/// [`MAX_LINE_BYTES`] is reported once and skipped to its end, without growing the buffer.
#[derive(Clone, Debug, Default)]
pub struct LineAssembler {
    buf: Vec<u8>,
    overlong: bool,
}

/// What [`LineAssembler::push`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Assembled<'a> {
    /// A complete line, without its `\n`.
    Line(&'a [u8]),
    /// A line over [`MAX_LINE_BYTES`] was dropped.
    TooLong,
}

impl LineAssembler {
    /// An empty assembler.
    pub fn new() -> Self {
        Self::default()
    }

    /// Drop a partial line (the port closed mid-line).
    pub fn clear(&mut self) {
        self.buf.clear();
        self.overlong = false;
    }

    /// Feed bytes; `each` gets every complete line (and every overlong one) in order.
    pub fn push(&mut self, bytes: &[u8], mut each: impl FnMut(Assembled<'_>)) {
        for piece in bytes.split_inclusive(|b| *b == b'\n') {
            let (body, ends) = match piece.split_last() {
                Some((b'\n', body)) => (body, true),
                _ => (piece, false),
            };
            if !self.overlong {
                if self.buf.len() + body.len() > MAX_LINE_BYTES {
                    self.buf.clear();
                    self.overlong = true;
                    each(Assembled::TooLong);
                } else {
                    self.buf.extend_from_slice(body);
                }
            }
            if ends {
                if !self.overlong {
                    each(Assembled::Line(&self.buf));
                }
                self.buf.clear();
                self.overlong = false;
            }
        }
    }
}

/// A bend 0..=1 as a curl value of a board of `full_scale`.
fn curl_value(bend: f32, full_scale: u16) -> f64 {
    (f64::from(bend).clamp(0.0, 1.0) * f64::from(full_scale)).round()
}

/// A joystick axis -1..=1 as a value of a board of `full_scale` (the centre at half of it).
fn axis_value(axis: f32, full_scale: u16) -> f64 {
    ((f64::from(axis).clamp(-1.0, 1.0) + 1.0) * 0.5 * f64::from(full_scale)).round()
}

/// The alpha-encoded line a glove would send for a sample (the emulator's and the tests' side): curls and
/// joystick scaled to `full_scale`, the flags of its buttons, `\n` at the end.
pub fn encode_alpha(sample: &GloveSample, full_scale: u16) -> String {
    use std::fmt::Write;
    let mut line = String::with_capacity(64);
    for (key, bend) in ['A', 'B', 'C', 'D', 'E'].into_iter().zip(sample.bends) {
        let _ = write!(line, "{key}{}", curl_value(bend, full_scale));
    }
    let [x, y] = sample.joystick.unwrap_or([0.0, 0.0]);
    for (key, axis) in [('F', x), ('G', y)] {
        let _ = write!(line, "{key}{}", axis_value(axis, full_scale));
    }
    line.push_str("P0");
    for (letter, bit) in FLAGS {
        if sample.buttons.0 & bit != 0 {
            line.push(char::from(letter));
        }
    }
    line.push('\n');
    line
}

/// The legacy-encoded line for a sample (13 values joined by `&`).
pub fn encode_legacy(sample: &GloveSample, full_scale: u16) -> String {
    let [x, y] = sample.joystick.unwrap_or([0.0, 0.0]);
    let values: Vec<String> = sample
        .bends
        .iter()
        .map(|b| curl_value(*b, full_scale).to_string())
        .chain([x, y].map(|a| axis_value(a, full_scale).to_string()))
        .chain(LEGACY_FLAGS.map(|bit| u8::from(sample.buttons.0 & bit != 0).to_string()))
        .collect();
    let mut line = values.join("&");
    line.push('\n');
    line
}

/// The force-feedback line for five forces 0..=1 (thumb first): `A<n>B<n>C<n>D<n>E<n>\n`, each 0..=1000. A
/// force that is not finite is sent as 0 (free).
pub fn encode_force_feedback(forces: [f32; FINGER_COUNT]) -> String {
    use std::fmt::Write;
    let mut line = String::with_capacity(32);
    for (key, f) in ['A', 'B', 'C', 'D', 'E'].into_iter().zip(forces) {
        let f = if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let v = (f * f32::from(FORCE_FEEDBACK_MAX)).round() as u16;
        let _ = write!(line, "{key}{v}");
    }
    line.push('\n');
    line
}

/// Parse a force-feedback line (the emulator's side): the five values, thumb first.
///
/// # Errors
/// A line that is not five keys `A`..`E` with values up to 1000.
pub fn parse_force_feedback(line: &[u8]) -> Result<[u16; FINGER_COUNT], LineError> {
    let frame = parse_alpha(std::str::from_utf8(line).unwrap_or_default().trim())?;
    let mut out = [0u16; FINGER_COUNT];
    for (k, (o, c)) in out.iter_mut().zip(frame.curls).enumerate() {
        let key = char::from(b'A' + k as u8).to_string();
        let v = c.ok_or_else(|| LineError::MissingValue(key.clone()))?;
        *o = u16::try_from(v)
            .ok()
            .filter(|v| *v <= FORCE_FEEDBACK_MAX)
            .ok_or(LineError::OutOfRange {
                key,
                value: v,
                max: u32::from(FORCE_FEEDBACK_MAX),
            })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
