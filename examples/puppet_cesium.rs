//! Any skinned glTF character works the same way: CesiumMan (the glTF sample model), whose one clip has no name
//! and is chosen by index, calibrated on screen from a glove, then puppeteered.
//! The code is `glove_games::puppet_demo::cesium_app`, a thin call of `gltf_app`.
//!
//! ```text
//! cargo run --release --features glove_games/jpeg --example puppet_cesium -- [PATH/TO/CesiumMan.glb] [--source bot|...]
//! ```
//!
//! `bot` (the default) is a synthetic player who mimics CesiumMan's walk with two fingers. CesiumMan's skin is a
//! JPEG texture, which Bevy decodes only with its `jpeg` feature (`glove_games/jpeg`); without it the scene does
//! not load.

use puppetry::PuppetrySettings;
use std::path::PathBuf;

fn main() {
    let mut path = PathBuf::from("../shared/data/mocap/CesiumMan.glb");
    let mut source = "bot".to_owned();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--source" {
            source = args.next().unwrap_or_default();
        } else {
            path = PathBuf::from(a);
        }
    }
    let settings = PuppetrySettings {
        auto_accept: true,
        ..Default::default()
    };
    match glove_games::puppet_demo::cesium_app(&path, &source, settings) {
        Ok(mut app) => {
            app.run();
        }
        Err(e) => {
            eprintln!("puppet_cesium: {e}");
            std::process::exit(2);
        }
    }
}
