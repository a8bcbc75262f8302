//! The games' simulation, shared by the windowed games and the headless runs: the level's rapier colliders,
//! the character on rapier's kinematic character controller, collision counting, and the trial's clock and
//! result. Each game's own rules are a plugin in its file, adding its systems to [`GameSystems`]:
//! [`crate::hop::HopPlugin`] (rising bars, bouncers, obstacles cleared), [`crate::zigzag::ZigzagPlugin`] (the
//! target and the shot), [`crate::maze::MazePlugin`] (the goal). They learn of collisions through
//! [`ObstacleTouched`] and report what they add to the result in [`Trial::score`].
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

use crate::level::Level;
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
    /// Spawn the level when a trial is set up (each game spawns its own obstacles here).
    Spawn,
    /// Turn the player's input (glove, keyboard, bot) into [`CharacterInput`].
    Input,
    /// Move the character and the obstacles.
    Move,
    /// Each game's rules: shots, obstacles passed, the goal. Each game's systems act only in its own game (a
    /// run condition on the level's kind), so different games' rules are not ordered among themselves.
    Rules,
    /// The clock, the path, the time limit and the result.
    Score,
}

/// The level being played.
#[derive(Resource, Clone, Debug)]
pub struct ActiveLevel(pub Level);

/// The player's character (the capsule that rapier moves).
#[derive(Component, Debug)]
pub struct PlayerCharacter;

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

/// The sensor that counts collisions (a child of the [`PlayerCharacter`]).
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

/// Written at each collision onset (see the module docs): which obstacle the character touched.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct ObstacleTouched {
    /// The obstacle's entity.
    pub entity: Entity,
    /// What it is.
    pub kind: ObstacleKind,
}

/// What a game's own rules add to the result: written by the game's plugin, read when the trial ends.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GameScore {
    /// Hop: bars and bouncers passed without touching them.
    pub obstacles_cleared: u32,
    /// Hop: bars and bouncers in the level.
    pub obstacles_total: u32,
    /// Zigzag: whether the shot hit the target (`None` while no shot was fired).
    pub hit: Option<bool>,
}

/// Everything spawned for one trial (despawned by [`reset_trial`]).
#[derive(Component, Debug)]
pub struct LevelEntity;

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

/// Where and when a collision began (one per onset, as counted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollisionMark {
    /// Trial time, seconds.
    pub time: f32,
    /// The character's position x at the onset, metres.
    pub x: f32,
    /// The character's position z at the onset, metres.
    pub z: f32,
    /// What it touched: `wall`, `box`, `bar`, `bouncer` or `target`.
    pub obstacle: String,
}

impl ObstacleKind {
    /// The lower-case name written in a trial's collision file.
    pub fn name(self) -> &'static str {
        match self {
            ObstacleKind::Wall => "wall",
            ObstacleKind::Box => "box",
            ObstacleKind::Bar(_) => "bar",
            ObstacleKind::Bouncer(_) => "bouncer",
            ObstacleKind::Target => "target",
        }
    }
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
    /// What the game's own rules add to the result.
    pub score: GameScore,
    /// Goal reached (the maze's goal, the hop track's finish, the zigzag's shot).
    pub reached_goal: bool,
    /// Ended by the time limit.
    pub timed_out: bool,
    /// The character's path, one point per frame while running.
    pub path: Vec<PathPoint>,
    /// Every collision onset, where the character was.
    pub collision_marks: Vec<CollisionMark>,
    /// A hint for the HUD (e.g. "stop inside the circle to shoot").
    pub message: Option<String>,
    /// The glove stopped sending (unplugged, out of range): the clock and the character wait for it.
    pub input_lost: bool,
    /// The result once finished.
    pub result: Option<TrialResult>,
}

/// Written once when a trial ends.
#[derive(Message, Clone, Debug)]
pub struct TrialFinished(pub TrialResult);

/// Adds the games' simulation (and rapier, if it is not there yet) for one level: the ground, walls and boxes,
/// the character, collision counting, the clock and the result. Each game's rules come from its own plugin
/// (see [`crate::GamesPlugins`]).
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
            .add_message::<ObstacleTouched>()
            .configure_sets(
                Update,
                (
                    GameSystems::Spawn,
                    GameSystems::Input,
                    GameSystems::Move,
                    GameSystems::Rules,
                    GameSystems::Score,
                )
                    .chain()
                    .after(puppetry::PuppetrySystems::Control),
            )
            .add_systems(
                Update,
                spawn_level
                    .in_set(GameSystems::Spawn)
                    .run_if(trial_in(TrialPhase::Setup)),
            )
            .add_systems(
                Update,
                level_ready
                    .after(GameSystems::Spawn)
                    .before(GameSystems::Input)
                    .run_if(trial_in(TrialPhase::Setup)),
            )
            .add_systems(Update, move_character.in_set(GameSystems::Move))
            .add_systems(
                Update,
                (
                    tick_clock.run_if(trial_in(TrialPhase::Running)),
                    time_limit.run_if(rules_apply),
                    finish.run_if(trial_in(TrialPhase::Running)),
                )
                    .chain()
                    .in_set(GameSystems::Score),
            )
            .add_systems(
                PostUpdate,
                count_collisions
                    .after(PhysicsSet::Writeback)
                    .run_if(trial_in(TrialPhase::Running)),
            );
    }
}

