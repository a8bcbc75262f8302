//! The games' simulation, shared by the windowed games and the headless runs: the level's rapier colliders,
//! the character on rapier's kinematic character controller, moving obstacles, collision counting, shooting,
//! and the trial's clock and result.
//!
//! Nothing here draws: [`crate::play`] adds meshes, a camera and the HUD when there is a window.
//!
//! # Collision counting
//!
//! The character carries a *contact skin*: a sensor capsule [`SKIN`] metres larger than its body. One collision
//! is counted at each **onset** of overlap between the skin and a wall, box, bar, bouncer or the target. A
//! contact that persists (sliding along a wall) counts once. A contact ends when the skin has been clear of
//! that obstacle for [`CONTACT_RELEASE`] seconds; touching it again after that is a new collision. Touching two
//! obstacles at once (a corner) is two collisions. The ground never counts, and nothing counts before the trial
//! starts or after it ends. Overlaps are read from rapier's narrow phase each frame, not from its
//! `CollisionEvent` buffer (see `docs/games.md`).

use crate::level::{GameKind, Level};
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Radius of the character's capsule, metres.
pub const CAPSULE_RADIUS: f32 = 0.3;
/// Half length of the capsule's cylinder, metres.
pub const CAPSULE_HALF: f32 = 0.55;
/// Height of the capsule's centre when standing on the ground.
pub const CENTER_HEIGHT: f32 = CAPSULE_HALF + CAPSULE_RADIUS;
/// How much larger than the body the contact skin is, metres.
pub const SKIN: f32 = 0.03;
/// Seconds an obstacle must be clear of the skin before touching it again counts again.
pub const CONTACT_RELEASE: f32 = 0.1;
/// The fastest the character moves, m/s.
pub const MAX_SPEED: f32 = 4.0;
/// Acceleration towards the commanded speed, m/s².
pub const ACCELERATION: f32 = 6.0;
/// Fastest rise while hopping, m/s.
pub const RISE_SPEED: f32 = 4.5;
/// Gravity, m/s².
pub const GRAVITY: f32 = 9.81;

/// The games' system sets in `Update`, chained after puppetry's control.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GameSystems {
    /// Spawn the level when a trial is set up.
    Spawn,
    /// Turn the player's input (glove, keyboard, bot) into [`CharacterInput`].
    Input,
    /// Move the character and the obstacles.
    Move,
    /// Goals, shots, time limits, the path.
    Score,
}

/// The level being played.
#[derive(Resource, Clone, Debug)]
pub struct ActiveLevel(pub Level);

/// The player's character (the capsule that rapier moves).
#[derive(Component, Debug)]
pub struct Player;

/// What the player asks of the character this frame.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct CharacterInput {
    /// Forward speed, m/s.
    pub speed: f32,
    /// Turn rate, rad/s (positive turns left).
    pub turn_rate: f32,
    /// How high the character's feet should be off the ground, metres (0: on the ground).
    pub hop_height: f32,
    /// Fire a shot this frame.
    pub fire: bool,
}

/// The character's motion state.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct CharacterMotion {
    /// Heading, radians (0 faces +z, positive turns left).
    pub heading: f32,
    /// Forward speed, m/s.
    pub speed: f32,
    /// Vertical speed, m/s.
    pub vertical: f32,
    /// Height of the feet above the ground, metres.
    pub lift: f32,
}

impl CharacterMotion {
    /// The unit forward vector on the ground.
    pub fn forward(&self) -> Vec3 {
        heading_vector(self.heading)
    }
}

/// Unit vector on the ground for a heading (0 faces +z, positive turns left).
pub fn heading_vector(heading: f32) -> Vec3 {
    Vec3::new(heading.sin(), 0.0, heading.cos())
}

/// The sensor that counts collisions (a child of the [`Player`]).
#[derive(Component, Debug)]
pub struct ContactSkin;

/// What an obstacle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObstacleKind {
    /// A wall.
    Wall,
    /// A box.
    Box,
    /// A rising bar (index into the level's bars).
    Bar(usize),
    /// A bouncing block (index into the level's bouncers).
    Bouncer(usize),
    /// The target.
    Target,
}

/// Marks colliders whose touch counts as a collision.
#[derive(Component, Clone, Copy, Debug)]
pub struct Obstacle(pub ObstacleKind);

/// Everything spawned for one trial (despawned by [`reset_trial`]).
#[derive(Component, Debug)]
pub struct LevelEntity;

