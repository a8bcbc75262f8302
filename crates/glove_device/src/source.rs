//! The one way every tool names a glove source on its command line: `p5`, `serial:PATH[:BAUD[:MAX]]`,
//! `virtual`, `synth[:HZ]`, `udp[:PORT]`, `replay:FILE.csv` or `bot` (`glove --source`, `glove-games --source`
//! and `--input`).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// A glove source named on a command line. Each tool serves the ones it can (the `glove` tool has no window
/// for the virtual glove and no clip for a bot) and says which it cannot.
#[derive(Clone, Debug, PartialEq)]
pub enum GloveSourceSpec {
    /// Real P5 gloves over USB HID.
    P5,
    /// A LucidGloves or other OpenGloves glove on a serial port (USB or Bluetooth serial).
    Serial {
        /// The port (`/dev/ttyUSB0`, `/dev/ttyACM0`, `/dev/rfcomm0`, `COM3`).
        path: PathBuf,
        /// Baud rate (115200 unless given).
        baud: u32,
        /// The board's full scale (1023 AVR, 4095 ESP32); detected when `None`.
        full_scale: Option<u16>,
    },
    /// The keyboard/mouse glove of a game window (J/K walk, the mouse turns, Space hops, F is button A).
    Virtual,
    /// A synthetic finger-walking glove at this cadence (Hz; `synth` alone is 1.5 Hz).
    Synth(f64),
    /// UDP JSON samples from a hand tracker on this loopback port (`udp` alone is the default port).
    Udp(u16),
    /// A glove recording (CSV), replayed at its own pace.
    Replay(PathBuf),
    /// A simulated player that mimics the character's clip (`glove-bot` is the same).
    Bot,
}

/// The accepted forms, for error messages and help.
pub const SOURCE_FORMS: &str =
    "p5, serial:PATH[:BAUD[:MAX]], virtual, synth[:HZ], udp[:PORT], replay:FILE.csv or bot";

/// The baud rate of LucidGloves firmware, for `serial:PATH` without one.
pub const DEFAULT_SERIAL_BAUD: u32 = 115_200;
/// Baud rates a serial glove may be opened at.
pub const BAUD_RANGE: std::ops::RangeInclusive<u32> = 300..=4_000_000;
/// Full scales a serial glove's board may have (8- to 16-bit converters).
pub const FULL_SCALE_RANGE: std::ops::RangeInclusive<u16> = 255..=65_535;

impl GloveSourceSpec {
    /// The synthetic glove's cadence when none is given, Hz.
    pub const DEFAULT_SYNTH_HZ: f64 = 1.5;

    /// Parse one of [`SOURCE_FORMS`].
    ///
    /// # Errors
    /// A message naming the text and listing the forms.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (kind, arg) = text
            .split_once(':')
            .map_or((text, None), |(k, a)| (k, Some(a)));
        let bad = |why: &str| format!("unknown glove source {text:?}{why}; use {SOURCE_FORMS}");
        match (kind, arg) {
            ("p5", None) => Ok(Self::P5),
            ("virtual", None) => Ok(Self::Virtual),
            ("bot" | "glove-bot", None) => Ok(Self::Bot),
            ("synth", None) => Ok(Self::Synth(Self::DEFAULT_SYNTH_HZ)),
            ("synth", Some(hz)) => hz
                .parse::<f64>()
                .ok()
                .filter(|h| h.is_finite() && *h > 0.0 && *h <= 20.0)
                .map(Self::Synth)
                .ok_or_else(|| bad(" (the cadence is a number of Hz above 0, at most 20)")),
            ("udp", None) => Ok(Self::Udp(crate::network::DEFAULT_PORT)),
            ("udp", Some(p)) => p
                .parse()
                .map(Self::Udp)
                .map_err(|_| bad(" (the port is a number up to 65535)")),
            ("serial", Some(rest)) => Self::parse_serial(rest).map_err(|why| bad(&why)),
            ("serial", None) => Err(bad(" (say which port: serial:/dev/ttyUSB0)")),
            ("replay", Some(f)) if !f.is_empty() => Ok(Self::Replay(PathBuf::from(f))),
            ("replay", _) => Err(bad(" (say which recording: replay:FILE.csv)")),
            _ => Err(bad("")),
        }
    }
}

