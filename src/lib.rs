//! glove-puppetry: drive a 3D character's locomotion with a sensing glove (Komura & Lam, "Real-time
//! Locomotion Control by Sensing Gloves"), as Bevy plugins.
//!
//! This facade re-exports the crates:
//! - [`glove_device`]: glove input without Bevy (P5 protocol, transport, filters, recordings, stand-in gloves);
//! - [`glove_input`]: the Bevy plugin that makes gloves entities with state and messages;
//! - [`puppetry_core`]: the paper's calibration and mapping, without Bevy;
//! - [`puppetry`]: the Bevy plugin that puppeteers characters.

pub use glove_device;
pub use glove_input;
pub use puppetry;
pub use puppetry_core;
