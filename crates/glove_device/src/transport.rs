//! The HID transport: a backend trait (hidapi for real gloves, a scripted one for tests), and the service that
//! finds P5 gloves, opens them, reads them on background threads, survives unplug and replug, and hands out
//! [`DeviceEvent`]s over a channel. The game never blocks on HID.

use crate::p5::{
    FEATURE_GEOMETRY, FEATURE_HEAD, GLOVE_INTERFACE, GloveGeometry, HeadCorrections,
    INPUT_REPORT_LEN, P5Tracker, PRODUCT_ID, USAGE_PAGE, VENDOR_ID, decode_input_report,
};
use crate::sample::GloveSample;
use crossbeam_channel::{Receiver, Sender, unbounded};
use std::collections::{HashMap, HashSet};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use thiserror::Error;

/// A HID device as the backend lists it.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct DeviceDescriptor {
    /// Platform path (stable while plugged in).
    pub path: String,
    /// USB vendor id.
    pub vendor_id: u16,
    /// USB product id.
    pub product_id: u16,
    /// USB interface number, -1 when the platform does not say.
    pub interface_number: i32,
    /// HID usage page, 0 when the platform does not say.
    pub usage_page: u16,
    /// HID usage, 0 when the platform does not say.
    pub usage: u16,
    /// USB serial number, when the platform reports one (the glove's identity across device paths).
    pub serial_number: Option<String>,
}

impl DeviceDescriptor {
    /// Whether this is a P5's glove interface (the one with 24-byte reports), not its mouse interface.
    pub fn is_p5_glove(&self) -> bool {
        if self.vendor_id != VENDOR_ID || self.product_id != PRODUCT_ID {
            return false;
        }
        if self.usage_page != 0 {
            return self.usage_page == USAGE_PAGE;
        }
        self.interface_number == GLOVE_INTERFACE || self.interface_number < 0
    }
}

/// A failure of the HID layer.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TransportError {
    /// The backend could not start (no HID subsystem).
    #[error("cannot start the HID backend: {0}")]
    Backend(String),
    /// The device exists but this user may not open it.
    #[error("permission denied opening {path}: {message}")]
    PermissionDenied {
        /// The device path.
        path: String,
        /// The platform's message.
        message: String,
    },
    /// Opening failed for another reason.
    #[error("cannot open {path}: {message}")]
    Open {
        /// The device path.
        path: String,
        /// The platform's message.
        message: String,
    },
    /// The device went away or a read failed.
    #[error("device I/O failed: {0}")]
    Io(String),
    /// A serial port this user may not open.
    #[error("permission denied opening {path}: {message}")]
    SerialPermission {
        /// The port.
        path: String,
        /// The platform's message.
        message: String,
    },
}

impl TransportError {
    /// What the user should do about it, where there is something to do.
    pub fn hint(&self) -> Option<&'static str> {
        match self {
            TransportError::PermissionDenied { .. } => Some(
                "install the udev rule from docs/p5-linux.md (sudo cp docs/70-p5-glove.rules /etc/udev/rules.d/ && \
                 sudo udevadm control --reload && sudo udevadm trigger), then unplug and replug the glove",
            ),
            TransportError::SerialPermission { .. } => Some(
                "add yourself to the group that owns the port (on Debian and Ubuntu `sudo usermod -aG dialout $USER`, \
                 on Arch `uucp`), then log out and in; see docs/lucidgloves.md",
            ),
            TransportError::Backend(_) => Some(
                "on Linux the kernel hides the P5 from hidraw unless booted with \
                 usbhid.quirks=0x0d7f:0x0100:0x40000000; see docs/p5-linux.md",
            ),
            _ => None,
        }
    }
}

/// Lists and opens HID devices. Lives on the service's scanning thread.
pub trait HidBackend {
    /// Every HID device currently present.
    ///
    /// # Errors
    /// When the platform cannot list devices.
    fn enumerate(&mut self) -> Result<Vec<DeviceDescriptor>, TransportError>;
    /// Open one device.
    ///
    /// # Errors
    /// Permission or platform errors.
    fn open(&mut self, device: &DeviceDescriptor) -> Result<Box<dyn HidDevice>, TransportError>;
}

/// An open HID device. Moves to a reader thread.
pub trait HidDevice: Send {
    /// Read one input report into `buf`, waiting at most `timeout`; `Ok(0)` on timeout.
    ///
    /// # Errors
    /// When the device is gone or the read fails.
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;
    /// Read a feature report; `buf[0]` holds the report id on entry. Returns the length read.
    ///
    /// # Errors
    /// When the device does not answer.
    fn get_feature_report(&mut self, buf: &mut [u8]) -> Result<usize, TransportError>;
}

