//! `glove-games`: the glove-puppetry demo application.
//!
//! Today it opens the glove monitor (the games, launcher and evaluation runner are being built; see the README).
//!
//! ```text
//! glove-games [--source p5|virtual|synth[:HZ]|udp[:PORT]|replay:FILE.csv] [--screenshot OUT.png [--frames N]]
//! glove-games --demo fox|robot|dog [--fox PATH/Fox.glb] [--source bot|...] [--record-cycles N] [--review]
//!             [--also FRAME:OUT.png]...
//! ```
//!
//! `--review` waits for Accept in the calibration panel instead of accepting a successful calibration.
//!
//! ```text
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
    let mut demo: Option<String> = None;
    let mut fox = std::path::PathBuf::from("../shared/data/mocap/Fox.glb");
    let mut fox_source = "bot".to_owned();
    let mut record_cycles = 8.0f32;
    let mut auto_accept = true;
    let mut also: Vec<(u32, std::path::PathBuf)> = Vec::new();
    while let Some(arg) = args.next() {
        let value = |args: &mut std::iter::Skip<std::env::Args>| {
            args.next().ok_or_else(|| format!("{arg} needs a value"))
        };
        let result = match arg.as_str() {
            "--source" => value(&mut args).and_then(|v| {
                fox_source.clone_from(&v);
                if v == "bot" {
                    Ok(())
                } else {
                    SourceChoice::parse(&v).map(|s| source = s)
                }
            }),
            "--demo" => value(&mut args).map(|v| demo = Some(v)),
            "--review" => {
                auto_accept = false;
                Ok(())
            }
            "--fox" => value(&mut args).map(|v| fox = v.into()),
            "--record-cycles" => value(&mut args).and_then(|v| {
                v.parse()
                    .map(|n| record_cycles = n)
                    .map_err(|_| format!("--record-cycles {v:?} is not a number"))
            }),
            "--also" => value(&mut args).and_then(|v| {
                let (f, p) = v
                    .split_once(':')
                    .ok_or_else(|| format!("--also {v:?}: use FRAME:OUT.png"))?;
                let f = f
                    .parse()
                    .map_err(|_| format!("--also {v:?}: {f:?} is not a frame number"))?;
                also.push((f, p.into()));
                Ok(())
            }),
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
        exit_after: Some(15),
        also,
    });
    match demo.as_deref() {
        None => {
            monitor_app(&source, request).run();
        }
        Some(kind @ ("fox" | "robot" | "dog")) => {
            let settings = puppetry::PuppetrySettings {
                auto_accept,
                record_cycles,
                countdown: 1.0,
                ..Default::default()
            };
            let app = if kind == "fox" {
                glove_games::puppet_demo::fox_app(&fox, &fox_source, settings)
            } else {
                glove_games::puppet_demo::robot_app(&fox_source, settings, kind == "dog")
            };
            match app {
                Ok(mut app) => {
                    if let Some(r) = request {
                        app.add_plugins(glove_games::screenshot::ScreenshotPlugin(r));
                    }
                    app.run();
                }
                Err(e) => {
                    eprintln!("glove-games: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        Some(other) => {
            eprintln!("glove-games: unknown demo {other:?}; the demos are: fox, robot, dog");
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
