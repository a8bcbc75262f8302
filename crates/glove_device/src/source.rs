//! The one way every tool names a glove source on its command line: `p5`, `virtual`, `synth[:HZ]`,
//! `udp[:PORT]`, `replay:FILE.csv` or `bot` (`glove --source`, `glove-games --source` and `--input`).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// A glove source named on a command line. Each tool serves the ones it can (the `glove` tool has no window
/// for the virtual glove and no clip for a bot) and says which it cannot.
#[derive(Clone, Debug, PartialEq)]
pub enum GloveSourceSpec {
    /// Real P5 gloves over USB HID.
    P5,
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
pub const SOURCE_FORMS: &str = "p5, virtual, synth[:HZ], udp[:PORT], replay:FILE.csv or bot";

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
            ("replay", Some(f)) if !f.is_empty() => Ok(Self::Replay(PathBuf::from(f))),
            ("replay", _) => Err(bad(" (say which recording: replay:FILE.csv)")),
            _ => Err(bad("")),
        }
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