/// Identity of a glove within one source: P5 gloves are numbered 0, 1, ... in order of connection; a
/// reconnected glove gets its old number back.
pub type GloveSlot = u32;

/// What the transport reports.
#[derive(Clone, Debug, PartialEq)]
pub enum DeviceEvent {
    /// A glove was opened and is streaming.
    Connected {
        /// Its slot.
        slot: GloveSlot,
        /// What it is.
        info: Box<ConnectedGlove>,
    },
    /// A glove went away (unplugged, or reads failed); the service keeps trying to reopen it.
    Disconnected {
        /// Its slot.
        slot: GloveSlot,
        /// Why.
        reason: String,
    },
    /// A decoded sample.
    Sample {
        /// The glove's slot.
        slot: GloveSlot,
        /// The sample.
        sample: GloveSample,
    },
    /// A report that could not be decoded was skipped.
    BadReport {
        /// The glove's slot.
        slot: GloveSlot,
        /// What was wrong.
        error: String,
    },
    /// A glove was found but could not be opened (reported once per device and error).
    OpenFailed {
        /// Device path.
        path: String,
        /// The error.
        error: TransportError,
    },
    /// The backend itself failed (no HID available); the service retries with backoff.
    BackendFailed {
        /// The error.
        error: TransportError,
    },
}

/// What is known of a connected glove.
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectedGlove {
    /// Platform path.
    pub path: String,
    /// Geometry from feature 12, or the default when the glove did not answer.
    pub geometry: GloveGeometry,
    /// Tower corrections from feature 6, or the default.
    pub head: HeadCorrections,
    /// Feature reports that did not answer (defaults used instead).
    pub defaults_used: Vec<&'static str>,
}

/// Timing of the service.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServiceConfig {
    /// How often to look for newly plugged gloves.
    pub scan_interval: Duration,
    /// First wait before reopening a glove that failed; doubles on each failure.
    pub backoff_initial: Duration,
    /// Longest wait between reopen attempts.
    pub backoff_max: Duration,
    /// Read timeout of the reader threads (how quickly they notice a stop request).
    pub read_timeout: Duration,
}

impl ServiceConfig {
    /// Timings that react within milliseconds: for scripted transports in tests, where the defaults (half a
    /// second between scans) would make every reconnect slow.
    pub fn responsive() -> Self {
        ServiceConfig {
            scan_interval: Duration::from_millis(5),
            backoff_initial: Duration::from_millis(5),
            backoff_max: Duration::from_millis(20),
            read_timeout: Duration::from_millis(2),
        }
    }
}

impl Default for ServiceConfig {
    fn default() -> Self {
        ServiceConfig {
            scan_interval: Duration::from_millis(500),
            backoff_initial: Duration::from_millis(250),
            backoff_max: Duration::from_secs(4),
            read_timeout: Duration::from_millis(50),
        }
    }
}