impl GloveSourceSpec {
    /// `PATH[:BAUD[:MAX]]`: trailing numbers are the baud rate and the full scale (a path may hold colons).
    fn parse_serial(rest: &str) -> Result<Self, String> {
        let mut parts: Vec<&str> = rest.split(':').collect();
        let mut numbers = Vec::new();
        while parts.len() > 1
            && numbers.len() < 2
            && parts
                .last()
                .is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
        {
            numbers.insert(0, parts.pop().unwrap_or_default());
        }
        let path = parts.join(":");
        if path.is_empty() {
            return Err(" (say which port: serial:/dev/ttyUSB0)".into());
        }
        let baud = match numbers.first() {
            None => DEFAULT_SERIAL_BAUD,
            Some(b) => b
                .parse::<u32>()
                .ok()
                .filter(|b| BAUD_RANGE.contains(b))
                .ok_or_else(|| {
                    format!(
                        " (the baud rate is {} to {}; LucidGloves use 115200)",
                        BAUD_RANGE.start(),
                        BAUD_RANGE.end()
                    )
                })?,
        };
        let full_scale = match numbers.get(1) {
            None => None,
            Some(m) => Some(
                m.parse::<u16>()
                    .ok()
                    .filter(|m| FULL_SCALE_RANGE.contains(m))
                    .ok_or_else(|| {
                        format!(
                            " (the full scale is {} to {}: 1023 on AVR boards, 4095 on ESP32)",
                            FULL_SCALE_RANGE.start(),
                            FULL_SCALE_RANGE.end()
                        )
                    })?,
            ),
        };
        Ok(Self::Serial {
            path: PathBuf::from(path),
            baud,
            full_scale,
        })
    }

    /// Whether gloves of this source track the wrist (P5 towers, hand trackers, recordings and simulated
    /// players may; a serial glove never does: it steers with its joystick and hops with a button).
    pub fn may_track_wrist(&self) -> bool {
        !matches!(self, Self::Serial { .. })
    }
}

impl FromStr for GloveSourceSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl fmt::Display for GloveSourceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::P5 => write!(f, "p5"),
            Self::Serial {
                path,
                baud,
                full_scale,
            } => {
                write!(f, "serial:{}:{baud}", path.display())?;
                match full_scale {
                    Some(m) => write!(f, ":{m}"),
                    None => Ok(()),
                }
            }
            Self::Virtual => write!(f, "virtual"),
            Self::Synth(hz) => write!(f, "synth:{hz}"),
            Self::Udp(port) => write!(f, "udp:{port}"),
            Self::Replay(path) => write!(f, "replay:{}", path.display()),
            Self::Bot => write!(f, "bot"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn serial(path: &str, baud: u32, full_scale: Option<u16>) -> GloveSourceSpec {
        GloveSourceSpec::Serial {
            path: path.into(),
            baud,
            full_scale,
        }
    }

    #[test]
    fn every_form_parses_and_prints_back() {
        for (text, spec) in [
            ("p5", GloveSourceSpec::P5),
            ("virtual", GloveSourceSpec::Virtual),
            ("synth", GloveSourceSpec::Synth(1.5)),
            ("synth:2", GloveSourceSpec::Synth(2.0)),
            ("udp", GloveSourceSpec::Udp(crate::network::DEFAULT_PORT)),
            ("udp:9000", GloveSourceSpec::Udp(9000)),
            ("replay:a.csv", GloveSourceSpec::Replay("a.csv".into())),
            ("bot", GloveSourceSpec::Bot),
            ("glove-bot", GloveSourceSpec::Bot),
            ("serial:/dev/ttyUSB0", serial("/dev/ttyUSB0", 115_200, None)),
            ("serial:COM3:9600", serial("COM3", 9600, None)),
            (
                "serial:/dev/rfcomm0:115200:4095",
                serial("/dev/rfcomm0", 115_200, Some(4095)),
            ),
            ("serial:/tmp/a:b:57600", serial("/tmp/a:b", 57_600, None)),
        ] {
            assert_eq!(GloveSourceSpec::parse(text), Ok(spec.clone()), "{text}");
            assert_eq!(
                GloveSourceSpec::parse(&spec.to_string()),
                Ok(spec),
                "{text} prints as it parses"
            );
        }
    }

    #[test]
    fn bad_forms_say_what_is_wrong_and_list_the_forms() {
        for (text, why) in [
            ("glove", "use p5"),
            ("synth:-1", "above 0"),
            ("synth:NaN", "above 0"),
            ("udp:99999", "65535"),
            ("replay:", "replay:FILE.csv"),
            ("replay", "replay:FILE.csv"),
            ("p5:2", "use p5"),
            ("serial", "which port"),
            ("serial:", "which port"),
            ("serial::115200", "which port"),
            ("serial:/dev/ttyUSB0:0", "baud rate"),
            ("serial:/dev/ttyUSB0:99999999999", "baud rate"),
            ("serial:/dev/ttyUSB0:115200:7", "full scale"),
            ("serial:/dev/ttyUSB0:115200:70000", "full scale"),
        ] {
            let e = GloveSourceSpec::parse(text).unwrap_err();
            assert!(
                e.contains(why) && e.contains(&format!("{text:?}")),
                "{text}: {e}"
            );
            assert!(e.contains(SOURCE_FORMS), "{e}");
        }
    }
}
