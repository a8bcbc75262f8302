//! Collision counting: the character is driven into a wall a known number of times, through keyboard mode's
//! keys, and the count must match exactly, also over a long run.

use bevy::ecs::message::Messages;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use glove_games::character::CharacterKind;
use glove_games::game::{ContactSkin, Trial, TrialInfo, TrialPhase};
use glove_games::headless::headless_app;
use glove_games::level::Level;
use glove_games::setup::{ControlMode, PlayerSetup};

const ARENA: &str = r#"(
    version: 1,
    name: "wall test",
    game: Maze,
    ground: (10.0, 10.0),
    start: (position: (0.0, 0.0), heading: 0.0),
    goal: Some((position: (-9.0, -9.0), radius: 0.5)),
    walls: [(from: (-6.0, 3.0), to: (6.0, 3.0), height: 1.5)],
    bot_path: [(0.0, 1.0)],
    time_limit: 100000.0,
)"#;

fn hold(app: &mut App, keys: &[KeyCode], seconds: f32) {
    {
        let mut input = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        input.release_all();
        for k in keys {
            input.press(*k);
        }
    }
    for _ in 0..(seconds * 60.0).round() as u32 {
        app.update();
    }
}

fn arena_app() -> App {
    let level = Level::parse(ARENA, "arena").unwrap();
    let setup = PlayerSetup::new(ControlMode::Keyboard, CharacterKind::Robot).unwrap();
    let mut app = headless_app(level, setup, TrialInfo::default());
    app.insert_resource(ButtonInput::<KeyCode>::default());
    app.update();
    app.update();
    assert_eq!(app.world().resource::<Trial>().phase, TrialPhase::Running);
    app
}

/// One approach: run into the wall and push against it, stop, turn round, walk away, stop, turn back.
fn bump(app: &mut App) {
    hold(app, &[KeyCode::ArrowUp], 2.6);
    hold(app, &[KeyCode::ArrowDown], 1.0);
    hold(app, &[KeyCode::ArrowLeft], 2.0);
    hold(app, &[KeyCode::ArrowUp], 1.0);
    hold(app, &[KeyCode::ArrowDown], 1.0);
    hold(app, &[KeyCode::ArrowLeft], 2.0);
}

fn collisions(app: &App) -> u32 {
    app.world().resource::<Trial>().collisions
}

#[test]
fn each_run_into_a_wall_counts_once() {
    let mut app = arena_app();
    for n in 1..=5 {
        bump(&mut app);
        assert_eq!(collisions(&app), n, "after {n} approaches");
        // It slid to a stop at the wall and did not pass through it.
        let max_z = app
            .world()
            .resource::<Trial>()
            .path
            .iter()
            .map(|p| p.z)
            .fold(f32::MIN, f32::max);
        assert!(
            max_z < 3.0 - 0.15 - 0.29,
            "passed into the wall: z = {max_z}"
        );
    }
    // Standing still far from everything counts nothing more.
    hold(&mut app, &[], 3.0);
    assert_eq!(collisions(&app), 5);
}

#[test]
fn counts_neither_double_nor_leak_over_a_long_run() {
    let mut app = arena_app();
    // Rapier's own collision events on the skin too, to watch its buffer.
    let skin = app
        .world_mut()
        .query_filtered::<Entity, With<ContactSkin>>()
        .single(app.world())
        .unwrap();
    app.world_mut()
        .entity_mut(skin)
        .insert(ActiveEvents::COLLISION_EVENTS);
    let mut most = 0;
    for n in 1..=30 {
        bump(&mut app);
        assert_eq!(collisions(&app), n);
        most = most.max(app.world().resource::<Messages<CollisionEvent>>().len());
    }
    // Two frames of events at most (Bevy's double buffer), not the whole run's.
    assert!(most <= 8, "rapier's event buffer grew to {most}");
}

/// The upstream problem the games work around: bevy_rapier 0.36 inserts `Messages<CollisionEvent>` as a plain
/// resource, so without a registered message nothing ever clears it.
#[test]
fn bevy_rapier_alone_never_clears_its_collision_events() {
    fn app(register_first: bool) -> App {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, TransformPlugin))
            .insert_resource(TimeUpdateStrategy::ManualDuration(
                std::time::Duration::from_secs_f64(1.0 / 60.0),
            ));
        if register_first {
            app.add_message::<CollisionEvent>();
        }
        app.add_plugins(RapierPhysicsPlugin::<NoUserData>::default());
        app.world_mut().spawn((
            Transform::default(),
            RigidBody::Fixed,
            Collider::cuboid(0.5, 0.5, 0.5),
        ));
        app.world_mut().spawn((
            Transform::from_xyz(3.0, 0.0, 0.0),
            RigidBody::KinematicPositionBased,
            Collider::ball(0.3),
            Sensor,
            ActiveEvents::COLLISION_EVENTS,
            ActiveCollisionTypes::all(),
        ));
        app.finish();
        app.cleanup();
        app
    }
    let run = |mut app: App| {
        for i in 0..1200 {
            let x = if (i / 30) % 2 == 0 { 0.0 } else { 3.0 };
            let mut q = app
                .world_mut()
                .query_filtered::<&mut Transform, With<Sensor>>();
            for mut t in q.iter_mut(app.world_mut()) {
                t.translation.x = x;
            }
            app.update();
        }
        app.world().resource::<Messages<CollisionEvent>>().len()
    };
    let leaked = run(app(false));
    let kept = run(app(true));
    assert!(
        leaked >= 30,
        "expected the upstream buffer to grow: {leaked}"
    );
    assert!(kept <= 4, "registered first, the buffer is cleared: {kept}");
}

/// The zigzag's shot: refused outside the circle, a miss when aimed away from the target, a hit when aimed at
/// it.
#[test]
fn shots_fire_only_from_the_circle_and_hit_only_what_they_aim_at() {
    let zigzag = Level::load(glove_games::level::GameKind::Zigzag.default_level()).unwrap();
    let zone = zigzag.fire_zone.unwrap().position;
    let shoot_from = |position: (f32, f32), heading: f32| {
        let mut level = zigzag.clone();
        level.start = glove_games::level::Start { position, heading };
        let setup = PlayerSetup::new(ControlMode::Keyboard, CharacterKind::Robot).unwrap();
        let mut app = headless_app(level, setup, TrialInfo::default());
        app.insert_resource(ButtonInput::<KeyCode>::default());
        for _ in 0..3 {
            app.update();
        }
        app.world_mut()
            .resource_mut::<ButtonInput<KeyCode>>()
            .press(KeyCode::Enter);
        app.update();
        let trial = app.world().resource::<Trial>();
        (trial.score.hit, trial.message.clone(), trial.phase)
    };
    let (shot, message, phase) = shoot_from((0.0, -15.0), 0.0);
    assert_eq!(shot, None);
    assert_eq!(phase, TrialPhase::Running);
    assert!(message.unwrap().contains("inside the circle"));
    let (shot, _, phase) = shoot_from(zone, 90.0);
    assert_eq!(shot, Some(false), "aimed along +x, away from the target");
    assert_eq!(phase, TrialPhase::Finished);
    let (shot, _, _) = shoot_from(zone, 0.0);
    assert_eq!(shot, Some(true), "aimed straight at the target");
}