/// A rising bar's state.
#[derive(Component, Debug, Default)]
pub struct RisingBar {
    /// Index into the level's bars.
    pub index: usize,
    /// Seconds it has been rising.
    pub rising_for: f32,
}

/// A bullet in flight (visual; the hit is decided when it is fired).
#[derive(Component, Debug)]
pub struct Bullet {
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Seconds left to live.
    pub life: f32,
}

/// Where a trial is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TrialPhase {
    /// The level is to be spawned.
    #[default]
    Setup,
    /// Spawned; waiting for the input to be ready (a glove's calibration, a countdown).
    Waiting,
    /// The clock runs.
    Running,
    /// Over; [`Trial::result`] holds the outcome.
    Finished,
}

/// One point of the character's path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// Trial time, seconds.
    pub time: f32,
    /// Position x, metres.
    pub x: f32,
    /// Height of the feet, metres.
    pub lift: f32,
    /// Position z, metres.
    pub z: f32,
    /// Heading, degrees.
    pub heading: f32,
    /// Speed, m/s.
    pub speed: f32,
}

/// Who plays, with what: copied into the result.
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialInfo {
    /// Input name (`glove`, `keyboard`, `glove-bot`, `keyboard-bot`, `replay`).
    pub input: String,
    /// Seed of the bots.
    pub seed: u64,
    /// Participant id (evaluation sessions).
    pub participant: String,
    /// Condition (`glove` or `keyboard`, evaluation sessions).
    pub condition: String,
    /// Trial number within the condition (1-based; 0 for practice and free play).
    pub trial: u32,
    /// A practice trial: no time limit, not recorded.
    pub practice: bool,
}

/// The outcome of one trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// `hop`, `zigzag` or `maze`.
    pub game: String,
    /// The level's name.
    pub level: String,
    /// Input name.
    pub input: String,
    /// Bot seed.
    pub seed: u64,
    /// Participant id.
    pub participant: String,
    /// Condition.
    pub condition: String,
    /// Trial number.
    pub trial: u32,
    /// Seconds from the start to the goal (or the shot, or the time limit).
    pub time_s: f64,
    /// Collision onsets (see the module docs).
    pub collisions: u32,
    /// The maze's goal or the hop track's finish was reached; for zigzag, a shot was fired from the zone.
    pub reached_goal: bool,
    /// Hop: bars and bouncers passed without touching them.
    pub obstacles_cleared: u32,
    /// Hop: bars and bouncers in the level.
    pub obstacles_total: u32,
    /// Zigzag: whether the shot hit the target (`None` when no shot was fired).
    pub hit: Option<bool>,
    /// The time limit ended the trial.
    pub timed_out: bool,
    /// Frames simulated while the clock ran.
    pub frames: u64,
}

/// The running trial.
#[derive(Resource, Debug, Default)]
pub struct Trial {
    /// Phase.
    pub phase: TrialPhase,
    /// Seconds since the start.
    pub time: f32,
    /// Frames since the start.
    pub frames: u64,
    /// Collision onsets.
    pub collisions: u32,
    /// Obstacles in contact now, with the trial time they were last seen overlapping.
    pub contacts: BTreeMap<Entity, f32>,
    /// Hop obstacles touched (bars `i`, bouncers `bars.len() + i`).
    pub touched: Vec<bool>,
    /// Hop obstacles passed.
    pub passed: Vec<bool>,
    /// The zigzag shot: hit or miss.
    pub shot: Option<bool>,
    /// Goal reached.
    pub reached_goal: bool,
    /// Ended by the time limit.
    pub timed_out: bool,
    /// The character's path, one point per frame while running.
    pub path: Vec<PathPoint>,
    /// A hint for the HUD (e.g. "stop inside the circle to shoot").
    pub message: Option<String>,
    /// The glove stopped sending (unplugged, out of range): the clock and the character wait for it.
    pub input_lost: bool,
    /// The result once finished.
    pub result: Option<TrialResult>,
}

impl Trial {
    /// Obstacles passed without touching them.
    pub fn cleared(&self) -> u32 {
        self.passed
            .iter()
            .zip(&self.touched)
            .filter(|(p, t)| **p && !**t)
            .count() as u32
    }
}

/// Written once when a trial ends.
#[derive(Message, Clone, Debug)]
pub struct TrialFinished(pub TrialResult);

/// Adds the games' simulation (and rapier, if it is not there yet) for one level.
pub struct GamePlugin {
    /// The level to play first.
    pub level: Level,
}

