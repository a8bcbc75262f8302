//! Hop over obstacles: bars that rise from the ground as the character comes near and blocks that bounce, each
//! counted as cleared when the character is past it without touching it, and the track's finish line. The
//! bots' hopping is [`crate::bots`]; the hop itself (the feet following the hand) is the character's motion in
//! [`crate::game`].

use crate::game::{
    ActiveLevel, CAPSULE_RADIUS, GameSystems, LevelEntity, Obstacle, ObstacleKind, ObstacleTouched,
    PlayerCharacter, Trial, TrialPhase, ground_point, heading_vector, move_character,
    reach_goal_circle, rules_apply, trial_in,
};
use crate::level::GameKind;
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;

/// Hop over obstacles: spawns the level's bars and bouncers, moves them, and counts them cleared.
pub struct HopPlugin;

impl Plugin for HopPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<HopProgress>()
            .add_systems(
                Update,
                spawn_hop_obstacles
                    .in_set(GameSystems::Spawn)
                    .run_if(trial_in(TrialPhase::Setup)),
            )
            .add_systems(
                Update,
                move_hop_obstacles
                    .in_set(GameSystems::Move)
                    .after(move_character)
                    .ambiguous_with(GameSystems::Move),
            )
            .add_systems(
                Update,
                (
                    record_touches,
                    (pass_obstacles, reach_goal_circle)
                        .chain()
                        .run_if(rules_apply.and_then(is_hop)),
                )
                    .chain()
                    .in_set(GameSystems::Rules)
                    .ambiguous_with(GameSystems::Rules),
            );
    }
}

/// The hop track's obstacles: which were touched and which passed (bars `i`, then bouncers
/// `bars.len() + i`, as [`crate::level::Level::hop_obstacles`] lists them).
#[derive(Resource, Debug, Default, Clone, PartialEq)]
pub struct HopProgress {
    /// Touched at least once.
    pub touched: Vec<bool>,
    /// The character is past it.
    pub passed: Vec<bool>,
}

impl HopProgress {
    /// Obstacles passed without touching them.
    pub fn cleared(&self) -> u32 {
        self.passed
            .iter()
            .zip(&self.touched)
            .filter(|(p, t)| **p && !**t)
            .count() as u32
    }
}

fn is_hop(level: Res<ActiveLevel>) -> bool {
    level.0.game == GameKind::Hop
}

/// A rising bar's state.
#[derive(Component, Debug, Default)]
pub struct RisingBar {
    /// Index into the level's bars.
    pub index: usize,
    /// Seconds it has been rising.
    pub rising_for: f32,
}

/// Height of a bouncer's centre at trial time `t`.
pub fn bouncer_height(b: &crate::level::Bouncer, t: f32) -> f32 {
    let phase = std::f32::consts::PI * t / b.period;
    b.lift * phase.sin().abs() + 0.5 * b.size
}

/// Height of a bar's centre after rising for `rising_for` seconds (it starts fully underground).
pub fn bar_height(b: &crate::level::Bar, rising_for: f32) -> f32 {
    let f = (rising_for / b.rise_time).clamp(0.0, 1.0);
    let hidden = -0.5 * b.height - 0.15;
    hidden + f * (0.5 * b.height - hidden)
}

/// Obstacles other than the bars (which have their own query) and the player.
type OtherObstacles = (Without<PlayerCharacter>, Without<RisingBar>);

fn spawn_hop_obstacles(
    mut commands: Commands,
    level: Res<ActiveLevel>,
    mut progress: ResMut<HopProgress>,
    mut trial: ResMut<Trial>,
) {
    let level = &level.0;
    for (i, b) in level.bars.iter().enumerate() {
        commands.spawn((
            LevelEntity,
            Name::new("bar"),
            Obstacle(ObstacleKind::Bar(i)),
            RisingBar {
                index: i,
                rising_for: 0.0,
            },
            Transform::from_translation(ground_point(b.position, bar_height(b, 0.0))),
            RigidBody::KinematicPositionBased,
            Collider::cuboid(0.5 * b.width, 0.5 * b.height, 0.08),
        ));
    }
    for (i, b) in level.bouncers.iter().enumerate() {
        commands.spawn((
            LevelEntity,
            Name::new("bouncer"),
            Obstacle(ObstacleKind::Bouncer(i)),
            Transform::from_translation(ground_point(b.position, bouncer_height(b, 0.0))),
            RigidBody::KinematicPositionBased,
            Collider::cuboid(0.5 * b.size, 0.5 * b.size, 0.5 * b.size),
        ));
    }
    let n = level.hop_obstacles().count();
    *progress = HopProgress {
        touched: vec![false; n],
        passed: vec![false; n],
    };
    trial.score.obstacles_total = n as u32;
    trial.score.obstacles_cleared = 0;
}

