//! The maze: the trial ends when the character reaches the goal circle.

use crate::game::{ActiveLevel, GameSystems, reach_goal_circle, rules_apply};
use crate::level::GameKind;
use bevy::prelude::*;

/// The maze: its goal ends the trial. Its walls are the level's, spawned by [`crate::game::GamePlugin`].
pub struct MazePlugin;

impl Plugin for MazePlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            Update,
            reach_goal_circle
                .run_if(rules_apply.and_then(is_maze))
                .in_set(GameSystems::Rules)
                .ambiguous_with(GameSystems::Rules),
        );
    }
}

fn is_maze(level: Res<ActiveLevel>) -> bool {
    level.0.game == GameKind::Maze
}
