//! A LucidGloves firmware emulator on a pseudo-terminal: a stand-in for the glove's USB serial port, for tests
//! and for trying the serial source without hardware (`glove emulate`).
//!
//! It sends one line per firmware loop at the pace a real link allows (a line of `n` bytes takes `10 n / baud`
//! seconds at 115200 baud), reads force-feedback lines back, and can be unplugged (the port vanishes: the
//! pseudo-terminal closes and its link is removed), plugged back in (a new pseudo-terminal behind the same
//! link, as a glove comes back on the same `/dev/ttyACM0`), and fed faults: half lines, noise, raw bytes.

use crate::opengloves::{
    Assembled, Encoding, LineAssembler, encode_alpha, encode_legacy, parse_force_feedback,
};
use crate::sample::{FINGER_COUNT, GloveSample};
use serialport::{ClearBuffer, SerialPort, TTYPort};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the emulated firmware behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmulatorConfig {
    /// The board's full scale (1023 AVR, 4095 ESP32).
    pub full_scale: u16,
    /// The line encoding.
    pub encoding: Encoding,
    /// The link's baud rate: lines are paced as the link would carry them.
    pub baud: u32,
    /// The firmware's loop period (LucidGloves: about 1 ms, plus the line's transmission).
    pub loop_period: Duration,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        EmulatorConfig {
            full_scale: crate::opengloves::AnalogRange::AVR,
            encoding: Encoding::Alpha,
            baud: super::DEFAULT_BAUD,
            loop_period: Duration::from_millis(1),
        }
    }
}

/// Something wrong to send, once, before the next sample.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The first half of the next line, then a pause, then (after the fault) whole lines again: the receiver
    /// sees one garbled line.
    HalfLine,
    /// Bytes sent as they are (noise on the line, a megabyte without a newline, a hostile flood).
    Raw(Vec<u8>),
    /// Nothing for a while, the port open (a Bluetooth glove switched off, or a stalled board).
    Silence(Duration),
}

/// What the emulator's thread shares with its handle.
struct Shared {
    stop: AtomicBool,
    plugged: AtomicBool,
    faults: Mutex<VecDeque<Fault>>,
    feedback: Mutex<Vec<[u16; FINGER_COUNT]>>,
    lines: AtomicU64,
    ports: AtomicU64,
}

/// A running emulator; dropping it stops it and removes its link.
pub struct FirmwareEmulator {
    link: PathBuf,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// The glove's state over time: the emulator asks it for a sample at each line (seconds since it started).
pub type SampleSource = Box<dyn FnMut(f64) -> GloveSample + Send>;

impl FirmwareEmulator {
    /// Start the emulated glove, plugged in, its port reachable at `link` (a symbolic link to the
    /// pseudo-terminal; an existing file there is refused, never replaced, except a link that points nowhere,
    /// as a killed emulator leaves).
    ///
    /// # Errors
    /// When `link` exists or the pseudo-terminal cannot be made.
    pub fn spawn(
        link: impl Into<PathBuf>,
        config: EmulatorConfig,
        source: SampleSource,
    ) -> std::io::Result<FirmwareEmulator> {
        let link = link.into();
        // A link left by an emulator that was killed points nowhere: it is ours to replace.
        let dangling = std::fs::symlink_metadata(&link)
            .is_ok_and(|m| m.file_type().is_symlink() && std::fs::metadata(&link).is_err());
        if dangling {
            std::fs::remove_file(&link)?;
        }
        if std::fs::symlink_metadata(&link).is_ok() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!("{} exists; name a new path for the port", link.display()),
            ));
        }
        let shared = Arc::new(Shared {
            stop: AtomicBool::new(false),
            plugged: AtomicBool::new(true),
            faults: Mutex::new(VecDeque::new()),
            feedback: Mutex::new(Vec::new()),
            lines: AtomicU64::new(0),
            ports: AtomicU64::new(0),
        });
        let mut port = Port::open(&link)?;
        shared.ports.fetch_add(1, Ordering::SeqCst);
        let (shared2, link2) = (shared.clone(), link.clone());
        let thread = std::thread::Builder::new()
            .name("glove-emulator".into())
            .spawn(move || {
                let mut firmware = Firmware {
                    config,
                    source,
                    shared: shared2,
                    link: link2,
                    feedback: LineAssembler::new(),
                };
                firmware.run(&mut port);
                drop(port);
                let _ = std::fs::remove_file(&firmware.link);
            })?;
        Ok(FirmwareEmulator {
            link,
            shared,
            thread: Some(thread),
        })
    }

    /// The port's path (the link).
    pub fn link(&self) -> &Path {
        &self.link
    }

    /// Pull the cable: the pseudo-terminal closes (an open reader's next read fails) and the link goes away.
    pub fn unplug(&self) {
        self.shared.plugged.store(false, Ordering::SeqCst);
    }

    /// Plug it back in: a new pseudo-terminal behind the same link.
    pub fn replug(&self) {
        self.shared.plugged.store(true, Ordering::SeqCst);
    }

    /// Send a fault before the next line.
    pub fn inject(&self, fault: Fault) {
        self.shared
            .faults
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push_back(fault);
    }

    /// The force-feedback lines received so far, each five values 0..=1000, thumb first.
    pub fn force_feedback(&self) -> Vec<[u16; FINGER_COUNT]> {
        self.shared
            .feedback
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Sample lines sent so far.
    pub fn lines_sent(&self) -> u64 {
        self.shared.lines.load(Ordering::SeqCst)
    }

    /// Pseudo-terminals opened so far (1, plus one per replug).
    pub fn ports_opened(&self) -> u64 {
        self.shared.ports.load(Ordering::SeqCst)
    }
}