impl Plugin for GamePlugin {
    fn build(&self, app: &mut App) {
        // bevy_rapier 0.36 inserts its CollisionEvent buffer with `insert_resource`, so nothing would ever clear
        // it. Registering the message first gives it Bevy's per-frame update (rapier's insert then only
        // replaces the empty buffer).
        app.add_message::<CollisionEvent>()
            .add_message::<ContactForceEvent>();
        if !app.is_plugin_added::<RapierPhysicsPlugin<NoUserData>>() {
            app.add_plugins(RapierPhysicsPlugin::<NoUserData>::default());
        }
        app.insert_resource(ActiveLevel(self.level.clone()))
            .init_resource::<Trial>()
            .init_resource::<TrialInfo>()
            .add_message::<TrialFinished>()
            .configure_sets(
                Update,
                (
                    GameSystems::Spawn,
                    GameSystems::Input,
                    GameSystems::Move,
                    GameSystems::Score,
                )
                    .chain()
                    .after(puppetry::PuppetrySystems::Control),
            )
            .add_systems(Update, spawn_level.in_set(GameSystems::Spawn))
            .add_systems(
                Update,
                (move_character, move_obstacles, move_bullets).in_set(GameSystems::Move),
            )
            .add_systems(
                Update,
                (shoot, score, finish).chain().in_set(GameSystems::Score),
            )
            .add_systems(PostUpdate, count_collisions.after(PhysicsSet::Writeback));
    }
}

/// Despawn the trial's entities and set up a new trial of `level` (spawned in the next `Update`).
pub fn reset_trial(world: &mut World, level: Level, info: TrialInfo) {
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<LevelEntity>>()
        .iter(world)
        .collect();
    for e in old {
        if let Ok(ec) = world.get_entity_mut(e) {
            ec.despawn();
        }
    }
    world.insert_resource(ActiveLevel(level));
    world.insert_resource(Trial::default());
    world.insert_resource(info);
}

/// Ground position `(x, z)` as a 3D point at height `y`.
pub fn ground_point(p: (f32, f32), y: f32) -> Vec3 {
    Vec3::new(p.0, y, p.1)
}