/// A touched bar or bouncer is not cleared.
fn record_touches(
    mut touched: MessageReader<ObstacleTouched>,
    level: Res<ActiveLevel>,
    mut progress: ResMut<HopProgress>,
    mut trial: ResMut<Trial>,
) {
    let n_bars = level.0.bars.len();
    for t in touched.read() {
        let index = match t.kind {
            ObstacleKind::Bar(i) => i,
            ObstacleKind::Bouncer(i) => n_bars + i,
            _ => continue,
        };
        if let Some(seen) = progress.touched.get_mut(index) {
            *seen = true;
        }
        trial.score.obstacles_cleared = progress.cleared();
    }
}

/// Raise each bar once the character is within its rise distance, and bounce the bouncers on the trial's
/// clock.
fn move_hop_obstacles(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    trial: Res<Trial>,
    player: Query<&Transform, (With<PlayerCharacter>, Without<Obstacle>)>,
    mut bars: Query<(&mut RisingBar, &mut Transform), Without<PlayerCharacter>>,
    mut obstacles: Query<(&Obstacle, &mut Transform), OtherObstacles>,
) {
    let running = trial.phase == TrialPhase::Running;
    let Ok(p) = player.single() else { return };
    for (mut bar, mut tf) in &mut bars {
        let b = &level.0.bars[bar.index];
        let d = Vec2::new(
            p.translation.x - b.position.0,
            p.translation.z - b.position.1,
        )
        .length();
        if running && (bar.rising_for > 0.0 || d <= b.rise_distance) {
            bar.rising_for += time.delta_secs();
        }
        tf.translation.y = bar_height(b, bar.rising_for);
    }
    for (o, mut tf) in &mut obstacles {
        if let ObstacleKind::Bouncer(i) = o.0 {
            tf.translation.y = bouncer_height(&level.0.bouncers[i], trial.time);
        }
    }
}

/// Hop obstacles count as passed once the character is past them along the track's direction.
fn pass_obstacles(
    level: Res<ActiveLevel>,
    mut progress: ResMut<HopProgress>,
    mut trial: ResMut<Trial>,
    character: Query<&Transform, With<PlayerCharacter>>,
) {
    let Ok(tf) = character.single() else { return };
    let level = &level.0;
    let track = heading_vector(level.start.heading.to_radians());
    for (p, passed) in level.hop_obstacles().zip(progress.passed.iter_mut()) {
        let ahead = (Vec3::new(tf.translation.x - p.0, 0.0, tf.translation.z - p.1)).dot(track);
        if ahead > CAPSULE_RADIUS + 0.3 {
            *passed = true;
        }
    }
    trial.score.obstacles_cleared = progress.cleared();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_rise_from_underground_and_bouncers_stay_on_or_above_the_ground() {
        let bar = crate::level::Bar {
            position: (0.0, 0.0),
            width: 3.0,
            height: 0.4,
            rise_distance: 5.0,
            rise_time: 0.5,
        };
        assert!(
            bar_height(&bar, 0.0) + 0.2 < -0.1,
            "hidden bar top below the ground"
        );
        assert!((bar_height(&bar, 10.0) - 0.2).abs() < 1e-6);
        let b = crate::level::Bouncer {
            position: (0.0, 0.0),
            size: 0.4,
            lift: 0.2,
            period: 1.0,
        };
        for i in 0..100 {
            let h = bouncer_height(&b, i as f32 * 0.037);
            assert!((0.2..=0.4 + 1e-6).contains(&h), "{h}");
        }
    }
}
