//! `glove-games`: the glove-puppetry demo application.
//!
//! Today it opens the glove monitor (the games, launcher and evaluation runner are being built; see the README).
//!
//! ```text
//! glove-games [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv] [--screenshot OUT.png [--frames N]]
//! ```

use glove_games::monitor::monitor_app;
use glove_games::screenshot::ScreenshotRequest;
use glove_games::source_args::SourceChoice;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let mut source = SourceChoice::Virtual;
    let mut screenshot: Option<std::path::PathBuf> = None;
    let mut frames = 120u32;
    while let Some(arg) = args.next() {
        let value = |args: &mut std::iter::Skip<std::env::Args>| {
            args.next().ok_or_else(|| format!("{arg} needs a value"))
        };
        let result = match arg.as_str() {
            "--source" => value(&mut args)
                .and_then(|v| SourceChoice::parse(&v))
                .map(|s| source = s),
            "--screenshot" => value(&mut args).map(|v| screenshot = Some(v.into())),
            "--frames" => value(&mut args).and_then(|v| {
                v.parse()
                    .map(|n| frames = n)
                    .map_err(|_| format!("--frames {v:?} is not a number"))
            }),
            "-h" | "--help" => {
                println!(
                    "glove-games [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv] [--screenshot OUT.png [--frames N]]"
                );
                return ExitCode::SUCCESS;
            }
            other => Err(format!("unknown argument {other:?}; see --help")),
        };
        if let Err(e) = result {
            eprintln!("glove-games: {e}");
            return ExitCode::from(2);
        }
    }
    let request = screenshot.map(|path| ScreenshotRequest {
        path,
        after_frames: frames,
        exit_after: Some(5),
    });
    monitor_app(&source, request).run();
    ExitCode::SUCCESS
}
