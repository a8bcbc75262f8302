//! Helpers for game developers' tests: connect a mock glove, push samples, press buttons — the same
//! [`RawGloveEvent`]s a real source writes, so the whole processing path runs.
//!
//! ```
//! # use bevy::prelude::*;
//! # use glove_input::{prelude::*, mock};
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, GloveInputPlugin::empty()));
//! mock::connect(app.world_mut(), 0);
//! mock::push_bends(app.world_mut(), 0, [0.0, 0.9, 0.1, 0.5, 0.5]);
//! app.update();
//! let entity = mock::entity(app.world(), 0).unwrap();
//! assert!(app.world().get::<GloveState>(entity).unwrap().sample.bend(Finger::Index) > 0.5);
//! ```

use crate::{GloveId, GloveRegistry, GloveSource, RawGloveEvent};
use bevy::ecs::message::Messages;
use bevy::prelude::*;
use glove_device::{Buttons, FINGER_COUNT, GloveSample};

/// The id of mock glove `slot`.
pub fn id(slot: u32) -> GloveId {
    GloveId {
        source: GloveSource::Mock,
        slot,
    }
}

fn write(world: &mut World, event: RawGloveEvent) {
    world.resource_mut::<Messages<RawGloveEvent>>().write(event);
}

/// Connect mock glove `slot` (takes effect at the next update).
pub fn connect(world: &mut World, slot: u32) {
    write(
        world,
        RawGloveEvent::Connected {
            id: id(slot),
            description: "mock".into(),
        },
    );
}

/// Disconnect mock glove `slot`.
pub fn disconnect(world: &mut World, slot: u32, reason: &str) {
    write(
        world,
        RawGloveEvent::Disconnected {
            id: id(slot),
            reason: reason.into(),
        },
    );
}

/// Push a whole sample for mock glove `slot`.
pub fn push_sample(world: &mut World, slot: u32, sample: GloveSample) {
    write(
        world,
        RawGloveEvent::Sample {
            id: id(slot),
            sample,
        },
    );
}

/// Push normalized bends (thumb first), timestamped with the world's elapsed time.
pub fn push_bends(world: &mut World, slot: u32, bends: [f32; FINGER_COUNT]) {
    let t = world
        .get_resource::<Time>()
        .map_or(0.0, |t| t.elapsed_secs_f64());
    push_sample(world, slot, GloveSample::from_bends(t, bends));
}

/// Push a sample with `mask` pressed (and the given bends).
pub fn press_buttons(world: &mut World, slot: u32, bends: [f32; FINGER_COUNT], mask: u8) {
    let t = world
        .get_resource::<Time>()
        .map_or(0.0, |t| t.elapsed_secs_f64());
    let mut s = GloveSample::from_bends(t, bends);
    s.buttons = Buttons(mask);
    push_sample(world, slot, s);
}

/// The entity of mock glove `slot`, once it has connected.
pub fn entity(world: &World, slot: u32) -> Option<Entity> {
    world.resource::<GloveRegistry>().entity(id(slot))
}