/// Finds and reads P5 gloves on background threads; events arrive on [`P5Service::events`].
///
/// Dropping the service stops its threads.
pub struct P5Service {
    events: Receiver<DeviceEvent>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl P5Service {
    /// Start the service. `make_backend` runs on the scanning thread (so the backend need not be `Send`);
    /// when it fails, a [`DeviceEvent::BackendFailed`] is sent and it is retried with backoff.
    pub fn spawn<B, F>(make_backend: F, config: ServiceConfig) -> P5Service
    where
        B: HidBackend,
        F: FnMut() -> Result<B, TransportError> + Send + 'static,
    {
        let (tx, rx) = unbounded();
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let thread = std::thread::Builder::new()
            .name("p5-scan".into())
            .spawn(move || scan_loop(make_backend, config, tx, stop2))
            .ok();
        P5Service {
            events: rx,
            stop,
            thread,
        }
    }

    /// The event channel. Drain it without blocking with `try_iter()`.
    pub fn events(&self) -> &Receiver<DeviceEvent> {
        &self.events
    }

    /// Stop the threads and wait for them.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for P5Service {
    fn drop(&mut self) {
        self.stop();
    }
}

struct Reader {
    handle: JoinHandle<()>,
}

/// Sleep for `d`, waking early when `stop` is set.
pub(crate) fn sleep_unless_stopped(d: Duration, stop: &AtomicBool) {
    let end = Instant::now() + d;
    while !stop.load(Ordering::SeqCst) {
        let now = Instant::now();
        if now >= end {
            return;
        }
        std::thread::sleep((end - now).min(Duration::from_millis(10)));
    }
}

fn scan_loop<B, F>(
    mut make_backend: F,
    config: ServiceConfig,
    tx: Sender<DeviceEvent>,
    stop: Arc<AtomicBool>,
) where
    B: HidBackend,
    F: FnMut() -> Result<B, TransportError>,
{
    let epoch = Instant::now();
    let Some(mut backend) = first_backend(&mut make_backend, &config, &tx, &stop) else {
        return;
    };
    let (closed_tx, closed_rx) = unbounded::<String>();
    let mut open: HashMap<String, (GloveSlot, Reader)> = HashMap::new();
    let mut slots = Slots::default();
    let mut retry: HashMap<String, (Instant, Duration)> = HashMap::new();
    let mut reported: HashSet<(String, String)> = HashSet::new();

    while !stop.load(Ordering::SeqCst) {
        for path in closed_rx.try_iter() {
            if let Some((slot, reader)) = open.remove(&path) {
                let _ = reader.handle.join();
                slots.release(slot);
            }
            retry.insert(
                path,
                (
                    Instant::now() + config.backoff_initial,
                    config.backoff_initial,
                ),
            );
        }
        match backend.enumerate() {
            Err(error) => {
                let _ = tx.send(DeviceEvent::BackendFailed { error });
            }
            Ok(devices) => {
                for dev in devices.into_iter().filter(DeviceDescriptor::is_p5_glove) {
                    if open.contains_key(&dev.path) {
                        continue;
                    }
                    if let Some((at, _)) = retry.get(&dev.path)
                        && Instant::now() < *at
                    {
                        continue;
                    }
                    match backend.open(&dev) {
                        Err(error) => {
                            let key = (dev.path.clone(), error.to_string());
                            if reported.insert(key) {
                                let _ = tx.send(DeviceEvent::OpenFailed {
                                    path: dev.path.clone(),
                                    error,
                                });
                            }
                            let wait = retry
                                .get(&dev.path)
                                .map_or(config.backoff_initial, |(_, w)| {
                                    (*w * 2).min(config.backoff_max)
                                });
                            retry.insert(dev.path.clone(), (Instant::now() + wait, wait));
                        }
                        Ok(mut device) => {
                            retry.remove(&dev.path);
                            reported.retain(|(p, _)| p != &dev.path);
                            let used: HashSet<GloveSlot> = open.values().map(|(s, _)| *s).collect();
                            let slot = slots.assign(&dev, &used);
                            let info = read_features(device.as_mut(), &dev.path);
                            let tracker = P5Tracker::new(info.geometry.clone(), info.head);
                            let _ = tx.send(DeviceEvent::Connected {
                                slot,
                                info: Box::new(info),
                            });
                            let reader = spawn_reader(
                                device,
                                slot,
                                dev.path.clone(),
                                tracker,
                                epoch,
                                config.read_timeout,
                                tx.clone(),
                                closed_tx.clone(),
                                stop.clone(),
                            );
                            open.insert(dev.path.clone(), (slot, reader));
                        }
                    }
                }
            }
        }
        sleep_unless_stopped(config.scan_interval, &stop);
    }
    for (_, (_, reader)) in open.drain() {
        let _ = reader.handle.join();
    }
}

/// The HID backend, tried again with a growing back-off until it starts (`None`: stopped first).
fn first_backend<B, F>(
    make_backend: &mut F,
    config: &ServiceConfig,
    tx: &Sender<DeviceEvent>,
    stop: &AtomicBool,
) -> Option<B>
where
    F: FnMut() -> Result<B, TransportError>,
{
    let mut backoff = config.backoff_initial;
    loop {
        if stop.load(Ordering::SeqCst) {
            return None;
        }
        match make_backend() {
            Ok(b) => return Some(b),
            Err(error) => {
                let _ = tx.send(DeviceEvent::BackendFailed { error });
                sleep_unless_stopped(backoff, stop);
                backoff = (backoff * 2).min(config.backoff_max);
            }
        }
    }
}

/// Which slot each glove gets. A glove keeps its slot (and so its entity in a game) across unplug and replug,
/// also when it comes back on another device path (a /dev/hidrawN can change): by its serial number where the
/// platform reports one, else, for a path never seen, the slot of the glove that left most recently.
#[derive(Default)]
struct Slots {
    slot_of_key: HashMap<String, GloveSlot>,
    left: Vec<GloveSlot>,
}

impl Slots {
    /// A glove in `slot` went away.
    fn release(&mut self, slot: GloveSlot) {
        self.left.retain(|s| *s != slot);
        self.left.push(slot);
    }