impl Drop for FirmwareEmulator {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The pseudo-terminal of a plugged glove: the firmware's side and the device side (held open, as a device
/// node exists while the glove is plugged), and the link to the device side.
struct Port {
    master: Option<(TTYPort, TTYPort)>,
}

impl Port {
    fn open(link: &Path) -> std::io::Result<Port> {
        let (mut master, slave) = TTYPort::pair().map_err(std::io::Error::other)?;
        let name = slave
            .name()
            .ok_or_else(|| std::io::Error::other("the pseudo-terminal has no name"))?;
        // Short waits: a write nobody reads times out (the line is lost, as on a real link), a read of force
        // feedback returns at once.
        master
            .set_timeout(Duration::from_millis(1))
            .map_err(std::io::Error::other)?;
        std::os::unix::fs::symlink(&name, link)?;
        Ok(Port {
            master: Some((master, slave)),
        })
    }

    fn close(&mut self, link: &Path) {
        self.master = None;
        let _ = std::fs::remove_file(link);
    }
}

struct Firmware {
    config: EmulatorConfig,
    source: SampleSource,
    shared: Arc<Shared>,
    link: PathBuf,
    feedback: LineAssembler,
}

impl Firmware {
    fn run(&mut self, port: &mut Port) {
        let epoch = Instant::now();
        let byte_time = 10.0 / f64::from(self.config.baud.max(1));
        while !self.shared.stop.load(Ordering::SeqCst) {
            let plugged = self.shared.plugged.load(Ordering::SeqCst);
            match (plugged, port.master.is_some()) {
                (false, true) => port.close(&self.link),
                (true, false) => match Port::open(&self.link) {
                    Ok(p) => {
                        *port = p;
                        self.shared.ports.fetch_add(1, Ordering::SeqCst);
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                },
                _ => {}
            }
            let Some((master, slave)) = port.master.as_mut() else {
                std::thread::sleep(self.config.loop_period);
                continue;
            };
            let t = epoch.elapsed().as_secs_f64();
            let sample = (self.source)(t);
            let line = match self.config.encoding {
                Encoding::Alpha => encode_alpha(&sample, self.config.full_scale),
                Encoding::Legacy => encode_legacy(&sample, self.config.full_scale),
            };
            let fault = self
                .shared
                .faults
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .pop_front();
            let mut sent = 0;
            match fault {
                Some(Fault::HalfLine) => {
                    sent += write(master, &line.as_bytes()[..line.len() / 2]);
                    std::thread::sleep(Duration::from_millis(3));
                }
                Some(Fault::Raw(bytes)) => {
                    for chunk in bytes.chunks(4096) {
                        sent += write(master, chunk);
                    }
                }
                Some(Fault::Silence(d)) => {
                    let end = Instant::now() + d;
                    while Instant::now() < end && !self.shared.stop.load(Ordering::SeqCst) {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    continue;
                }
                None => {}
            }
            if write(master, line.as_bytes()) == line.len() {
                self.shared.lines.fetch_add(1, Ordering::SeqCst);
            }
            sent += line.len();
            // Nobody reading: the device side's buffer would fill and hold stale lines; a real link drops them.
            if slave.bytes_to_read().unwrap_or(0) > 2048 {
                let _ = slave.clear(ClearBuffer::Input);
            }
            self.read_feedback(master);
            let pace =
                Duration::from_secs_f64(sent as f64 * byte_time).max(self.config.loop_period);
            std::thread::sleep(pace);
        }
    }

    fn read_feedback(&mut self, master: &mut TTYPort) {
        let mut buf = [0u8; 256];
        let Ok(n) = master.bytes_to_read() else {
            return;
        };
        if n == 0 {
            return;
        }
        let Ok(n) = master.read(&mut buf) else { return };
        let shared = &self.shared;
        self.feedback.push(&buf[..n], |piece| {
            if let Assembled::Line(line) = piece
                && let Ok(values) = parse_force_feedback(line)
            {
                shared
                    .feedback
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(values);
            }
        });
    }
}

/// Write what the link takes within the port's timeout; the bytes written.
fn write(port: &mut TTYPort, bytes: &[u8]) -> usize {
    let mut done = 0;
    while done < bytes.len() {
        match port.write(&bytes[done..]) {
            Ok(0) | Err(_) => break,
            Ok(n) => done += n,
        }
    }
    done
}
