//! Choosing a glove source from the command line: `--source p5|virtual|synth|udp|replay`.

use glove_device::{NetworkConfig, Script, SyntheticSettings};
use glove_input::{GloveInputPlugin, ReplayConfig, VirtualGloveConfig};
use std::path::PathBuf;

/// A glove source a player or a test picks.
#[derive(Clone, Debug, PartialEq)]
pub enum SourceChoice {
    /// Real P5 gloves.
    P5,
    /// The keyboard/mouse glove (J/K walk, mouse turns, Space hops, F is button A).
    Virtual,
    /// A synthetic finger-walking glove at the given cadence (Hz).
    Synthetic(f64),
    /// UDP JSON samples on this loopback port.
    Udp(u16),
    /// A recording, looped.
    Replay(PathBuf),
}

impl SourceChoice {
    /// Parse `p5`, `virtual`, `synth[:HZ]`, `udp[:PORT]` or `replay:FILE`.
    ///
    /// # Errors
    /// A message listing the accepted forms.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (kind, arg) = text
            .split_once(':')
            .map_or((text, None), |(k, a)| (k, Some(a)));
        let bad = || {
            format!(
                "unknown glove source {text:?}; use p5, virtual, synth[:HZ], udp[:PORT] or replay:FILE.csv"
            )
        };
        match (kind, arg) {
            ("p5", None) => Ok(SourceChoice::P5),
            ("virtual", None) => Ok(SourceChoice::Virtual),
            ("synth", None) => Ok(SourceChoice::Synthetic(1.5)),
            ("synth", Some(hz)) => hz
                .parse::<f64>()
                .ok()
                .filter(|h| h.is_finite() && (0.0..=20.0).contains(h))
                .map(SourceChoice::Synthetic)
                .ok_or_else(bad),
            ("udp", None) => Ok(SourceChoice::Udp(glove_device::network::DEFAULT_PORT)),
            ("udp", Some(p)) => p.parse().map(SourceChoice::Udp).map_err(|_| bad()),
            ("replay", Some(f)) if !f.is_empty() => Ok(SourceChoice::Replay(PathBuf::from(f))),
            _ => Err(bad()),
        }
    }

    /// The glove input plugin for this source.
    pub fn plugin(&self) -> GloveInputPlugin {
        let base = GloveInputPlugin::empty();
        match self {
            SourceChoice::P5 => base.with_p5(true),
            SourceChoice::Virtual => base.with_virtual_glove(VirtualGloveConfig::default()),
            SourceChoice::Synthetic(hz) => base.with_synthetic(SyntheticSettings {
                cadence: Script::constant(*hz),
                ..Default::default()
            }),
            SourceChoice::Udp(port) => base.with_network(NetworkConfig {
                bind: std::net::SocketAddr::from(([127, 0, 0, 1], *port)),
                ..Default::default()
            }),
            SourceChoice::Replay(path) => base.with_replay(ReplayConfig {
                path: path.clone(),
                looping: true,
                real_time: true,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_form() {
        assert_eq!(SourceChoice::parse("p5"), Ok(SourceChoice::P5));
        assert_eq!(
            SourceChoice::parse("synth:2"),
            Ok(SourceChoice::Synthetic(2.0))
        );
        assert_eq!(SourceChoice::parse("udp:9000"), Ok(SourceChoice::Udp(9000)));
        assert_eq!(
            SourceChoice::parse("replay:a.csv"),
            Ok(SourceChoice::Replay("a.csv".into()))
        );
        assert!(SourceChoice::parse("synth:-1").is_err());
        assert!(
            SourceChoice::parse("glove")
                .unwrap_err()
                .contains("replay:FILE.csv")
        );
    }
}
