//! The windowed games: the window, the level's meshes, a following camera, the launcher ([`crate::launcher`])
//! and the HUD ([`crate::hud`]) over the games' flow ([`crate::session`]).

use crate::character::CharacterKind;
use crate::choice::LauncherChoice;
use crate::game::{
    ActiveLevel, CharacterMotion, GameSystems, LevelEntity, Obstacle, ObstacleKind, PlayerCharacter,
};
use crate::level::{GameKind, Level};
use crate::session::SessionFlowPlugin;
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;
use bevy_egui::{EguiPlugin, EguiPrimaryContextPass};
use bevy_rapier3d::prelude::Collider;
use puppetry::prelude::*;

/// Options of the windowed app.
pub struct PlayOptions {
    /// Start in the launcher (otherwise straight into `choice`).
    pub launcher: bool,
    /// The choice to start with.
    pub choice: LauncherChoice,
    /// A screenshot to take.
    pub screenshot: Option<crate::screenshot::ScreenshotRequest>,
}

/// The windowed games app.
///
/// # Errors
/// When the first level cannot be loaded.
pub fn play_app(options: PlayOptions) -> Result<App, String> {
    let level = Level::load(&options.choice.level).map_err(|e| e.to_string())?;
    let mut app = App::new();
    crate::character::register_mocap_source(&mut app);
    app.add_plugins(DefaultPlugins.set(crate::window_plugin("glove-puppetry games")))
        .add_plugins(EguiPlugin::default())
        .add_plugins(crate::GamesPlugins {
            level: level.clone(),
            puppetry: PuppetrySettings {
                countdown: 3.0,
                ..Default::default()
            },
        })
        .add_plugins(puppetry::ui::PuppetryUiPlugin)
        .add_plugins(SessionFlowPlugin)
        .insert_resource(PlayerSetup::new(
            ControlMode::Keyboard,
            CharacterKind::Robot,
        )?)
        .insert_resource(options.choice.clone())
        .init_resource::<crate::launcher::LauncherFiles>()
        .insert_resource(ClearColor(Color::srgb(0.55, 0.7, 0.85)))
        .add_systems(Startup, setup_scene)
        .add_systems(
            Update,
            (decorate_level, decorate_ground)
                .after(GameSystems::Spawn)
                .before(GameSystems::Input),
        )
        .add_systems(Update, follow_camera.after(GameSystems::Score))
        .add_systems(
            EguiPrimaryContextPass,
            (
                crate::launcher::launcher_ui.run_if(in_state(crate::session::Screen::Launcher)),
                crate::hud::hud_ui,
                crate::questionnaire_ui::questionnaire_ui
                    .run_if(in_state(crate::session::Screen::Questionnaire)),
            ),
        );
    // Below 20 frames per second the game slows down rather than taking physics steps too long for the
    // character controller (a slow software renderer stays playable and collisions stay exact).
    app.world_mut()
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(std::time::Duration::from_millis(50));
    crate::session::begin(app.world_mut(), options.launcher)?;
    // For measuring the executor's cost in a windowed frame (docs/benchmarks.md): the main world's schedules
    // one system after another, as headless runs do.
    if std::env::var_os("GLOVE_GAMES_SINGLE_THREADED").is_some() {
        crate::headless::single_threaded(&mut app);
    }
    #[cfg(feature = "audio")]
    app.add_plugins(crate::sound::SoundPlugin);
    if let Some(request) = options.screenshot {
        app.add_plugins(crate::screenshot::ScreenshotPlugin(request));
    }
    Ok(app)
}

/// The follow camera.
#[derive(Component)]
pub struct GameCamera;

