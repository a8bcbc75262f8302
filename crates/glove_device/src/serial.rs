//! A glove on a serial port (LucidGloves and other OpenGloves firmware, over USB serial or Bluetooth serial):
//! a background thread opens the port, decodes its lines ([`crate::opengloves`]) and hands out
//! [`DeviceEvent`]s, like the P5 service. The glove is slot 0 of its source; it is reported connected at its
//! first good line, disconnected when the port fails or goes silent, and the thread reopens the port until it
//! is back (a hot-plugged glove keeps its slot, and so its entity in a game).
//!
//! Through the `serialport` crate without its `libudev` feature: no system packages are needed to build.

use crate::opengloves::{AnalogRange, Assembled, Decoder, LineAssembler, encode_force_feedback};
use crate::sample::FINGER_COUNT;
use crate::transport::{
    ConnectedGlove, DeviceEvent, GloveSlot, TransportError, sleep_unless_stopped,
};
use crossbeam_channel::{Receiver, Sender, bounded, unbounded};
use std::io::{ErrorKind, Read, Write};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The LucidGloves firmware's baud rate.
pub const DEFAULT_BAUD: u32 = crate::source::DEFAULT_SERIAL_BAUD;
/// The events held for a reader that does not drain them; samples past this are dropped and counted.
pub const MAX_QUEUED: usize = 4096;

/// Where and how to read a serial glove.
#[derive(Clone, Debug, PartialEq)]
pub struct SerialConfig {
    /// The port (`/dev/ttyUSB0`, `/dev/ttyACM0`, `/dev/rfcomm0`, `COM3`).
    pub path: PathBuf,
    /// Baud rate.
    pub baud: u32,
    /// The board's full scale, detected or fixed.
    pub range: AnalogRange,
    /// How long a read waits (how quickly the thread notices a stop or a force-feedback line).
    pub read_timeout: Duration,
    /// A glove that sends no good line for this long is reported disconnected (a Bluetooth port stays open
    /// when the glove is switched off).
    pub stale_after: Duration,
    /// First wait before reopening a port that failed; doubles on each failure.
    pub backoff_initial: Duration,
    /// Longest wait between reopen attempts.
    pub backoff_max: Duration,
    /// The glove's slot in its events (0 unless several serial gloves share one consumer).
    pub slot: GloveSlot,
}

impl SerialConfig {
    /// The port at the firmware's baud rate, the range detected.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        SerialConfig {
            path: path.into(),
            baud: DEFAULT_BAUD,
            range: AnalogRange::Detect,
            read_timeout: Duration::from_millis(20),
            stale_after: Duration::from_secs(2),
            backoff_initial: Duration::from_millis(250),
            backoff_max: Duration::from_secs(2),
            slot: 0,
        }
    }

    /// With this slot in its events.
    #[must_use]
    pub fn with_slot(mut self, slot: GloveSlot) -> Self {
        self.slot = slot;
        self
    }

    /// At this baud rate.
    #[must_use]
    pub fn with_baud(mut self, baud: u32) -> Self {
        self.baud = baud;
        self
    }

    /// With this board range.
    #[must_use]
    pub fn with_range(mut self, range: AnalogRange) -> Self {
        self.range = range;
        self
    }

    /// The glove a `serial:PATH[:BAUD[:MAX]]` spec names (`None` for any other spec).
    pub fn from_spec(spec: &crate::GloveSourceSpec) -> Option<Self> {
        match spec {
            crate::GloveSourceSpec::Serial {
                path,
                baud,
                full_scale,
            } => Some(
                SerialConfig::new(path)
                    .with_baud(*baud)
                    .with_range(full_scale.map_or(AnalogRange::Detect, AnalogRange::Fixed)),
            ),
            _ => None,
        }
    }

    /// Timings that react within milliseconds, for tests on pseudo-terminals.
    #[must_use]
    pub fn responsive(mut self) -> Self {
        self.read_timeout = Duration::from_millis(5);
        self.stale_after = Duration::from_millis(500);
        self.backoff_initial = Duration::from_millis(5);
        self.backoff_max = Duration::from_millis(40);
        self
    }

    /// The bytes per second the link carries (10 bits a byte: start, 8 data, stop).
    fn bytes_per_second(&self) -> f64 {
        f64::from(self.baud.max(1)) / 10.0
    }
}

