//! `glove emulate`: a LucidGloves glove on a pseudo-terminal, for trying the serial source without hardware.

use super::CliResult;
use clap::Args;
use glove_data::options::{MAX_SECONDS, within};
use glove_device::opengloves::{AnalogRange, Encoding};
use glove_device::serial::emulator::{EmulatorConfig, FirmwareEmulator};
use glove_device::synthetic::{Script, SyntheticGlove, SyntheticSettings};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Wrist yaw that the emulated joystick's full deflection stands for, degrees.
const FULL_DEFLECTION_DEG: f64 = 45.0;

/// Options of `glove emulate`.
#[derive(Args)]
pub struct EmulateArgs {
    /// Where the port appears (a symbolic link to the pseudo-terminal; must not exist).
    #[arg(long, default_value = "/tmp/ttyGLOVE")]
    link: PathBuf,
    /// An ESP32 board (full scale 4095) instead of an AVR one (1023).
    #[arg(long)]
    esp32: bool,
    /// The legacy encoding (13 values joined by '&') instead of the alpha one.
    #[arg(long)]
    legacy: bool,
    /// Finger-walking cycles per second.
    #[arg(long, default_value_t = 1.5, value_parser = within(0.0, 20.0, "Hz"))]
    cadence: f64,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = within(0.001, MAX_SECONDS, "s"))]
    seconds: Option<f64>,
}

pub fn run(args: &EmulateArgs) -> CliResult {
    let mut glove = SyntheticGlove::new(SyntheticSettings {
        // The joystick sweeps: half a turn left, straight, half a turn right, straight, every 16 s.
        yaw: Script::parse("0:0,4:22,6:22,8:0,12:-22,14:-22,16:0").map_err(|e| e.to_string())?,
        ..SyntheticSettings::walking_at(args.cadence)
    });
    let config = EmulatorConfig {
        full_scale: if args.esp32 {
            AnalogRange::ESP32
        } else {
            AnalogRange::AVR
        },
        encoding: if args.legacy {
            Encoding::Legacy
        } else {
            Encoding::Alpha
        },
        ..EmulatorConfig::default()
    };
    let emulator = FirmwareEmulator::spawn(
        &args.link,
        config,
        Box::new(move |t| {
            let mut s = glove.advance((t - glove.time()).max(0.0));
            let yaw = s
                .wrist
                .and_then(|w| w.orientation)
                .map_or(0.0, |o| f64::from(o.yaw));
            // Positive yaw turns left; the joystick's x is positive to the right.
            s.joystick = Some([(-yaw / FULL_DEFLECTION_DEG).clamp(-1.0, 1.0) as f32, 0.0]);
            s.wrist = None;
            s
        }),
    )
    .map_err(|e| format!("{}: {e}", args.link.display()))?;
    let target = std::fs::read_link(emulator.link()).unwrap_or_default();
    eprintln!(
        "a LucidGloves emulator ({} board, {} encoding) is at {} (-> {}); try:\n  glove monitor --source serial:{}\n  \
         glove-games play --source serial:{}\nCtrl-C stops it.",
        if args.esp32 { "ESP32" } else { "AVR" },
        if args.legacy { "legacy" } else { "alpha" },
        emulator.link().display(),
        target.display(),
        emulator.link().display(),
        emulator.link().display(),
    );
    let start = Instant::now();
    let mut seen_feedback = 0;
    while args
        .seconds
        .is_none_or(|s| start.elapsed().as_secs_f64() < s)
    {
        std::thread::sleep(Duration::from_millis(50));
        let feedback = emulator.force_feedback();
        for f in &feedback[seen_feedback..] {
            eprintln!("force feedback: {f:?}");
        }
        seen_feedback = feedback.len();
    }
    eprintln!("{} lines sent", emulator.lines_sent());
    Ok(())
}
