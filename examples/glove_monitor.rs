//! A window that shows each glove's bends, wrist pose and buttons live, with a plot of the last seconds of
//! each finger.
//!
//! ```text
//! cargo run --release --example glove_monitor -- [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv]
//! ```
//!
//! With `--source virtual`: hold J and K alternately to walk the index and middle fingers, move the mouse
//! sideways to turn the wrist, hold Space to raise it, F is button A.

use glove_device::GloveSourceSpec;
use glove_games::monitor::monitor_app;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut source = GloveSourceSpec::P5;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--source" => match args.next().as_deref().map(GloveSourceSpec::parse) {
                Some(Ok(s)) => source = s,
                Some(Err(e)) => {
                    eprintln!("glove_monitor: {e}");
                    std::process::exit(2);
                }
                None => {
                    eprintln!("glove_monitor: --source needs a value");
                    std::process::exit(2);
                }
            },
            other => {
                eprintln!(
                    "glove_monitor: unknown argument {other:?}; usage: glove_monitor [--source SOURCE]"
                );
                std::process::exit(2);
            }
        }
    }
    match monitor_app(&source, None) {
        Ok(mut app) => {
            app.run();
        }
        Err(e) => {
            eprintln!("glove_monitor: {e}");
            std::process::exit(2);
        }
    }
}