/// What a [`SerialService`] has counted.
#[derive(Debug, Default)]
struct Counters {
    dropped: AtomicU64,
    samples: AtomicU64,
    opens: AtomicU64,
}

/// Reads one serial glove on a background thread; events arrive on [`SerialService::events`].
///
/// Dropping the service stops its thread.
pub struct SerialService {
    events: Receiver<DeviceEvent>,
    feedback: Sender<[f32; FINGER_COUNT]>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    path: PathBuf,
}

impl SerialService {
    /// Start reading. Never fails: a port that is not there (yet) is reported as
    /// [`DeviceEvent::OpenFailed`] once per distinct error, and tried again with a growing back-off.
    pub fn spawn(config: SerialConfig) -> SerialService {
        let (tx, rx) = unbounded();
        let (feedback, feedback_rx) = bounded(16);
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let path = config.path.clone();
        let link = Link {
            config,
            tx,
            feedback: feedback_rx,
            stop: stop.clone(),
            counters: counters.clone(),
            epoch: Instant::now(),
        };
        let thread = std::thread::Builder::new()
            .name("glove-serial".into())
            .spawn(move || link.run())
            .ok();
        SerialService {
            events: rx,
            feedback,
            counters,
            stop,
            thread,
            path,
        }
    }

    /// The event channel. Drain it without blocking with `try_iter()`.
    pub fn events(&self) -> &Receiver<DeviceEvent> {
        &self.events
    }

    /// The port read.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Send force feedback, thumb first, each 0 (free) ..= 1 (held); values out of range are clamped, `NaN` is
    /// free. Sent as the next line to the glove; while the glove is away it is dropped (the newest matters).
    pub fn force_feedback(&self, forces: [f32; FINGER_COUNT]) {
        let _ = self.feedback.try_send(forces);
    }

    /// A handle that sends force feedback from anywhere (see [`Self::force_feedback`]).
    pub fn feedback_sender(&self) -> Sender<[f32; FINGER_COUNT]> {
        self.feedback.clone()
    }

    /// Lines dropped: malformed, too long, or past [`MAX_QUEUED`] undrained events.
    pub fn dropped(&self) -> u64 {
        self.counters.dropped.load(Ordering::Relaxed)
    }

    /// Samples handed out.
    pub fn samples(&self) -> u64 {
        self.counters.samples.load(Ordering::Relaxed)
    }

    /// Times the port was opened.
    pub fn opens(&self) -> u64 {
        self.counters.opens.load(Ordering::Relaxed)
    }

    /// Stop the thread and wait for it.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SerialService {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The reading thread's context.
struct Link {
    config: SerialConfig,
    tx: Sender<DeviceEvent>,
    feedback: Receiver<[f32; FINGER_COUNT]>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    epoch: Instant,
}

impl Link {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn run(self) {
        let mut decoder = Decoder::new(self.config.range);
        let mut backoff = self.config.backoff_initial;
        let mut reported: Option<String> = None;
        let name = self.config.path.to_string_lossy().into_owned();
        while !self.stopped() {
            let opened = serialport::new(name.as_str(), self.config.baud)
                .timeout(self.config.read_timeout)
                .open();
            match opened {
                Ok(port) => {
                    self.counters.opens.fetch_add(1, Ordering::Relaxed);
                    reported = None;
                    backoff = self.config.backoff_initial;
                    decoder.reset();
                    self.read(port, &mut decoder);
                }
                Err(e) => {
                    let error = open_error(&name, &e);
                    let text = error.to_string();
                    if reported.as_deref() != Some(text.as_str()) {
                        reported = Some(text);
                        let _ = self.tx.send(DeviceEvent::OpenFailed {
                            path: name.clone(),
                            error,
                        });
                    }
                    sleep_unless_stopped(backoff, &self.stop);
                    backoff = (backoff * 2).min(self.config.backoff_max);
                }
            }
        }
    }

