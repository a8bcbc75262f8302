//! A glove source named on the command line ([`glove_device::GloveSourceSpec`]: `p5`, `virtual`, `synth[:HZ]`,
//! `udp[:PORT]`, `replay:FILE.csv`, `bot`) as the glove input plugin that serves it.

use glove_device::GloveSourceSpec;
use glove_input::GloveInputPlugin;

/// The glove input plugin for `spec` ([`GloveInputPlugin::with_source`]). A replay loops.
///
/// # Errors
/// For `bot`: a bot plays a character's clip, so only the demos and the games (`--input bot`) have one.
pub fn glove_plugin(spec: &GloveSourceSpec) -> Result<GloveInputPlugin, String> {
    GloveInputPlugin::empty()
        .with_source(spec)
        .map_err(|e| e.to_string())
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
