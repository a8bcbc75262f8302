//! `glove`: diagnose a sensing glove, record and replay it, decode reports, synthesize recordings.
//!
//! Errors go to stderr with a nonzero exit status.

use clap::{Parser, Subcommand, ValueEnum};
use glove_data::options::{MAX_SECONDS, within};
use glove_data::recording::MAX_ANGLE_DEG;
use glove_device::network::{NetworkConfig, NetworkSource};
use glove_device::p5::{self, Firmware, GloveGeometry, HeadCorrections, P5Tracker};
use glove_device::recording::{Recording, RecordingWriter, Replayer};
use glove_device::synthetic::{Script, SyntheticGlove, SyntheticMotion, SyntheticSettings};
use glove_device::transport::{DeviceEvent, ServiceConfig};
use glove_device::{FINGER_COUNT, Finger, GloveSample, GloveSourceSpec};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Parser)]
#[command(
    name = "glove",
    version,
    about = "Diagnose, record, replay and synthesize sensing-glove input"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List P5 gloves, and say how to fix permissions when one cannot be opened.
    List {
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Live terminal view of bends, wrist pose, buttons and report rate.
    Monitor {
        /// Where samples come from: p5, serial:PATH[:BAUD[:MAX]], synth[:HZ], udp[:PORT] or replay:FILE.csv
        /// (the games' vocabulary; their virtual glove and bot need a game window).
        #[arg(long, default_value = "p5", value_parser = GloveSourceSpec::parse)]
        source: GloveSourceSpec,
        /// UDP port for `--source udp` (the same as `--source udp:PORT`).
        #[arg(long)]
        port: Option<u16>,
        /// Stop after this many seconds (default: run until interrupted).
        #[arg(long, value_parser = within(0.001, MAX_SECONDS, "s"))]
        seconds: Option<f64>,
    },
    /// Record a live glove to a CSV recording (every row is flushed as it is written).
    Record {
        /// The recording to write.
        #[arg(long)]
        out: PathBuf,
        /// Stop after this many seconds (default: run until interrupted).
        #[arg(long, value_parser = within(0.001, MAX_SECONDS, "s"))]
        seconds: Option<f64>,
        /// Where samples come from: p5, serial:PATH[:BAUD[:MAX]], synth[:HZ], udp[:PORT] or replay:FILE.csv
        /// (the games' vocabulary; their virtual glove and bot need a game window).
        #[arg(long, default_value = "p5", value_parser = GloveSourceSpec::parse)]
        source: GloveSourceSpec,
        /// UDP port for `--source udp` (the same as `--source udp:PORT`).
        #[arg(long)]
        port: Option<u16>,
        /// Replace an existing recording (once the new take holds at least one sample; until then, and if
        /// none arrives, the old one is kept).
        #[arg(long)]
        force: bool,
    },
    /// Print a recording's samples as CSV rows, at real time.
    Replay {
        /// The recording.
        file: PathBuf,
        /// As fast as possible instead of real time.
        #[arg(long)]
        fast: bool,
        /// Loop forever (with `--seconds` to stop).
        #[arg(long = "loop")]
        looping: bool,
        /// Stop after this many seconds of replay time.
        #[arg(long, value_parser = within(0.001, MAX_SECONDS, "s"))]
        seconds: Option<f64>,
    },
    /// Decode one report given in hex (input report 1, or feature report 6, 9 or 12) and print it as JSON.
    Decode {
        /// The report's bytes in hex, including the report id (spaces allowed).
        hex: Vec<String>,
    },
    /// Write a synthetic finger-walking or hop recording.
    Synth(SynthArgs),
    /// Emulate a LucidGloves glove on a pseudo-terminal (finger walking, the joystick swept left and right), to
    /// try `--source serial:PATH` without hardware.
    #[cfg(all(feature = "serial", unix))]
    Emulate(emulate::EmulateArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum Motion {
    /// Index and middle fingers alternate.
    Walk,
    /// The wrist bounces.
    Hop,
}

type CliResult = Result<(), String>;

#[cfg(all(feature = "serial", unix))]
#[path = "glove/emulate.rs"]
mod emulate;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List { json } => list(json),
        Command::Monitor {
            source,
            port,
            seconds,
        } => monitor(source, port, seconds),
        Command::Record {
            out,
            seconds,
            source,
            port,
            force,
        } => record(&out, seconds, source, port, force),
        Command::Replay {
            file,
            fast,
            looping,
            seconds,
        } => replay(&file, fast, looping, seconds),
        Command::Decode { hex } => decode(&hex.join(" ")),
        Command::Synth(args) => synth(args),
        #[cfg(all(feature = "serial", unix))]
        Command::Emulate(args) => emulate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("glove: {message}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(feature = "hid")]
fn list(json: bool) -> CliResult {
    use glove_device::transport::HidBackend;
    let mut backend = glove_device::hid::HidApiBackend::new().map_err(|e| hint_of(&e))?;
    let devices = backend.enumerate().map_err(|e| hint_of(&e))?;
    let mut rows = Vec::new();
    for d in devices
        .iter()
        .filter(|d| d.vendor_id == p5::VENDOR_ID && d.product_id == p5::PRODUCT_ID)
    {
        let glove = d.is_p5_glove();
        let status = if glove {
            match backend.open(d) {
                Ok(_) => "ok".to_owned(),
                Err(e) => hint_of(&e),
            }
        } else {
            "not the glove interface (mouse), ignored".to_owned()
        };
        rows.push(serde_json::json!({
            "path": d.path, "interface": d.interface_number, "usage_page": d.usage_page,
            "glove_interface": glove, "status": status,
        }));
    }
    if json {
        println!("{}", serde_json::Value::Array(rows));
        return Ok(());
    }
    if rows.is_empty() {
        println!(
            "no P5 glove found. If one is plugged in: on Linux the kernel ignores the P5 unless booted with \
             usbhid.quirks=0x0d7f:0x0100:0x40000000 (see docs/p5-linux.md); elsewhere, replug it."
        );
    }
    for r in rows {
        println!(
            "{}  interface {}  {}",
            r["path"].as_str().unwrap_or(""),
            r["interface"],
            r["status"].as_str().unwrap_or("")
        );
    }
    Ok(())
}

#[cfg(not(feature = "hid"))]
fn list(_json: bool) -> CliResult {
    Err("this build has no HID support; rebuild with the `hid` feature".into())
}

fn hint_of(e: &glove_device::TransportError) -> String {
    match e.hint() {
        Some(h) => format!("{e}: {h}"),
        None => e.to_string(),
    }
}

/// A live source for `monitor` and `record`.
enum Live {
    #[cfg(feature = "hid")]
    P5(glove_device::P5Service),
    Udp(NetworkSource),
    #[cfg(feature = "serial")]
    Serial(glove_device::serial::SerialService),
    Synth(SyntheticGlove, Instant),
    Replay(Replayer, Instant, bool),
}

impl Live {
    fn open(spec: &GloveSourceSpec, port: Option<u16>) -> Result<Live, String> {
        let spec = match (spec, port) {
            (GloveSourceSpec::Udp(_), Some(p)) => GloveSourceSpec::Udp(p),
            (_, Some(_)) => return Err("--port is for --source udp (or write udp:PORT)".into()),
            (s, None) => s.clone(),
        };
        match spec {
            #[cfg(feature = "hid")]
            GloveSourceSpec::P5 => Ok(Live::P5(glove_device::spawn_p5_service(
                ServiceConfig::default(),
            ))),
            #[cfg(not(feature = "hid"))]
            GloveSourceSpec::P5 => {
                Err("this build has no HID support; use --source udp or synth".into())
            }
            GloveSourceSpec::Udp(port) => {
                let config = NetworkConfig::loopback(port);
                NetworkSource::bind(config)
                    .map(Live::Udp)
                    .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))
            }
            #[cfg(feature = "serial")]
            GloveSourceSpec::Serial { .. } => {
                let config = glove_device::serial::SerialConfig::from_spec(&spec)
                    .ok_or("not a serial source")?;
                Ok(Live::Serial(glove_device::serial::SerialService::spawn(
                    config,
                )))
            }
            #[cfg(not(feature = "serial"))]
            GloveSourceSpec::Serial { .. } => {
                Err("this build has no serial support (feature `serial`)".into())
            }
            GloveSourceSpec::Synth(hz) => Ok(Live::Synth(
                SyntheticGlove::new(SyntheticSettings::walking_at(hz)),
                Instant::now(),
            )),
            GloveSourceSpec::Replay(path) => {
                let rec = Recording::load(&path).map_err(|e| e.to_string())?;
                Ok(Live::Replay(
                    Replayer::new(rec, false),
                    Instant::now(),
                    false,
                ))
            }
            GloveSourceSpec::Virtual | GloveSourceSpec::Bot => Err(format!(
                "--source {spec} needs a game window: glove-games monitor --source {spec}"
            )),
        }
    }

    /// Wait up to `timeout` for events.
    fn poll(&mut self, timeout: Duration) -> Vec<DeviceEvent> {
        let rx = match self {
            #[cfg(feature = "hid")]
            Live::P5(s) => s.events(),
            Live::Udp(s) => s.events(),
            #[cfg(feature = "serial")]
            Live::Serial(s) => s.events(),
            Live::Synth(g, start) => {
                std::thread::sleep(timeout);
                let now = start.elapsed().as_secs_f64();
                let mut out = Vec::new();
                while g.time() + 1.0 / g.settings().rate_hz <= now {
                    out.push(DeviceEvent::Sample {
                        slot: 0,
                        sample: g.next_sample(),
                    });
                }
                return out;
            }
            Live::Replay(r, start, ended) => {
                std::thread::sleep(timeout);
                let now = start.elapsed().as_secs_f64();
                let mut out: Vec<DeviceEvent> = std::iter::from_fn(|| r.next_due(now))
                    .map(|sample| DeviceEvent::Sample { slot: 0, sample })
                    .collect();
                if r.finished() && !*ended {
                    *ended = true;
                    out.push(DeviceEvent::Disconnected {
                        slot: 0,
                        reason: "end of recording".into(),
                    });
                }
                return out;
            }
        };
        let mut out: Vec<DeviceEvent> = rx.recv_timeout(timeout).into_iter().collect();
        out.extend(rx.try_iter());
        out
    }
}

fn bar(v: f32) -> String {
    let n = (v.clamp(0.0, 1.0) * 10.0).round() as usize;
    format!("{}{}", "#".repeat(n), ".".repeat(10 - n))
}

fn monitor(kind: GloveSourceSpec, port: Option<u16>, seconds: Option<f64>) -> CliResult {
    let mut live = Live::open(&kind, port)?;
    let start = Instant::now();
    let mut last: Option<GloveSample> = None;
    let mut count_window: Vec<f64> = Vec::new();
    let mut bad = 0u64;
    let mut status = match kind {
        GloveSourceSpec::Synth(_) => "synthetic glove".to_owned(),
        GloveSourceSpec::Replay(_) => "recording".to_owned(),
        _ => "waiting for a glove...".to_owned(),
    };
    let mut out = std::io::stdout();
    while seconds.is_none_or(|s| start.elapsed().as_secs_f64() < s) {
        for e in live.poll(Duration::from_millis(50)) {
            match e {
                DeviceEvent::Sample { sample, .. } => {
                    count_window.push(start.elapsed().as_secs_f64());
                    last = Some(sample);
                }
                DeviceEvent::Connected { slot, info } => {
                    status = format!("glove {slot} connected ({})", info.path)
                }
                DeviceEvent::Disconnected { slot, reason } => {
                    status = format!("glove {slot} disconnected: {reason}")
                }
                DeviceEvent::BadReport { .. } => bad += 1,
                DeviceEvent::OpenFailed { error, .. } | DeviceEvent::BackendFailed { error } => {
                    status = hint_of(&error)
                }
            }
        }
        let now = start.elapsed().as_secs_f64();
        count_window.retain(|t| now - t <= 1.0);
        let mut line = format!("{status} | {} reports/s | {bad} bad", count_window.len());
        if let Some(s) = &last {
            for f in Finger::ALL {
                line.push_str(&format!(
                    " | {} {:2} {}",
                    &f.name()[..1],
                    s.raw_bends[f.index()],
                    bar(s.bend(f))
                ));
            }
            match s.wrist {
                Some(w) => {
                    line.push_str(&format!(
                        " | xyz {:+.3} {:+.3} {:+.3}",
                        w.position[0], w.position[1], w.position[2]
                    ));
                    if let Some(o) = w.orientation {
                        line.push_str(&format!(
                            " ypr {:+.0} {:+.0} {:+.0}",
                            o.yaw, o.pitch, o.roll
                        ));
                    }
                }
                None => line.push_str(" | wrist not tracked"),
            }
            if let Some([x, y]) = s.joystick {
                line.push_str(&format!(" | joystick {x:+.2} {y:+.2}"));
            }
            line.push_str(&format!(" | buttons {:08b}", s.buttons.0));
        }
        let _ = write!(out, "\r\x1b[K{line}");
        let _ = out.flush();
    }
    println!();
    Ok(())
}

/// Record a live glove. The take is written row by row (flushed, so a crash or Ctrl-C keeps what arrived) to a
/// new file beside the target (named when the recording starts), and becomes the target only when the recording
/// ends well with samples: an existing take (with `--force`) is never emptied nor replaced by a part. One glove
/// is recorded (the first that sends); every sample passes the project's one validation
/// (`glove_data::validity`), so the take reads back: bad values are dropped and counted, and a sender's clock
/// that jumps (back, ahead by more than a minute, or out of range) is re-based to continue the take.
fn record(
    path: &PathBuf,
    seconds: Option<f64>,
    kind: GloveSourceSpec,
    port: Option<u16>,
    force: bool,
) -> CliResult {
    let exists = std::fs::symlink_metadata(path).is_ok();
    if exists && !force {
        return Err(format!(
            "{} exists; give another --out, or --force to replace it once the new take has samples",
            path.display()
        ));
    }
    // Never write over what is read: the replayed take, or the serial port itself.
    if let GloveSourceSpec::Replay(input) | GloveSourceSpec::Serial { path: input, .. } = &kind {
        glove_device::files::refuse_inputs(path, &[input])?;
    }
    let target = glove_device::files::resolve_target(path).map_err(|e| e.to_string())?;
    glove_device::files::check_replaceable(&target).map_err(|e| e.to_string())?;
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let writing = target.with_file_name(format!("{name}.recording-{}", std::process::id()));
    let mut live = Live::open(&kind, port)?;
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&writing)
        .map_err(|e| format!("{}: {e}", writing.display()))?;
    let mut take = Take::new(
        RecordingWriter::new(std::io::BufWriter::new(file))
            .map_err(|e| format!("{}: {e}", writing.display()))?,
    );
    let start = Instant::now();
    eprintln!(
        "recording to {} (Ctrl-C to stop; every row is saved as it comes; it becomes {} when the recording ends)",
        writing.display(),
        path.display()
    );
    let result = (|| -> CliResult {
        while seconds.is_none_or(|s| start.elapsed().as_secs_f64() < s) {
            for e in live.poll(Duration::from_millis(20)) {
                match e {
                    DeviceEvent::Sample { slot, sample } => take
                        .add(slot, sample)
                        .map_err(|e| format!("{}: {e}", writing.display()))?,
                    DeviceEvent::Connected { slot, info } => {
                        eprintln!("glove {slot} connected ({})", info.path)
                    }
                    DeviceEvent::Disconnected { slot, reason } => {
                        eprintln!("glove {slot} disconnected: {reason}")
                    }
                    DeviceEvent::OpenFailed { error, .. }
                    | DeviceEvent::BackendFailed { error } => {
                        eprintln!("{}", hint_of(&error))
                    }
                    DeviceEvent::BadReport { .. } => {}
                }
            }
        }
        Ok(())
    })();
    let rows = take.rows;
    let notes = take.notes();
    let synced = take.finish();
    let unchanged = if exists {
        format!("; {} is unchanged", path.display())
    } else {
        String::new()
    };
    if rows == 0 {
        let _ = std::fs::remove_file(&writing);
        return Err(match result {
            Err(e) => format!("{e}; nothing was recorded{unchanged}"),
            Ok(()) => {
                format!("no samples arrived from the glove{notes}; nothing was written{unchanged}")
            }
        });
    }
    if let Err(e) = result.and(synced.map_err(|e| format!("{}: {e}", writing.display()))) {
        return Err(format!(
            "the recording stopped after {rows} samples: {e}{unchanged}; the rows written before it are in {} \
             (its last row may be cut)",
            writing.display()
        ));
    }
    glove_device::files::commit(&writing, &target).map_err(|e| {
        format!(
            "{}: {e}; the new take is in {}",
            target.display(),
            writing.display()
        )
    })?;
    eprintln!("recorded {rows} samples to {}{notes}", path.display());
    Ok(())
}

