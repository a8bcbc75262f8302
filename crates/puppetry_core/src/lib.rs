//! The method of Komura & Lam, "Real-time Locomotion Control by Sensing Gloves" (2006), without Bevy:
//! skeletons and clips (BVH, glTF), the signal analysis of the calibration stage, the mapping functions, and
//! the per-frame controller. Tooling around the method (simulated players, evaluation, plots, authoring) is in
//! [`tools`]; the method does not depend on it.

pub mod analysis;
pub mod blend;
pub mod body;
pub mod bvh;
mod checks;
pub mod coordinates;
pub mod feet;
pub mod gltf_import;
pub mod looping;
pub mod preparation;
pub mod profile;
pub mod reference;
pub mod rotation;
pub mod signal;
pub mod skeleton;
pub mod spline;
pub mod tools;

pub use bvh::{BvhError, BvhOptions, load_bvh, parse_bvh, write_bvh};
/// The f64 vector math of the core (glam's `DVec3` and `DQuat`); the same release as Bevy's.
pub use glam;
pub use glam::{DQuat, DVec3};
pub use gltf_import::{ClipSelector, GltfError, load_gltf_clip, load_gltf_clip_from_bytes};
pub use rotation::{Axis, RotationExt};
pub use skeleton::{Channel, Clip, Joint, ParentFrame, Pose, Skeleton};
pub mod calibration;
pub mod controller;

pub use calibration::{
    Calibration, CalibrationError, CalibrationOptions, Category, DriverSignal, calibrate_reference,
};
pub use controller::{CompiledCalibration, ControlOutput, Controller};
pub use preparation::{calibrate, prepare_reference};
pub use profile::{Profile, ProfileError};
pub use reference::{PrepareOptions, Reference};