/// The colliders of a wall: centre, half extents and rotation about y.
pub fn wall_box(w: &crate::level::Wall) -> (Vec3, Vec3, Quat) {
    let a = Vec2::new(w.from.0, w.from.1);
    let b = Vec2::new(w.to.0, w.to.1);
    let d = b - a;
    let len = d.length();
    let mid = (a + b) * 0.5;
    // Extend by half the thickness so corners close.
    let half = Vec3::new(0.5 * w.thickness, 0.5 * w.height, 0.5 * (len + w.thickness));
    let rot = Quat::from_rotation_y(d.x.atan2(d.y));
    (Vec3::new(mid.x, 0.5 * w.height, mid.y), half, rot)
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

fn spawn_level(mut commands: Commands, level: Res<ActiveLevel>, mut trial: ResMut<Trial>) {
    if trial.phase != TrialPhase::Setup {
        return;
    }
    let level = &level.0;
    let (gx, gz) = level.ground;
    commands.spawn((
        LevelEntity,
        Name::new("ground"),
        Transform::from_xyz(0.0, -0.1, 0.0),
        RigidBody::Fixed,
        Collider::cuboid(gx, 0.1, gz),
    ));
    for w in &level.walls {
        let (c, half, rot) = wall_box(w);
        commands.spawn((
            LevelEntity,
            Name::new("wall"),
            Obstacle(ObstacleKind::Wall),
            Transform::from_translation(c).with_rotation(rot),
            RigidBody::Fixed,
            Collider::cuboid(half.x, half.y, half.z),
        ));
    }
    for b in &level.boxes {
        commands.spawn((
            LevelEntity,
            Name::new("box"),
            Obstacle(ObstacleKind::Box),
            Transform::from_translation(ground_point(b.center, 0.5 * b.height)),
            RigidBody::Fixed,
            Collider::cuboid(0.5 * b.size.0, 0.5 * b.height, 0.5 * b.size.1),
        ));
    }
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
    if let Some(t) = level.target {
        commands.spawn((
            LevelEntity,
            Name::new("target"),
            Obstacle(ObstacleKind::Target),
            Transform::from_translation(ground_point(t.position, t.height)),
            RigidBody::Fixed,
            Collider::cuboid(t.radius, t.radius, 0.05),
        ));
    }
    let heading = level.start.heading.to_radians();
    commands
        .spawn((
            LevelEntity,
            Player,
            Name::new("player"),
            CharacterInput::default(),
            CharacterMotion {
                heading,
                ..Default::default()
            },
            Transform::from_translation(ground_point(level.start.position, CENTER_HEIGHT))
                .with_rotation(Quat::from_rotation_y(heading)),
            Visibility::default(),
            RigidBody::KinematicPositionBased,
            Collider::capsule_y(CAPSULE_HALF, CAPSULE_RADIUS),
            KinematicCharacterController {
                snap_to_ground: Some(CharacterLength::Absolute(0.05)),
                offset: CharacterLength::Absolute(0.01),
                ..Default::default()
            },
        ))
        .with_child((
            ContactSkin,
            Transform::default(),
            Collider::capsule_y(CAPSULE_HALF, CAPSULE_RADIUS + SKIN),
            Sensor,
            ActiveCollisionTypes::all(),
        ));
    let n = level.hop_obstacles().count();
    trial.touched = vec![false; n];
    trial.passed = vec![false; n];
    trial.phase = TrialPhase::Waiting;
}

/// What `move_character` reads and writes on the player.
type CharacterParts = (
    &'static CharacterInput,
    &'static mut CharacterMotion,
    &'static mut KinematicCharacterController,
    Option<&'static KinematicCharacterControllerOutput>,
    &'static mut Transform,
);

/// Obstacles other than the bars (which have their own query) and the player.
type OtherObstacles = (Without<Player>, Without<RisingBar>);

fn move_character(time: Res<Time>, trial: Res<Trial>, mut q: Query<CharacterParts, With<Player>>) {
    let dt = time.delta_secs();
    for (input, mut m, mut kcc, out, mut tf) in &mut q {
        m.lift = (tf.translation.y - CENTER_HEIGHT).max(0.0);
        let grounded = out.is_none_or(|o| o.grounded) && m.lift < 0.02;
        let running = trial.phase == TrialPhase::Running && !trial.input_lost;
        let (target_speed, turn, hop) = if running {
            (
                input.speed.clamp(0.0, MAX_SPEED),
                input.turn_rate,
                input.hop_height.max(0.0),
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        m.heading = wrap_radians(m.heading + turn * dt);
        let step = ACCELERATION * dt;
        m.speed += (target_speed - m.speed).clamp(-step, step);
        if hop > 0.0 {
            // While the hand is up the feet follow it; when it comes down the character falls.
            m.vertical = ((hop - m.lift) / dt.max(1e-4)).clamp(-RISE_SPEED, RISE_SPEED);
        } else if grounded && m.vertical <= 0.0 {
            m.vertical = -0.5;
        } else {
            m.vertical -= GRAVITY * dt;
        }
        let delta = m.forward() * m.speed * dt + Vec3::Y * m.vertical * dt;
        kcc.translation = Some(delta);
        tf.rotation = Quat::from_rotation_y(m.heading);
    }
}

/// Wrap an angle into (-π, π] (the project's one wrap, in f64; a result a hair above -π that rounds to -π in
/// f32 is turned to π, so the f32 result stays in the half-open range).
pub fn wrap_radians(a: f32) -> f32 {
    let w = glove_device::angle::wrap_radians(f64::from(a)) as f32;
    if w <= -std::f32::consts::PI {
        std::f32::consts::PI
    } else {
        w
    }
}

fn move_obstacles(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    trial: Res<Trial>,
    player: Query<&Transform, (With<Player>, Without<Obstacle>)>,
    mut bars: Query<(&mut RisingBar, &mut Transform), Without<Player>>,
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

fn count_collisions(
    context: ReadRapierContext,
    skins: Query<Entity, With<ContactSkin>>,
    obstacles: Query<&Obstacle>,
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
) {
    if trial.phase != TrialPhase::Running {
        return;
    }
    let Ok(ctx) = context.single() else { return };
    let now = trial.time;
    let n_bars = level.0.bars.len();
    for skin in &skins {
        let touching: Vec<Entity> = ctx
            .intersection_pairs_with(skin)
            .filter(|(_, _, overlapping)| *overlapping)
            .map(|(a, b, _)| if a == skin { b } else { a })
            .filter(|e| obstacles.contains(*e))
            .collect();
        for e in touching {
            if trial.contacts.insert(e, now).is_none() {
                trial.collisions += 1;
                let index = match obstacles.get(e).map(|o| o.0) {
                    Ok(ObstacleKind::Bar(i)) => Some(i),
                    Ok(ObstacleKind::Bouncer(i)) => Some(n_bars + i),
                    _ => None,
                };
                if let Some(i) = index
                    && let Some(t) = trial.touched.get_mut(i)
                {
                    *t = true;
                }
            }
        }
    }
    trial
        .contacts
        .retain(|_, seen| now - *seen < CONTACT_RELEASE);
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn shoot(
    mut commands: Commands,
    context: ReadRapierContext,
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    player: Query<(&Transform, &CharacterInput, &CharacterMotion), With<Player>>,
    obstacles: Query<&Obstacle>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut materials: Option<ResMut<Assets<StandardMaterial>>>,
) {
    if trial.phase != TrialPhase::Running || level.0.game != GameKind::Zigzag {
        return;
    }
    let Ok((tf, input, motion)) = player.single() else {
        return;
    };
    if !input.fire || trial.shot.is_some() {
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
    trial.shot = Some(hit);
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

fn score(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    player: Query<(&Transform, &CharacterMotion), With<Player>>,
) {
    if trial.phase != TrialPhase::Running {
        return;
    }
    let Ok((tf, m)) = player.single() else { return };
    let level = &level.0;
    if trial.input_lost {
        trial.message = Some(LOST_MESSAGE.into());
        return;
    }
    if trial.message.as_deref() == Some(LOST_MESSAGE) {
        trial.message = None;
    }
    trial.time += time.delta_secs();
    trial.frames += 1;
    let point = PathPoint {
        time: trial.time,
        x: tf.translation.x,
        lift: m.lift,
        z: tf.translation.z,
        heading: m.heading.to_degrees(),
        speed: m.speed,
    };
    trial.path.push(point);
    let here = Vec2::new(point.x, point.z);
    // Hop obstacles count as passed once the character is past them along the track's direction.
    let track = heading_vector(level.start.heading.to_radians());
    for (p, passed) in level.hop_obstacles().zip(trial.passed.iter_mut()) {
        let ahead = (Vec3::new(point.x - p.0, 0.0, point.z - p.1)).dot(track);
        if ahead > CAPSULE_RADIUS + 0.3 {
            *passed = true;
        }
    }
    if matches!(level.game, GameKind::Maze | GameKind::Hop)
        && let Some(goal) = level.goal
        && here.distance(Vec2::new(goal.position.0, goal.position.1)) <= goal.radius
    {
        trial.reached_goal = true;
    }
    if trial.time >= level.time_limit && !trial.reached_goal {
        trial.timed_out = true;
    }
}

/// What the HUD says while the glove is lost.
pub const LOST_MESSAGE: &str = "glove lost: reconnect it to go on (the clock is paused)";

fn finish(
    level: Res<ActiveLevel>,
    info: Res<TrialInfo>,
    mut trial: ResMut<Trial>,
    mut finished: MessageWriter<TrialFinished>,
) {
    if trial.phase != TrialPhase::Running || !(trial.reached_goal || trial.timed_out) {
        return;
    }
    trial.phase = TrialPhase::Finished;
    let result = TrialResult {
        game: level.0.game.name().into(),
        level: level.0.name.clone(),
        input: info.input.clone(),
        seed: info.seed,
        participant: info.participant.clone(),
        condition: info.condition.clone(),
        trial: info.trial,
        time_s: (f64::from(trial.time) * 1000.0).round() / 1000.0,
        collisions: trial.collisions,
        reached_goal: trial.reached_goal,
        obstacles_cleared: trial.cleared(),
        obstacles_total: trial.passed.len() as u32,
        hit: trial.shot,
        timed_out: trial.timed_out,
        frames: trial.frames,
    };
    trial.result = Some(result.clone());
    finished.write(TrialFinished(result));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_and_headings_point_the_documented_way() {
        use std::f32::consts::PI;
        // 3 pi in f32 is a hair above 3 pi, so it wraps to a hair above -pi: the same direction as pi.
        let w = wrap_radians(3.0 * PI);
        assert!(w > -PI && w <= PI && (w.abs() - PI).abs() < 1e-5, "{w}");
        assert!((wrap_radians(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-5);
        assert!((wrap_radians(-0.5) + 0.5).abs() < 1e-6);
        let f = heading_vector(0.0);
        assert!((f - Vec3::Z).length() < 1e-6);
        // Positive headings turn left, towards +x.
        assert!(heading_vector(0.3).x > 0.0);
    }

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
