//! Sensing-glove input without Bevy.
//!
//! - [`GloveSample`]: the device-neutral reading every source produces (bends, wrist pose, buttons).
//! - [`p5`]: the Essential Reality P5's HID reports, decoded from their documented layout, and the wrist
//!   tracker that turns LED readings into a pose.
//! - [`transport`]: the HID backend trait, the background [`P5Service`] that finds, reads and reconnects
//!   gloves, and a [`transport::scripted`] backend for tests.
//! - [`filter`]: the 1€ filter for bends and wrist pose.
//! - [`bend_range`]: per-finger bend ranges, stored per user.
//! - [`recording`]: the glove recording CSV format, and replay.
//! - [`synthetic`]: stand-in gloves: a synthetic finger-walking/hop generator and a keyboard/mouse glove.
//! - [`network`]: samples from any hand tracker as UDP JSON datagrams on loopback.
//! - [`opengloves`]: the OpenGloves serial protocol of LucidGloves (alpha and legacy lines, force feedback), and
//!   [`serial`], the background reader of such a glove on a serial port.
//!
//! | feature | default | what it adds |
//! |---|---|---|
//! | `hid` | yes | [`hid::HidApiBackend`], real P5 gloves through hidapi (pure Rust on Linux) |
//! | `serial` | yes | [`serial::SerialService`], LucidGloves/OpenGloves gloves on a serial port (pure Rust) |
//! | `cli` | yes | the `glove` command-line tool |

pub mod bend_range;
#[cfg(feature = "hid")]
pub mod hid;
pub mod network;
pub mod opengloves;
pub mod p5;
pub mod rigid;
#[cfg(feature = "serial")]
pub mod serial;
pub mod source;
pub mod synthetic;
pub mod transport;

// The device-independent data lives in `glove_data`; re-exported so that a user of this crate needs only it.
pub use glove_data::{angle, files, filter, options, random, recording, sample, script};

pub use bend_range::{BendRange, BendRangeError, BendRangeRecorder, BendRangeStore};
pub use filter::{FilterSettings, GloveFilter, OneEuroFilter, OneEuroParams};
pub use network::{NetworkConfig, NetworkSource};
pub use p5::{DecodeError, InputReport, P5Tracker, decode_input_report};
pub use recording::{CycleWindow, Recording, RecordingError, RecordingWriter, Replayer};
pub use sample::{
    Buttons, FINGER_COUNT, Finger, GloveSample, Hand, Orientation, RAW_BEND_MAX, WristPose,
};
pub use source::{GloveSourceSpec, SOURCE_FORMS};
pub use synthetic::{
    Script, SyntheticGlove, SyntheticMotion, SyntheticSettings, VirtualGlove, VirtualGloveInput,
    VirtualGloveSettings,
};
pub use transport::{
    DeviceEvent, GloveSlot, HidBackend, HidDevice, P5Service, ServiceConfig, TransportError,
};

/// Start the P5 service on the platform's HID backend (feature `hid`).
#[cfg(feature = "hid")]
pub fn spawn_p5_service(config: ServiceConfig) -> P5Service {
    P5Service::spawn(hid::HidApiBackend::new, config)
}
