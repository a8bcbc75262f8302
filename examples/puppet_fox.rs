//! A complete minimal puppet: the Fox from a glTF file, calibrated on screen from a glove, then puppeteered.
//! The code is in `glove_games::puppet_demo` (read it: about a hundred lines).
//!
//! ```text
//! cargo run --release --example puppet_fox -- [PATH/TO/Fox.glb] [--source bot|virtual|p5|udp[:PORT]]
//! ```
//!
//! `bot` (the default) is a synthetic player who mimics the Fox's walk (index finger = left hind leg), so the
//! example runs with no glove at all: the walk loops for a 3 s countdown, the bot's fingers are recorded for 8
//! gait cycles, the calibration report is logged, and the Fox then walks from the bot's fingers.

use puppetry::PuppetrySettings;
use std::path::PathBuf;

fn main() {
    let mut path = PathBuf::from("../shared/data/mocap/Fox.glb");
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
    match glove_games::puppet_demo::fox_app(&path, &source, settings) {
        Ok(mut app) => {
            app.run();
        }
        Err(e) => {
            eprintln!("puppet_fox: {e}");
            std::process::exit(2);
        }
    }
}