/// A run condition: the trial is in `phase`.
pub fn trial_in(phase: TrialPhase) -> impl FnMut(Res<Trial>) -> bool + Clone {
    move |trial: Res<Trial>| trial.phase == phase
}

/// The game's rules run: the clock runs ([`clock_running`]) and the character is there ([`has_character`]).
pub fn rules_apply(trial: Res<Trial>, character: Query<(), With<PlayerCharacter>>) -> bool {
    clock_running(trial) && has_character(character)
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

/// Whether the player's character is spawned.
pub fn has_character(character: Query<(), With<PlayerCharacter>>) -> bool {
    character.single().is_ok()
}

/// Ground position `(x, z)` as a 3D point at height `y`.
pub fn ground_point(p: (f32, f32), y: f32) -> Vec3 {
    Vec3::new(p.0, y, p.1)
}

/// Whether a ground position is inside the level's goal circle (the maze's goal, the hop track's finish).
pub fn inside_goal(level: &Level, position: Vec2) -> bool {
    level
        .goal
        .is_some_and(|g| position.distance(Vec2::new(g.position.0, g.position.1)) <= g.radius)
}

/// The level's goal circle ends the trial when the character is inside it (the maze's goal, the hop track's
/// finish line: [`crate::maze::MazePlugin`] and [`crate::hop::HopPlugin`] each add it for their game).
pub fn reach_goal_circle(
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    character: Query<&Transform, With<PlayerCharacter>>,
) {
    let Ok(tf) = character.single() else { return };
    if inside_goal(&level.0, Vec2::new(tf.translation.x, tf.translation.z)) {
        trial.reached_goal = true;
    }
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

fn spawn_level(mut commands: Commands, level: Res<ActiveLevel>) {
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
    let heading = level.start.heading.to_radians();
    commands
        .spawn((
            LevelEntity,
            PlayerCharacter,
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
}

/// The level is spawned (every game's spawner has run): the trial waits for its input.
fn level_ready(mut trial: ResMut<Trial>) {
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

/// Move the character: its heading, speed and hop from its [`CharacterInput`], through rapier's kinematic
/// character controller. The other systems of [`GameSystems::Move`] run after it, each moving only its own
/// entities (a game's obstacles, its shots, the model's joints), in any order among themselves.
pub fn move_character(
    time: Res<Time>,
    trial: Res<Trial>,
    mut q: Query<CharacterParts, With<PlayerCharacter>>,
) {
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

fn count_collisions(
    context: ReadRapierContext,
    skins: Query<Entity, With<ContactSkin>>,
    character: Query<&Transform, With<PlayerCharacter>>,
    obstacles: Query<&Obstacle>,
    mut trial: ResMut<Trial>,
    mut touched: MessageWriter<ObstacleTouched>,
) {
    let Ok(ctx) = context.single() else { return };
    let now = trial.time;
    let at = character.single().map_or(Vec3::ZERO, |tf| tf.translation);
    for skin in &skins {
        let touching: Vec<(Entity, ObstacleKind)> = ctx
            .intersection_pairs_with(skin)
            .filter(|(_, _, overlapping)| *overlapping)
            .map(|(a, b, _)| if a == skin { b } else { a })
            .filter_map(|e| obstacles.get(e).ok().map(|o| (e, o.0)))
            .collect();
        for (entity, kind) in touching {
            if trial.contacts.insert(entity, now).is_none() {
                trial.collisions += 1;
                trial.collision_marks.push(CollisionMark {
                    time: now,
                    x: at.x,
                    z: at.z,
                    obstacle: kind.name().into(),
                });
                touched.write(ObstacleTouched { entity, kind });
            }
        }
    }
    trial
        .contacts
        .retain(|_, seen| now - *seen < CONTACT_RELEASE);
}

/// Whether the trial's clock runs this frame: the trial is on and the input is there.
pub fn clock_running(trial: Res<Trial>) -> bool {
    trial.phase == TrialPhase::Running && !trial.input_lost
}

/// The trial's clock, frames and path, and the lost-glove message.
fn tick_clock(
    time: Res<Time>,
    mut trial: ResMut<Trial>,
    character: Query<(&Transform, &CharacterMotion), With<PlayerCharacter>>,
) {
    let Ok((tf, m)) = character.single() else {
        return;
    };
    if trial.input_lost {
        trial.message = Some(LOST_MESSAGE.into());
        return;
    }
    if trial.message.as_deref() == Some(LOST_MESSAGE) {
        trial.message = None;
    }
    trial.time += time.delta_secs();
    trial.frames += 1;
    let now = trial.time;
    trial.path.push(PathPoint {
        time: now,
        x: tf.translation.x,
        lift: m.lift,
        z: tf.translation.z,
        heading: m.heading.to_degrees(),
        speed: m.speed,
    });
}

/// The level's time limit ends a trial that has not reached its goal.
fn time_limit(level: Res<ActiveLevel>, mut trial: ResMut<Trial>) {
    if trial.time >= level.0.time_limit && !trial.reached_goal {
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
    if !(trial.reached_goal || trial.timed_out) {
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
        obstacles_cleared: trial.score.obstacles_cleared,
        obstacles_total: trial.score.obstacles_total,
        hit: trial.score.hit,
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
}
