//! Force feedback to the gloves that take it: [`GloveForceFeedback`] messages, routed to each glove's source.

use crate::{Glove, GloveForceFeedback, GloveId};
use bevy::prelude::*;
use crossbeam_channel::Sender;
use glove_device::FINGER_COUNT;
use std::collections::HashMap;

/// Where each glove's force feedback goes (filled when a source that takes it is started).
///
/// Reflected for inspectors by name only: its senders are not data.
#[derive(Resource, Default, Reflect)]
#[reflect(Resource, Default)]
pub struct ForceFeedbackSinks {
    #[reflect(ignore)]
    sinks: HashMap<GloveId, Sender<[f32; FINGER_COUNT]>>,
}

impl ForceFeedbackSinks {
    /// Send `id`'s force feedback to `sink` (a source's own channel).
    pub fn add(&mut self, id: GloveId, sink: Sender<[f32; FINGER_COUNT]>) {
        self.sinks.insert(id, sink);
    }

    /// Whether `id` takes force feedback.
    pub fn takes(&self, id: GloveId) -> bool {
        self.sinks.contains_key(&id)
    }
}

/// Hand each message to its glove's source; a full or closed channel drops it (the newest matters).
pub(crate) fn send_force_feedback(
    mut messages: MessageReader<GloveForceFeedback>,
    gloves: Query<&Glove>,
    sinks: Res<ForceFeedbackSinks>,
) {
    for m in messages.read() {
        if let Ok(glove) = gloves.get(m.entity)
            && let Some(sink) = sinks.sinks.get(&glove.id)
        {
            let _ = sink.try_send(m.forces);
        }
    }
}