/// The take being recorded: one glove's samples, validated and on the take's own clock.
struct Take {
    writer: RecordingWriter<std::io::BufWriter<std::fs::File>>,
    glove: Option<u32>,
    /// The sender's time of the take's time 0 (moved when the sender's clock jumps).
    base: Option<f64>,
    clock: glove_data::SampleClock,
    step: f64,
    rows: u64,
    dropped: u64,
    others: u64,
    jumps: u64,
    first_problem: Option<String>,
}

impl Take {
    fn new(writer: RecordingWriter<std::io::BufWriter<std::fs::File>>) -> Self {
        Take {
            writer,
            glove: None,
            base: None,
            clock: glove_data::SampleClock::new(),
            step: 1.0 / 60.0,
            rows: 0,
            dropped: 0,
            others: 0,
            jumps: 0,
            first_problem: None,
        }
    }

    /// Add a sample of glove `slot`; only I/O errors stop the take.
    fn add(&mut self, slot: u32, mut sample: GloveSample) -> std::io::Result<()> {
        if *self.glove.get_or_insert(slot) != slot {
            self.others += 1;
            return Ok(());
        }
        let sent = sample.time;
        if let Err(e) = sample.check() {
            self.drop_sample(e.to_string());
            return Ok(());
        }
        sample.time = sent - *self.base.get_or_insert(sent);
        let previous = self.clock.last();
        if self.clock.admit_time(sample.time).is_err() {
            // The values passed: the sender's clock jumped. Continue the take one step after its last row.
            let last = self.clock.last().unwrap_or(0.0);
            sample.time = last + self.step;
            self.base = Some(sent - sample.time);
            self.jumps += 1;
            if let Err(e) = self.clock.admit_time(sample.time) {
                self.drop_sample(e.to_string());
                return Ok(());
            }
        } else if let Some(previous) = previous {
            // A glove sends tens of samples a second: a re-based row follows at most 0.1 s after the last.
            self.step = (sample.time - previous).clamp(1e-4, 0.1);
        }
        self.writer.write(&sample)?;
        self.writer.flush()?;
        self.rows += 1;
        Ok(())
    }

