//! The hidapi backend for real P5 gloves (feature `hid`). On Linux it uses hidapi's pure-Rust
//! `linux-native-basic-udev` backend over hidraw: no system packages needed to build. See docs/p5-linux.md
//! for why the kernel hides the P5 by default and how to make it visible.

use crate::transport::{DeviceDescriptor, HidBackend, HidDevice, TransportError};
use std::time::Duration;

/// Lists and opens HID devices through hidapi.
pub struct HidApiBackend {
    api: hidapi::HidApi,
}

impl HidApiBackend {
    /// Start hidapi.
    ///
    /// # Errors
    /// [`TransportError::Backend`] when the platform's HID layer cannot be used.
    pub fn new() -> Result<Self, TransportError> {
        let api = hidapi::HidApi::new().map_err(|e| TransportError::Backend(e.to_string()))?;
        Ok(HidApiBackend { api })
    }
}

fn classify(path: &str, e: &hidapi::HidError) -> TransportError {
    let message = e.to_string();
    let lower = message.to_ascii_lowercase();
    if lower.contains("permission") || lower.contains("eacces") || lower.contains("access denied") {
        TransportError::PermissionDenied {
            path: path.to_owned(),
            message,
        }
    } else {
        TransportError::Open {
            path: path.to_owned(),
            message,
        }
    }
}

impl HidBackend for HidApiBackend {
    fn enumerate(&mut self) -> Result<Vec<DeviceDescriptor>, TransportError> {
        self.api
            .reset_devices()
            .map_err(|e| TransportError::Backend(e.to_string()))?;
        self.api
            .add_devices(crate::p5::VENDOR_ID, crate::p5::PRODUCT_ID)
            .map_err(|e| TransportError::Backend(e.to_string()))?;
        Ok(self
            .api
            .device_list()
            .map(|d| DeviceDescriptor {
                path: d.path().to_string_lossy().into_owned(),
                vendor_id: d.vendor_id(),
                product_id: d.product_id(),
                interface_number: d.interface_number(),
                usage_page: d.usage_page(),
                usage: d.usage(),
                serial_number: d.serial_number().map(str::to_owned),
            })
            .collect())
    }

    fn open(&mut self, device: &DeviceDescriptor) -> Result<Box<dyn HidDevice>, TransportError> {
        let path =
            std::ffi::CString::new(device.path.clone()).map_err(|_| TransportError::Open {
                path: device.path.clone(),
                message: "path contains a NUL byte".into(),
            })?;
        let dev = self
            .api
            .open_path(&path)
            .map_err(|e| classify(&device.path, &e))?;
        Ok(Box::new(HidApiDevice { dev }))
    }
}

struct HidApiDevice {
    dev: hidapi::HidDevice,
}

impl HidDevice for HidApiDevice {
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        self.dev
            .read_timeout(buf, ms)
            .map_err(|e| TransportError::Io(e.to_string()))
    }

    fn get_feature_report(&mut self, buf: &mut [u8]) -> Result<usize, TransportError> {
        self.dev
            .get_feature_report(buf)
            .map_err(|e| TransportError::Io(e.to_string()))
    }
}
