//! Force feedback on a collision: a glove that has it (a serial glove's servos) holds every finger for a
//! moment when the character touches an obstacle, then lets go.

use crate::game::{GameSystems, ObstacleTouched};
use crate::setup::PlayerSetup;
use bevy::prelude::*;
use glove_input::{Glove, GloveConnected, GloveForceFeedback};

/// How long the fingers are held at a collision, seconds.
pub const HOLD_SECONDS: f32 = 0.15;
/// How hard, 0..=1.
pub const HOLD_FORCE: f32 = 0.8;

/// Adds collision feedback.
pub struct CollisionFeedbackPlugin;

impl Plugin for CollisionFeedbackPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<FeedbackHold>()
            .add_systems(Update, hold_on_collision.after(GameSystems::Score));
    }
}

/// Seconds left of the current hold (0: free).
#[derive(Resource, Default, Debug)]
pub struct FeedbackHold(pub f32);

fn hold_on_collision(
    time: Res<Time>,
    setup: Option<Res<PlayerSetup>>,
    mut touched: MessageReader<ObstacleTouched>,
    mut hold: ResMut<FeedbackHold>,
    gloves: Query<(Entity, &Glove), With<GloveConnected>>,
    mut feedback: MessageWriter<GloveForceFeedback>,
) {
    let hit = touched.read().count() > 0;
    if !setup.is_some_and(|s| s.mode.uses_glove()) {
        return;
    }
    let was = hold.0;
    if hit {
        hold.0 = HOLD_SECONDS;
    } else {
        hold.0 = (hold.0 - time.delta_secs()).max(0.0);
    }
    let force = match (hit, was > 0.0 && hold.0 == 0.0) {
        (true, _) if was == 0.0 => HOLD_FORCE,
        (_, true) => 0.0,
        _ => return,
    };
    for (entity, glove) in &gloves {
        if glove.id.source.has_force_feedback() {
            feedback.write(GloveForceFeedback {
                entity,
                forces: [force; glove_device::FINGER_COUNT],
            });
        }
    }
}
