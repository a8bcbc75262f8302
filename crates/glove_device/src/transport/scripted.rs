//! A scripted HID backend: tests (and game developers' tests) plug and unplug virtual P5s, queue reports,
//! errors and timeouts, and the real [`super::P5Service`] code path reads them.

use super::*;
use std::collections::VecDeque;
use std::sync::Mutex;

/// One step of a scripted device's input.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// A report's bytes.
    Report(Vec<u8>),
    /// A read timeout.
    Timeout,
    /// A read error (as when the glove is unplugged).
    Error(String),
}

#[derive(Default)]
struct Device {
    descriptor: Option<DeviceDescriptor>,
    present: bool,
    steps: VecDeque<Step>,
    open_error: Option<TransportError>,
    feature_12: Option<Vec<u8>>,
    feature_6: Option<Vec<u8>>,
    opens: usize,
    attempts: usize,
}

/// Shared state of scripted devices; clone it freely.
#[derive(Clone, Default)]
pub struct ScriptedHid {
    devices: Arc<Mutex<HashMap<String, Device>>>,
    /// Wakes readers waiting in `read_timeout` when steps are queued, as a real device's data would.
    arrived: Arc<std::sync::Condvar>,
}

fn lock(m: &Mutex<HashMap<String, Device>>) -> std::sync::MutexGuard<'_, HashMap<String, Device>> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl ScriptedHid {
    /// An empty bus.
    pub fn new() -> Self {
        Self::default()
    }

    /// Plug in a P5 glove interface at `path` (also used to replug).
    pub fn plug(&self, path: &str) {
        let mut d = lock(&self.devices);
        let dev = d.entry(path.to_owned()).or_default();
        dev.descriptor = Some(DeviceDescriptor {
            path: path.to_owned(),
            vendor_id: VENDOR_ID,
            product_id: PRODUCT_ID,
            interface_number: GLOVE_INTERFACE,
            usage_page: USAGE_PAGE,
            usage: 1,
            serial_number: None,
        });
        dev.present = true;
    }

    /// Plug in a P5 glove interface at `path` that reports a USB serial number.
    pub fn plug_with_serial(&self, path: &str, serial: &str) {
        self.plug(path);
        let mut d = lock(&self.devices);
        if let Some(desc) = d.get_mut(path).and_then(|dev| dev.descriptor.as_mut()) {
            desc.serial_number = Some(serial.to_owned());
        }
    }

    /// Plug in a device with any descriptor (e.g. the P5's mouse interface, which must be ignored).
    pub fn plug_descriptor(&self, descriptor: DeviceDescriptor) {
        let mut d = lock(&self.devices);
        let dev = d.entry(descriptor.path.clone()).or_default();
        dev.descriptor = Some(descriptor);
        dev.present = true;
    }

    /// Unplug: the device disappears from enumeration and its next read fails.
    pub fn unplug(&self, path: &str) {
        let mut d = lock(&self.devices);
        if let Some(dev) = d.get_mut(path) {
            dev.present = false;
            dev.steps.clear();
        }
        self.arrived.notify_all();
    }

    /// Queue input steps for a device.
    pub fn push(&self, path: &str, steps: impl IntoIterator<Item = Step>) {
        let mut d = lock(&self.devices);
        d.entry(path.to_owned()).or_default().steps.extend(steps);
        self.arrived.notify_all();
    }

    /// Make opening the device fail (or succeed again with `None`).
    pub fn set_open_error(&self, path: &str, error: Option<TransportError>) {
        lock(&self.devices)
            .entry(path.to_owned())
            .or_default()
            .open_error = error;
    }

    /// Set the feature reports the device answers (`None`: it does not answer).
    pub fn set_features(
        &self,
        path: &str,
        feature_12: Option<Vec<u8>>,
        feature_6: Option<Vec<u8>>,
    ) {
        let mut d = lock(&self.devices);
        let dev = d.entry(path.to_owned()).or_default();
        dev.feature_12 = feature_12;
        dev.feature_6 = feature_6;
    }

    /// How many times the device has been opened.
    pub fn opens(&self, path: &str) -> usize {
        lock(&self.devices).get(path).map_or(0, |d| d.opens)
    }

    /// How many times opening the device was tried, failed tries included.
    pub fn open_attempts(&self, path: &str) -> usize {
        lock(&self.devices).get(path).map_or(0, |d| d.attempts)
    }

    /// Steps still queued for a device.
    pub fn pending(&self, path: &str) -> usize {
        lock(&self.devices).get(path).map_or(0, |d| d.steps.len())
    }
}

impl HidBackend for ScriptedHid {
    fn enumerate(&mut self) -> Result<Vec<DeviceDescriptor>, TransportError> {
        Ok(lock(&self.devices)
            .values()
            .filter(|d| d.present)
            .filter_map(|d| d.descriptor.clone())
            .collect())
    }

    fn open(&mut self, device: &DeviceDescriptor) -> Result<Box<dyn HidDevice>, TransportError> {
        let mut d = lock(&self.devices);
        let dev = d
            .get_mut(&device.path)
            .ok_or_else(|| TransportError::Open {
                path: device.path.clone(),
                message: "no such device".into(),
            })?;
        dev.attempts += 1;
        if let Some(e) = &dev.open_error {
            return Err(e.clone());
        }
        dev.opens += 1;
        Ok(Box::new(ScriptedDevice {
            bus: self.clone(),
            path: device.path.clone(),
            generation: dev.opens,
        }))
    }
}

struct ScriptedDevice {
    bus: ScriptedHid,
    path: String,
    generation: usize,
}

impl HidDevice for ScriptedDevice {
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let step = {
            let mut d = lock(&self.bus.devices);
            let mut waited = false;
            loop {
                let Some(dev) = d.get_mut(&self.path) else {
                    return Err(TransportError::Io("device removed".into()));
                };
                if !dev.present || dev.opens != self.generation {
                    return Err(TransportError::Io("device unplugged".into()));
                }
                if let Some(step) = dev.steps.pop_front() {
                    break Some(step);
                }
                if waited {
                    break None;
                }
                // Block until a step is queued or the timeout passes, like a real read.
                d = match self.bus.arrived.wait_timeout(d, timeout) {
                    Ok((g, _)) => g,
                    Err(p) => p.into_inner().0,
                };
                waited = true;
            }
        };
        match step {
            Some(Step::Report(bytes)) => {
                let n = bytes.len().min(buf.len());
                buf[..n].copy_from_slice(&bytes[..n]);
                Ok(n)
            }
            Some(Step::Error(e)) => Err(TransportError::Io(e)),
            Some(Step::Timeout) | None => Ok(0),
        }
    }

    fn get_feature_report(&mut self, buf: &mut [u8]) -> Result<usize, TransportError> {
        let d = lock(&self.bus.devices);
        let dev = d
            .get(&self.path)
            .ok_or_else(|| TransportError::Io("device removed".into()))?;
        let answer = match buf.first() {
            Some(0x0C) => dev.feature_12.clone(),
            Some(0x06) => dev.feature_6.clone(),
            _ => None,
        };
        let bytes =
            answer.ok_or_else(|| TransportError::Io("feature report not answered".into()))?;
        let n = bytes.len().min(buf.len());
        buf[..n].copy_from_slice(&bytes[..n]);
        Ok(n)
    }
}
