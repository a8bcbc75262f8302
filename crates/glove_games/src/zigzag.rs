//! Zigzag between boxes, then shoot: fire (glove button A, or the fire key) while stopped inside the fire zone;
//! the shot flies level along the character's heading at the target's height and hits or misses.

use crate::game::{
    ActiveLevel, CAPSULE_RADIUS, CharacterInput, CharacterMotion, GameSystems, LevelEntity,
    Obstacle, ObstacleKind, PlayerCharacter, SKIN, Trial, TrialPhase, ground_point, move_character,
    trial_in,
};
use crate::level::GameKind;
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;

/// Zigzag between boxes, then shoot: spawns the target, fires the shot, moves the bullet. The boxes are the
/// level's, spawned by [`crate::game::GamePlugin`].
pub struct ZigzagPlugin;

impl Plugin for ZigzagPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            Update,
            spawn_target
                .in_set(GameSystems::Spawn)
                .run_if(trial_in(TrialPhase::Setup)),
        )
        .add_systems(
            Update,
            move_bullets
                .in_set(GameSystems::Move)
                .after(move_character)
                .ambiguous_with(GameSystems::Move),
        )
        .add_systems(
            Update,
            shoot
                .in_set(GameSystems::Rules)
                .ambiguous_with(GameSystems::Rules)
                .run_if(trial_in(TrialPhase::Running).and_then(is_zigzag)),
        );
    }
}

fn is_zigzag(level: Res<ActiveLevel>) -> bool {
    level.0.game == GameKind::Zigzag
}

fn spawn_target(mut commands: Commands, level: Res<ActiveLevel>) {
    if let Some(t) = level.0.target {
        commands.spawn((
            LevelEntity,
            Name::new("target"),
            Obstacle(ObstacleKind::Target),
            Transform::from_translation(ground_point(t.position, t.height)),
            RigidBody::Fixed,
            Collider::cuboid(t.radius, t.radius, 0.05),
        ));
    }
}

/// A bullet in flight (visual; the hit is decided when it is fired).
#[derive(Component, Debug)]
pub struct Bullet {
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Seconds left to live.
    pub life: f32,
}

/// Fire the shot: decided at once by a ray cast against the level's colliders (the bullet is only shown).
#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn shoot(
    mut commands: Commands,
    context: ReadRapierContext,
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    player: Query<(&Transform, &CharacterInput, &CharacterMotion), With<PlayerCharacter>>,
    obstacles: Query<&Obstacle>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut materials: Option<ResMut<Assets<StandardMaterial>>>,
) {
    let Ok((tf, input, motion)) = player.single() else {
        return;
    };
    if !input.fire || trial.score.hit.is_some() {
        return;
    }
    let (Some(zone), Some(target)) = (level.0.fire_zone, level.0.target) else {
        return;
    };
    let here = Vec2::new(tf.translation.x, tf.translation.z);
    if here.distance(Vec2::new(zone.position.0, zone.position.1)) > zone.radius {
        trial.message = Some("stop inside the circle to shoot".into());
        return;
    }
    let Ok(ctx) = context.single() else { return };
    // The shot flies level at the target's height, along the character's heading.
    let origin = Vec3::new(tf.translation.x, target.height, tf.translation.z)
        + motion.forward() * (CAPSULE_RADIUS + SKIN + 0.05);
    let hit = ctx
        .cast_ray(
            origin,
            motion.forward(),
            100.0,
            true,
            QueryFilter::default().exclude_sensors(),
        )
        .is_some_and(|(e, _)| obstacles.get(e).is_ok_and(|o| o.0 == ObstacleKind::Target));
    trial.score.hit = Some(hit);
    trial.reached_goal = true;
    trial.message = Some(if hit { "hit!".into() } else { "missed".into() });
    let mut bullet = commands.spawn((
        LevelEntity,
        Bullet {
            velocity: motion.forward() * 25.0,
            life: 1.5,
        },
        Transform::from_translation(origin),
    ));
    if let (Some(meshes), Some(materials)) = (meshes.as_mut(), materials.as_mut()) {
        bullet.insert((
            Mesh3d(meshes.add(Sphere::new(0.08))),
            MeshMaterial3d(materials.add(Color::srgb(1.0, 0.9, 0.2))),
        ));
    }
}

/// Move the shown bullets and despawn them at the end of their life.
fn move_bullets(
    mut commands: Commands,
    time: Res<Time>,
    mut q: Query<(Entity, &mut Bullet, &mut Transform)>,
) {
    for (e, mut b, mut tf) in &mut q {
        tf.translation += b.velocity * time.delta_secs();
        b.life -= time.delta_secs();
        if b.life <= 0.0 {
            commands.entity(e).despawn();
        }
    }
}