    /// The slot of a glove that opened, none of `used`.
    fn assign(&mut self, dev: &DeviceDescriptor, used: &HashSet<GloveSlot>) -> GloveSlot {
        let key = match dev.serial_number.as_deref().map(str::trim) {
            Some(serial) if !serial.is_empty() => format!("serial {serial}"),
            _ => format!("path {}", dev.path),
        };
        let known = self
            .slot_of_key
            .get(&key)
            .copied()
            .filter(|s| !used.contains(s));
        let returning = (known.is_none() && key.starts_with("path "))
            .then(|| self.left.iter().rev().copied().find(|s| !used.contains(s)))
            .flatten();
        let slot = match known.or(returning) {
            Some(s) => s,
            // Prefer a slot no other glove has held, so each keeps its number across replugs.
            None => (0..)
                .find(|s| !used.contains(s) && !self.slot_of_key.values().any(|v| v == s))
                .unwrap_or(0),
        };
        self.left.retain(|s| *s != slot);
        self.slot_of_key.insert(key, slot);
        slot
    }
}

fn read_features(device: &mut dyn HidDevice, path: &str) -> ConnectedGlove {
    let mut defaults_used = Vec::new();
    let mut buf = [0u8; 64];
    buf[0] = FEATURE_GEOMETRY.0;
    let geometry = match device.get_feature_report(&mut buf) {
        Ok(n) => GloveGeometry::decode(&buf[..n.min(buf.len())]).ok(),
        Err(_) => None,
    }
    .unwrap_or_else(|| {
        defaults_used.push("geometry (feature 12)");
        GloveGeometry::default()
    });
    let mut buf = [0u8; 16];
    buf[0] = FEATURE_HEAD.0;
    let head = match device.get_feature_report(&mut buf) {
        Ok(n) => HeadCorrections::decode(&buf[..n.min(buf.len())]).ok(),
        Err(_) => None,
    }
    .unwrap_or_else(|| {
        defaults_used.push("head corrections (feature 6)");
        HeadCorrections::default()
    });
    ConnectedGlove {
        path: path.to_owned(),
        geometry,
        head,
        defaults_used,
    }
}

#[expect(
    clippy::too_many_arguments,
    reason = "a thread's whole context, passed once"
)]
fn spawn_reader(
    mut device: Box<dyn HidDevice>,
    slot: GloveSlot,
    path: String,
    mut tracker: P5Tracker,
    epoch: Instant,
    timeout: Duration,
    tx: Sender<DeviceEvent>,
    closed: Sender<String>,
    stop: Arc<AtomicBool>,
) -> Reader {
    let handle = std::thread::Builder::new()
        .name(format!("p5-read-{slot}"))
        .spawn(move || {
            let mut buf = [0u8; 64];
            while !stop.load(Ordering::SeqCst) {
                match device.read_timeout(&mut buf, timeout) {
                    Ok(0) => {}
                    Ok(n) => {
                        let time = epoch.elapsed().as_secs_f64();
                        let event = match decode_input_report(&buf[..n.min(buf.len())]) {
                            Ok(report) => DeviceEvent::Sample {
                                slot,
                                sample: tracker.process(&report, time),
                            },
                            Err(e) => DeviceEvent::BadReport {
                                slot,
                                error: e.to_string(),
                            },
                        };
                        if tx.send(event).is_err() {
                            return;
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(DeviceEvent::Disconnected {
                            slot,
                            reason: e.to_string(),
                        });
                        let _ = closed.send(path);
                        return;
                    }
                }
            }
        })
        .unwrap_or_else(|_| std::thread::spawn(|| {}));
    Reader { handle }
}

/// The device tests' wait: events from `events` until `done` says so, or 5 s.
#[cfg(test)]
pub(crate) fn events_until(
    events: &Receiver<DeviceEvent>,
    mut done: impl FnMut(&[DeviceEvent]) -> bool,
) -> Vec<DeviceEvent> {
    let mut seen = Vec::new();
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end && !done(&seen) {
        if let Ok(e) = events.recv_timeout(Duration::from_millis(20)) {
            seen.push(e);
        }
    }
    seen
}

/// Length of a P5 input report, re-exported for backends that size their buffers.
pub const REPORT_LEN: usize = INPUT_REPORT_LEN;

pub mod scripted;

#[cfg(test)]
mod tests {
    use super::scripted::{ScriptedHid, Step};
    use super::*;
    use crate::p5::{LED_SLOTS, encode_input_report};

    fn report(bend: u8) -> Step {
        Step::Report(encode_input_report([bend; 5], 0, &[None; LED_SLOTS]).to_vec())
    }

    fn until(service: &P5Service, done: impl FnMut(&[DeviceEvent]) -> bool) -> Vec<DeviceEvent> {
        events_until(service.events(), done)
    }

    #[test]
    fn streams_samples_skips_bad_reports_and_ignores_the_mouse_interface() {
        let bus = ScriptedHid::new();
        bus.plug("glove");
        bus.plug_descriptor(DeviceDescriptor {
            path: "mouse".into(),
            vendor_id: VENDOR_ID,
            product_id: PRODUCT_ID,
            interface_number: 0,
            usage_page: 1,
            usage: 2,
            serial_number: None,
        });
        bus.push(
            "glove",
            [
                report(10),
                Step::Report(vec![1, 2, 3]),
                Step::Timeout,
                report(20),
            ],
        );
        let b = bus.clone();
        let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
        let events = until(&service, |e| {
            e.iter()
                .filter(|e| matches!(e, DeviceEvent::Sample { .. }))
                .count()
                == 2
        });
        assert!(
            matches!(&events[0], DeviceEvent::Connected { slot: 0, info } if info.defaults_used.len() == 2)
        );
        let samples: Vec<u8> = events
            .iter()
            .filter_map(|e| match e {
                DeviceEvent::Sample { sample, .. } => Some(sample.raw_bends[1]),
                _ => None,
            })
            .collect();
        assert_eq!(samples, [10, 20]);
        assert!(events.iter().any(
            |e| matches!(e, DeviceEvent::BadReport { error, .. } if error.contains("24 bytes"))
        ));
        assert_eq!(bus.opens("mouse"), 0);
    }

    #[test]
    fn survives_unplug_and_replug_on_the_same_slot() {
        let bus = ScriptedHid::new();
        bus.plug("a");
        bus.plug("b");
        bus.set_features("a", Some(crate::p5::parse_hex(
            "0c 01 ff 01 00 0c 00 ad ff 0d ff e5 ff e4 ff 50 00 1e ff cf ff dc 00 66 ff f6 00 a9 ff ef ff a5 00 cc 00 03 00 d6 fe ea ff c1 00 9b 00 c6 ff b8 00 d9 00 00 00 00 00 00 00 00 00 00 00 00",
        ).unwrap()), Some(vec![6, 0, 0, 0, 0, 79]));
        let b = bus.clone();
        let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
        let events = until(&service, |e| {
            e.iter()
                .filter(|e| matches!(e, DeviceEvent::Connected { .. }))
                .count()
                == 2
        });
        let mut slots: HashMap<String, GloveSlot> = HashMap::new();
        for e in &events {
            if let DeviceEvent::Connected { slot, info } = e {
                slots.insert(info.path.clone(), *slot);
                if info.path == "a" {
                    assert_eq!(info.geometry.hand, crate::Hand::Left);
                    assert!(info.defaults_used.is_empty());
                }
            }
        }
        assert_eq!(slots.len(), 2);
        let slot_a = slots["a"];
        bus.unplug("a");
        let events = until(&service, |e| {
            e.iter()
                .any(|e| matches!(e, DeviceEvent::Disconnected { .. }))
        });
        assert!(
            events
                .iter()
                .any(|e| matches!(e, DeviceEvent::Disconnected { slot, .. } if *slot == slot_a))
        );
        bus.plug("a");
        bus.push("a", [report(33)]);
        let events = until(&service, |e| {
            e.iter().any(|e| matches!(e, DeviceEvent::Sample { .. }))
        });
        assert!(
            events
                .iter()
                .any(|e| matches!(e, DeviceEvent::Connected { slot, .. } if *slot == slot_a))
        );
        assert!(events.iter().any(|e| matches!(e, DeviceEvent::Sample { slot, sample } if *slot == slot_a && sample.raw_bends[1] == 33)));
        assert_eq!(bus.opens("a"), 2);
    }

    /// The slot of each path's latest connection, once `count` connections have been seen.
    fn connections(service: &P5Service, count: usize) -> HashMap<String, GloveSlot> {
        let events = until(service, |e| {
            e.iter()
                .filter(|e| matches!(e, DeviceEvent::Connected { .. }))
                .count()
                >= count
        });
        events
            .iter()
            .filter_map(|e| match e {
                DeviceEvent::Connected { slot, info } => Some((info.path.clone(), *slot)),
                _ => None,
            })
            .collect()
    }

    fn disconnected(service: &P5Service, count: usize) {
        until(service, |e| {
            e.iter()
                .filter(|e| matches!(e, DeviceEvent::Disconnected { .. }))
                .count()
                >= count
        });
    }

    #[test]
    fn a_glove_back_on_another_path_keeps_its_slot() {
        // By serial number: two gloves come back on each other's paths.
        let bus = ScriptedHid::new();
        bus.plug_with_serial("/dev/hidraw1", "AAA");
        bus.plug_with_serial("/dev/hidraw2", "BBB");
        let b = bus.clone();
        let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
        let first = connections(&service, 2);
        bus.unplug("/dev/hidraw1");
        bus.unplug("/dev/hidraw2");
        disconnected(&service, 2);
        bus.plug_with_serial("/dev/hidraw1", "BBB");
        bus.plug_with_serial("/dev/hidraw2", "AAA");
        let back = connections(&service, 2);
        assert_eq!(
            back["/dev/hidraw2"], first["/dev/hidraw1"],
            "{first:?} {back:?}"
        );
        assert_eq!(
            back["/dev/hidraw1"], first["/dev/hidraw2"],
            "{first:?} {back:?}"
        );
        drop(service);

        // Without serial numbers: a new path takes the slot of the glove that left.
        let bus = ScriptedHid::new();
        bus.plug("/dev/hidraw1");
        bus.plug("/dev/hidraw2");
        let b = bus.clone();
        let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
        let first = connections(&service, 2);
        bus.unplug("/dev/hidraw2");
        disconnected(&service, 1);
        bus.plug("/dev/hidraw5");
        let back = connections(&service, 1);
        assert_eq!(
            back["/dev/hidraw5"], first["/dev/hidraw2"],
            "{first:?} {back:?}"
        );
    }

    #[test]
    fn read_errors_reconnect_and_open_failures_are_reported_once() {
        let bus = ScriptedHid::new();
        bus.plug("g");
        bus.set_open_error(
            "g",
            Some(TransportError::PermissionDenied {
                path: "g".into(),
                message: "EACCES".into(),
            }),
        );
        let b = bus.clone();
        let service = P5Service::spawn(move || Ok(b.clone()), ServiceConfig::responsive());
        // The service tries again on every scan: once it has tried three times (observed, not slept for), the
        // repeated failure must still have been reported once.
        let end = Instant::now() + Duration::from_secs(5);
        while bus.open_attempts("g") < 3 {
            assert!(Instant::now() < end, "the service did not retry the open");
            std::thread::yield_now();
        }
        let failures: Vec<DeviceEvent> = service.events().try_iter().collect();
        assert_eq!(failures.len(), 1, "{failures:?}");
        let DeviceEvent::OpenFailed { error, .. } = &failures[0] else {
            panic!("{failures:?}")
        };
        assert!(error.hint().unwrap().contains("udev"));
        bus.set_open_error("g", None);
        bus.push("g", [report(1), Step::Error("EPIPE".into())]);
        let events = until(&service, |e| {
            e.iter()
                .filter(|e| matches!(e, DeviceEvent::Connected { .. }))
                .count()
                == 2
        });
        assert!(events.iter().any(
            |e| matches!(e, DeviceEvent::Disconnected { reason, .. } if reason.contains("EPIPE"))
        ));
    }

    #[test]
    fn backend_failure_is_retried() {
        let bus = ScriptedHid::new();
        bus.plug("g");
        let mut tries = 0;
        let b = bus.clone();
        let service = P5Service::spawn(
            move || {
                tries += 1;
                if tries < 3 {
                    Err(TransportError::Backend("no hid".into()))
                } else {
                    Ok(b.clone())
                }
            },
            ServiceConfig::responsive(),
        );
        let events = until(&service, |e| {
            e.iter().any(|e| matches!(e, DeviceEvent::Connected { .. }))
        });
        assert_eq!(
            events
                .iter()
                .filter(|e| matches!(e, DeviceEvent::BackendFailed { .. }))
                .count(),
            2
        );
    }
}