    fn drop_sample(&mut self, problem: String) {
        self.dropped += 1;
        self.first_problem.get_or_insert(problem);
    }

    /// What was left out, for the closing line.
    fn notes(&self) -> String {
        let mut notes = String::new();
        if self.dropped > 0 {
            notes.push_str(&format!(
                "; {} samples dropped (the first: {})",
                self.dropped,
                self.first_problem.as_deref().unwrap_or("")
            ));
        }
        if self.jumps > 0 {
            notes.push_str(&format!(
                "; the sender's clock jumped {} times, and the take went on from its last row each time",
                self.jumps
            ));
        }
        if self.others > 0 {
            notes.push_str(&format!(
                "; {} samples of other gloves left out (a take holds one glove)",
                self.others
            ));
        }
        notes
    }

    /// Flush and sync the file.
    fn finish(self) -> std::io::Result<()> {
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| e.into_error())?;
        file.sync_all()
    }
}

fn replay(path: &PathBuf, fast: bool, looping: bool, seconds: Option<f64>) -> CliResult {
    if fast && looping && seconds.is_none() {
        return Err(
            "--fast --loop would write without end; give --seconds (of replay time) to stop".into(),
        );
    }
    let rec = Recording::load(path).map_err(|e| e.to_string())?;
    let mut replayer = Replayer::new(rec, looping);
    let stdout = std::io::stdout();
    let mut w = RecordingWriter::new(stdout.lock()).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let limit = seconds.unwrap_or(f64::INFINITY);
    loop {
        let elapsed = if fast {
            f64::INFINITY
        } else {
            start.elapsed().as_secs_f64()
        };
        let mut any = false;
        while let Some(s) = replayer.next_due(elapsed.min(limit)) {
            any = true;
            if w.write(&s).and_then(|()| w.flush()).is_err() {
                return Ok(()); // stdout closed (e.g. piped into head)
            }
        }
        if replayer.finished() || start.elapsed().as_secs_f64() >= limit || (fast && !any) {
            return Ok(());
        }
        if !fast {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

fn decode(hex: &str) -> CliResult {
    let bytes = p5::parse_hex(hex).map_err(|e| e.to_string())?;
    let value = match bytes.first() {
        Some(&p5::INPUT_REPORT_ID) if bytes.len() == p5::INPUT_REPORT_LEN => {
            let report = p5::decode_input_report(&bytes).map_err(|e| e.to_string())?;
            let sample = P5Tracker::default().process(&report, 0.0);
            let fingers: serde_json::Map<String, serde_json::Value> = Finger::ALL
                .iter()
                .map(|f| (f.name().to_owned(), report.bends[f.index()].into()))
                .collect();
            serde_json::json!({
                "report": "input",
                "fingers": fingers,
                "buttons": report.buttons,
                "slots": report.slots,
                "leds_seen": report.leds_seen(),
                "wrist": sample.wrist,
            })
        }
        Some(0x0C) => {
            serde_json::json!({"report": "feature 12 (geometry)", "geometry": GloveGeometry::decode(&bytes).map_err(|e| e.to_string())?})
        }
        Some(0x06) => {
            let h = HeadCorrections::decode(&bytes).map_err(|e| e.to_string())?;
            serde_json::json!({"report": "feature 6 (head corrections)", "corrections_32nd_degree": h.raw, "separation_m": h.separation_m()})
        }
        Some(0x09) => {
            serde_json::json!({"report": "feature 9 (firmware)", "firmware": Firmware::decode(&bytes).map_err(|e| e.to_string())?})
        }
        _ => {
            // Let the input decoder explain what is wrong (length or id).
            p5::decode_input_report(&bytes).map_err(|e| e.to_string())?;
            return Err("unrecognised report".into());
        }
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&value).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// Arguments of `glove synth`.
#[derive(clap::Args)]
struct SynthArgs {
    /// Gait cycles per second.
    #[arg(long, default_value_t = 1.0, value_parser = within(0.0, 20.0, "Hz"))]
    cadence: f64,
    /// Length, seconds.
    #[arg(long, default_value_t = 20.0, value_parser = within(0.1, 86_400.0, "s"))]
    seconds: f64,
    /// Cadence keyframes TIME:HZ,... (overrides --cadence), e.g. "0:1,10:2.5".
    #[arg(long)]
    tempo_ramp: Option<String>,
    /// Finger walking or wrist hop.
    #[arg(long, value_enum, default_value = "walk")]
    motion: Motion,
    /// Peak-to-peak bend of the walking fingers, 0..1.
    #[arg(long, default_value_t = 0.6, value_parser = within(0.0, 1.0, ""))]
    amplitude: f64,
    /// Bend noise (standard deviation, 0..1 units).
    #[arg(long, default_value_t = 0.01, value_parser = within(0.0, 1.0, ""))]
    noise: f64,
    /// Wrist yaw keyframes TIME:DEGREES,...
    #[arg(long)]
    yaw: Option<String>,
    /// Sample rate, Hz (at least 2: a recording steps by less than a second).
    #[arg(long, default_value_t = 60.0, value_parser = within(2.0, 1000.0, "Hz"))]
    rate: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The recording to write.
    #[arg(long)]
    out: PathBuf,
}

fn synth(a: SynthArgs) -> CliResult {
    const MAX_SAMPLES: f64 = 10_000_000.0;
    if a.seconds * a.rate > MAX_SAMPLES {
        return Err(format!(
            "--seconds {} at --rate {} is {:.0} samples, more than {MAX_SAMPLES:.0}; make it shorter or slower",
            a.seconds,
            a.rate,
            a.seconds * a.rate
        ));
    }
    let cadence = match &a.tempo_ramp {
        Some(t) => {
            Script::parse_within(t, 0.0, 20.0, "Hz").map_err(|e| format!("--tempo-ramp: {e}"))?
        }
        None => Script::constant(a.cadence),
    };
    let yaw = match &a.yaw {
        Some(t) => Script::parse_within(t, -MAX_ANGLE_DEG, MAX_ANGLE_DEG, "degrees")
            .map_err(|e| format!("--yaw: {e}"))?,
        None => Script::constant(0.0),
    };
    let mut glove = SyntheticGlove::new(SyntheticSettings {
        motion: match a.motion {
            Motion::Walk => SyntheticMotion::FingerWalk,
            Motion::Hop => SyntheticMotion::Hop,
        },
        cadence,
        amplitude: a.amplitude,
        noise: a.noise,
        yaw,
        rate_hz: a.rate,
        seed: a.seed,
        ..Default::default()
    });
    let mut samples = vec![glove.sample()];
    samples.extend(glove.take_seconds(a.seconds));
    let rec = Recording { samples };
    rec.save(&a.out).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {} samples ({:.1} s, {} fingers) to {}",
        rec.samples.len(),
        rec.duration(),
        FINGER_COUNT,
        a.out.display()
    );
    Ok(())
}
