//! The maze (and the hop track's finish line): the trial ends when the character reaches the goal circle.

use crate::game::{ActiveLevel, Player, Trial};
use crate::level::GameKind;
use bevy::prelude::*;

/// The goal is reached when the character is inside its circle.
pub(crate) fn reach_goal(
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    player: Query<&Transform, With<Player>>,
) {
    let Ok(tf) = player.single() else { return };
    let level = &level.0;
    let here = Vec2::new(tf.translation.x, tf.translation.z);
    if matches!(level.game, GameKind::Maze | GameKind::Hop)
        && let Some(goal) = level.goal
        && here.distance(Vec2::new(goal.position.0, goal.position.1)) <= goal.radius
    {
        trial.reached_goal = true;
    }
}