    /// Read an open port until it fails or the service stops.
    fn read(&self, mut port: Box<dyn serialport::SerialPort>, decoder: &mut Decoder) {
        let mut assembler = LineAssembler::new();
        let mut buf = [0u8; 4096];
        let mut live = false;
        let mut last_good = Instant::now();
        let mut last_stamp = f64::NEG_INFINITY;
        let byte_time = 1.0 / self.config.bytes_per_second();
        while !self.stopped() {
            if let Some(forces) = self.feedback.try_iter().last()
                && live
                && let Err(e) = port.write_all(encode_force_feedback(forces).as_bytes())
            {
                self.lost(live, &format!("writing force feedback failed: {e}"));
                return;
            }
            match port.read(&mut buf) {
                Ok(0) => {}
                Ok(n) => {
                    let now = self.epoch.elapsed().as_secs_f64();
                    // Each line ended when its last byte arrived: the bytes after it took this long on the link.
                    let mut after = n;
                    assembler.push(&buf[..n], |piece| {
                        let line = match piece {
                            Assembled::Line(line) => line,
                            Assembled::TooLong => {
                                self.bad("a line over 512 bytes was dropped".into());
                                return;
                            }
                        };
                        after = after.saturating_sub(line.len() + 1);
                        if line.iter().all(u8::is_ascii_whitespace) {
                            return;
                        }
                        let stamp = (now - after as f64 * byte_time).max(last_stamp + 1e-6);
                        match decoder.decode(line, stamp) {
                            Ok(sample) => {
                                last_stamp = stamp;
                                last_good = Instant::now();
                                if !live {
                                    live = true;
                                    self.connected(decoder);
                                }
                                self.sample(sample);
                            }
                            Err(e) => self.bad(e.to_string()),
                        }
                    });
                }
                Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    self.lost(live, &format!("the port failed: {e}"));
                    return;
                }
            }
            if live && last_good.elapsed() > self.config.stale_after {
                live = false;
                decoder.reset();
                assembler.clear();
                self.lost(
                    true,
                    &format!("no data for {:.1} s", self.config.stale_after.as_secs_f64()),
                );
            }
        }
    }

    fn connected(&self, decoder: &Decoder) {
        let _ = self.tx.send(DeviceEvent::Connected {
            slot: self.config.slot,
            info: Box::new(ConnectedGlove {
                path: format!(
                    "serial:{} ({:?} encoding, full scale {})",
                    self.config.path.display(),
                    decoder
                        .encoding()
                        .unwrap_or(crate::opengloves::Encoding::Alpha),
                    decoder.full_scale()
                ),
                geometry: Default::default(),
                head: Default::default(),
                defaults_used: vec![],
            }),
        });
    }

    fn sample(&self, sample: crate::GloveSample) {
        if self.tx.len() >= MAX_QUEUED {
            self.counters.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.counters.samples.fetch_add(1, Ordering::Relaxed);
        let _ = self.tx.send(DeviceEvent::Sample {
            slot: self.config.slot,
            sample,
        });
    }

    fn bad(&self, error: String) {
        self.counters.dropped.fetch_add(1, Ordering::Relaxed);
        if self.tx.len() < MAX_QUEUED {
            let _ = self.tx.send(DeviceEvent::BadReport {
                slot: self.config.slot,
                error,
            });
        }
    }

    fn lost(&self, live: bool, reason: &str) {
        if live {
            let _ = self.tx.send(DeviceEvent::Disconnected {
                slot: self.config.slot,
                reason: format!("{}: {reason}", self.config.path.display()),
            });
        }
    }
}

fn open_error(path: &str, e: &serialport::Error) -> TransportError {
    match e.kind() {
        serialport::ErrorKind::Io(ErrorKind::PermissionDenied) => {
            TransportError::SerialPermission {
                path: path.to_owned(),
                message: e.to_string(),
            }
        }
        _ => TransportError::Open {
            path: path.to_owned(),
            message: e.to_string(),
        },
    }
}

#[cfg(unix)]
pub mod emulator;

#[cfg(all(test, unix))]
mod tests;
