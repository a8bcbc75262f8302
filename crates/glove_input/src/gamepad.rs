//! Gamepad triggers as fingers (feature `gamepad`): the left trigger bends the index finger, the right trigger
//! the middle finger, so alternating them walks; the left stick turns the wrist; South (A) is glove button A.

use crate::{GloveId, GloveSource, RawGloveEvent};
use bevy::input::gamepad::{Gamepad, GamepadAxis, GamepadButton};
use bevy::prelude::*;
use glove_device::{Buttons, Finger, GloveSample, Orientation, WristPose};

/// Wrist yaw rate at full stick, degrees per second.
const YAW_RATE: f32 = 120.0;

pub(crate) fn gamepad_gloves(
    time: Res<Time>,
    pads: Query<(Entity, &Gamepad)>,
    mut yaw: Local<std::collections::HashMap<Entity, f32>>,
    mut raw: MessageWriter<RawGloveEvent>,
) {
    for (i, (entity, pad)) in pads.iter().enumerate() {
        let id = GloveId {
            source: GloveSource::Gamepad,
            slot: i as u32,
        };
        let y = yaw.entry(entity).or_insert_with(|| {
            raw.write(RawGloveEvent::Connected {
                id,
                description: "gamepad".into(),
            });
            0.0
        });
        let stick = pad.get(GamepadAxis::LeftStickX).unwrap_or(0.0);
        *y = glove_device::angle::wrap_degrees(f64::from(*y - stick * YAW_RATE * time.delta_secs()))
            as f32;
        let mut bends = [0.5, 0.2, 0.2, 0.8, 0.8];
        bends[Finger::Index.index()] =
            0.2 + 0.65 * pad.get(GamepadButton::LeftTrigger2).unwrap_or(0.0);
        bends[Finger::Middle.index()] =
            0.2 + 0.65 * pad.get(GamepadButton::RightTrigger2).unwrap_or(0.0);
        let mut sample = GloveSample::from_bends(time.elapsed_secs_f64(), bends);
        sample.wrist = Some(WristPose {
            position: [0.0, 0.0, 0.35],
            orientation: Some(Orientation {
                yaw: *y,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        if pad.pressed(GamepadButton::South) {
            sample.buttons = Buttons(Buttons::A);
        }
        raw.write(RawGloveEvent::Sample { id, sample });
    }
}