fn setup_scene(mut commands: Commands) {
    commands.spawn((
        GameCamera,
        Camera3d::default(),
        Transform::from_xyz(0.0, 8.0, -10.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 9000.0,
            shadow_maps_enabled: true,
            ..Default::default()
        },
        Transform::from_xyz(6.0, 14.0, -4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 400.0,
        ..Default::default()
    });
}

fn decorate_level(
    mut commands: Commands,
    level: Res<ActiveLevel>,
    added: Query<(Entity, &Obstacle, &Collider), Added<Obstacle>>,
    new_player: Query<(), Added<PlayerCharacter>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (e, o, c) in &added {
        let Some(cuboid) = c.as_cuboid() else {
            continue;
        };
        let h = cuboid.half_extents();
        let colour = match o.0 {
            ObstacleKind::Wall => Color::srgb(0.55, 0.55, 0.6),
            // Blue-grey crates: they stand out from the orange characters.
            ObstacleKind::Box => Color::srgb(0.35, 0.45, 0.6),
            ObstacleKind::Bar(_) => Color::srgb(0.85, 0.15, 0.15),
            ObstacleKind::Bouncer(_) => Color::srgb(0.6, 0.2, 0.75),
            ObstacleKind::Target => Color::srgb(0.95, 0.95, 0.95),
        };
        commands.entity(e).insert((
            Mesh3d(meshes.add(Cuboid::new(2.0 * h.x, 2.0 * h.y, 2.0 * h.z))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: colour,
                perceptual_roughness: 0.8,
                ..Default::default()
            })),
        ));
        if o.0 == ObstacleKind::Target {
            // A red bull's-eye on the white board.
            commands.spawn((
                Mesh3d(meshes.add(Cuboid::new(h.x, h.y, 2.0 * h.z + 0.02))),
                MeshMaterial3d(materials.add(Color::srgb(0.85, 0.1, 0.1))),
                Transform::default(),
                ChildOf(e),
            ));
        }
    }
    if new_player.is_empty() {
        return;
    }
    let level = &level.0;
    for (zone, colour) in [
        (level.goal, Color::srgb(0.2, 0.8, 0.3)),
        (level.fire_zone, Color::srgb(0.95, 0.8, 0.2)),
    ] {
        if let Some(z) = zone {
            commands.spawn((
                LevelEntity,
                Mesh3d(meshes.add(Cylinder::new(z.radius, 0.02))),
                MeshMaterial3d(materials.add(colour)),
                Transform::from_xyz(z.position.0, 0.01, z.position.1),
            ));
        }
    }
}

fn decorate_ground(
    mut commands: Commands,
    added: Query<(Entity, &Name, &Collider), Added<Name>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (e, name, c) in &added {
        if name.as_str() != "ground" {
            continue;
        }
        let Some(cuboid) = c.as_cuboid() else {
            continue;
        };
        let h = cuboid.half_extents();
        commands.entity(e).insert((
            Mesh3d(meshes.add(Cuboid::new(2.0 * h.x, 2.0 * h.y, 2.0 * h.z))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: Color::srgb(0.35, 0.45, 0.35),
                perceptual_roughness: 0.95,
                ..Default::default()
            })),
        ));
    }
}

/// The player, told apart from the camera for the borrow checker.
type CharacterNotCamera = (With<PlayerCharacter>, Without<GameCamera>);

fn follow_camera(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    players: Query<(&Transform, &CharacterMotion), CharacterNotCamera>,
    mut cameras: Query<&mut Transform, With<GameCamera>>,
) {
    let (Ok((p, m)), Ok(mut cam)) = (players.single(), cameras.single_mut()) else {
        return;
    };
    // Mazes are seen from higher up, so the corridors ahead show over the walls.
    let (back, up) = match level.0.game {
        GameKind::Maze => (4.5, 6.5),
        _ => (5.5, 3.2),
    };
    let fwd = m.forward();
    let want = p.translation - fwd * back + Vec3::Y * up;
    let k = 1.0 - (-4.0 * time.delta_secs()).exp();
    cam.translation = cam.translation.lerp(want, k);
    let look = p.translation + fwd * 1.5 + Vec3::Y * 0.2;
    cam.look_at(look, Vec3::Y);
}
