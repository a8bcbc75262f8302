//! A glove source named on the command line ([`glove_device::GloveSourceSpec`]: `p5`, `virtual`, `synth[:HZ]`,
//! `udp[:PORT]`, `replay:FILE.csv`, `bot`) as the glove input plugin that serves it.

use glove_device::{GloveSourceSpec, NetworkConfig, SyntheticSettings};
use glove_input::{GloveInputPlugin, ReplayConfig, VirtualGloveConfig};

/// The glove input plugin for `spec`. A replay loops.
///
/// # Errors
/// For `bot`: a bot plays a character's clip, so only the demos and the games (`--input bot`) have one.
pub fn glove_plugin(spec: &GloveSourceSpec) -> Result<GloveInputPlugin, String> {
    let base = GloveInputPlugin::empty();
    Ok(match spec {
        GloveSourceSpec::P5 => base.with_p5(true),
        GloveSourceSpec::Virtual => base.with_virtual_glove(VirtualGloveConfig::default()),
        GloveSourceSpec::Synth(hz) => base.with_synthetic(SyntheticSettings::walking_at(*hz)),
        GloveSourceSpec::Udp(port) => base.with_network(NetworkConfig::loopback(*port)),
        GloveSourceSpec::Replay(path) => base.with_replay(ReplayConfig {
            path: path.clone(),
            looping: true,
            real_time: true,
        }),
        GloveSourceSpec::Bot => {
            return Err(
                "the bot mimics a character's clip: use it with a demo (glove-games demo fox --source bot) or a game (--input bot)"
                    .into(),
            );
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_source_but_the_bot_has_a_plugin() {
        for text in ["p5", "virtual", "synth:2", "udp:9000", "replay:a.csv"] {
            let spec = GloveSourceSpec::parse(text).unwrap();
            assert!(glove_plugin(&spec).is_ok(), "{text}");
        }
        let e = glove_plugin(&GloveSourceSpec::Bot).unwrap_err();
        assert!(e.contains("--input bot"), "{e}");
    }
}
