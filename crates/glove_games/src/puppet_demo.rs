//! The puppet demos: a glTF character (the Fox, CesiumMan, RobotExpressive with its walk, run and jump) or the
//! project's robots, calibrated on screen from a glove (or a bot that mimics each clip), then puppeteered. Used
//! by `examples/puppet_fox.rs`, `examples/puppet_cesium.rs`, `glove-games --demo fox|cesium|expressive|robot|dog`
//! and the rendering tests.

use bevy::prelude::*;
use glove_device::GloveSourceSpec;
use glove_input::{GloveInputPlugin, ReplaySource};
use puppetry::BlendRole;
use puppetry::prelude::*;
use puppetry_core::{ClipSelector, load_gltf_clip};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The reference clip, the scene's file name, the puppet's scale and where the camera looks from and at.
#[derive(Resource)]
struct SceneClip {
    /// The walk's name in the file's [`puppetry::ClipLibrary`] (the loaded clip's name: the library names
    /// the file's animations as the importer does).
    clip: String,
    /// The further clips' names, and their roles.
    more: Vec<(String, BlendRole)>,
    file: String,
    metres_per_unit: f32,
    eye: Vec3,
    target: Vec3,
    ground: f32,
}

/// The bot's mimicry of each clip, by clip name, replayed from the moment the calibration stage starts that
/// clip (as a player starts mimicking when the clip appears).
#[derive(Resource)]
struct Bot(HashMap<String, glove_device::Recording>);

/// A Fox demo app. `source` is `bot` (a simulated player mimicking the walk) or any
/// [`glove_device::GloveSourceSpec`].
///
/// # Errors
/// When the file is not a glTF with a `Walk` clip.
pub fn fox_app(
    path: &Path,
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
) -> Result<App, String> {
    gltf_app(
        path,
        &ClipSelector::Name("Walk".into()),
        &[],
        GltfView {
            metres_per_unit: 0.01,
            eye: Vec3::new(120.0, 90.0, 170.0),
            target: Vec3::new(0.0, 25.0, 0.0),
            ground: 600.0,
        },
        source,
        settings,
        "glove-puppetry: Fox puppet",
    )
}

/// CesiumMan (glTF sample model, one unnamed clip, chosen by index) calibrated and puppeteered like the Fox.
///
/// # Errors
/// When the file is not a glTF with a clip, or the build lacks the `jpeg` feature.
pub fn cesium_app(
    path: &Path,
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
) -> Result<App, String> {
    if !cfg!(feature = "jpeg") {
        return Err("CesiumMan's skin is a JPEG texture, which this build cannot decode: build with `--features glove_games/jpeg` (pure Rust, no system packages)".into());
    }
    gltf_app(
        path,
        &ClipSelector::Index(0),
        &[],
        GltfView {
            metres_per_unit: 1.0,
            eye: Vec3::new(2.2, 1.3, 2.6),
            target: Vec3::new(0.0, 0.75, 0.0),
            ground: 8.0,
        },
        source,
        settings,
        "glove-puppetry: CesiumMan puppet",
    )
}

/// RobotExpressive (`../shared/data/mocap/RobotExpressive.glb`, CC0) with three clips calibrated in one stage:
/// `Walking`, then `Running` (blended with the walk by the fingers' cadence), then `Jump` (shown while the
/// wrist signals a hop); then puppeteered.
///
/// # Errors
/// When the file lacks the clips.
pub fn expressive_app(
    path: &Path,
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
) -> Result<App, String> {
    gltf_app(
        path,
        &ClipSelector::Name("Walking".into()),
        &[
            (ClipSelector::Name("Running".into()), BlendRole::Gait),
            (ClipSelector::Name("Jump".into()), BlendRole::Hop),
        ],
        GltfView {
            metres_per_unit: 1.0,
            eye: Vec3::new(6.5, 4.0, 9.0),
            target: Vec3::new(0.0, 1.9, 0.0),
            ground: 30.0,
        },
        source,
        settings,
        "glove-puppetry: RobotExpressive puppet",
    )
}

/// The examples' command line: `[PATH.glb] [--source SOURCE]`, with `default` as the path and `bot` as the
/// source when not given. Runs the app `make` builds (calibration auto-accepted), or exits with 2 and the error
/// (an unknown source among them).
pub fn run_example(
    name: &str,
    default: &str,
    make: fn(&Path, &GloveSourceSpec, PuppetrySettings) -> Result<App, String>,
) {
    let mut path = std::path::PathBuf::from(default);
    let mut source = "bot".to_owned();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--source" {
            source = args.next().unwrap_or_default();
        } else {
            path = std::path::PathBuf::from(a);
        }
    }
    let settings = PuppetrySettings {
        auto_accept: true,
        ..Default::default()
    };
    match GloveSourceSpec::parse(&source).and_then(|source| make(&path, &source, settings)) {
        Ok(mut app) => {
            app.run();
        }
        Err(e) => {
            eprintln!("{name}: {e}");
            std::process::exit(2);
        }
    }
}

/// How a glTF character is shown.
#[derive(Clone, Copy, Debug)]
pub struct GltfView {
    /// Metres per unit of the file (the Fox is in centimetres).
    pub metres_per_unit: f32,
    /// Camera position, file units.
    pub eye: Vec3,
    /// Where the camera looks, file units.
    pub target: Vec3,
    /// Size of the ground plane, file units.
    pub ground: f32,
}

/// Any skinned glTF character with a walk clip: the clip from `selector` (and the clips of `more`, blended
/// with it), calibrated on screen from `source` (the bot or any other [`GloveSourceSpec`]), then
/// puppeteered.
///
/// # Errors
/// When the file or its clip cannot be loaded, or the bot cannot mimic a clip.
pub fn gltf_app(
    path: &Path,
    selector: &ClipSelector,
    more: &[(ClipSelector, BlendRole)],
    view: GltfView,
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
    title: &str,
) -> Result<App, String> {
    let clip = Arc::new(load_gltf_clip(path, selector, 60.0).map_err(|e| e.to_string())?);
    // A glove without a tracked wrist cannot mimic a hop clip (mimicked by bouncing the wrist): it hops on its
    // button instead, and the stage does not ask for the clip.
    let more = more
        .iter()
        .filter(|(_, role)| source.may_track_wrist() || *role != BlendRole::Hop)
        .map(|(s, role)| {
            load_gltf_clip(path, s, 60.0)
                .map(|c| (Arc::new(c), *role))
                .map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    // Bevy resolves a relative asset folder against the executable's folder: make it absolute.
    let dir = path
        .parent()
        .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf);
    let dir = std::fs::canonicalize(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let file = path
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    let mut app = base_app(&clip, &more, source, settings, title, Some(&dir))?;
    app.insert_resource(SceneClip {
        clip: clip.name.clone(),
        more: more
            .iter()
            .map(|(c, role)| (c.name.clone(), *role))
            .collect(),
        file,
        metres_per_unit: view.metres_per_unit,
        eye: view.eye,
        target: view.target,
        ground: view.ground,
    })
    .add_systems(Startup, setup);
    Ok(app)
}

/// The project's biped robot with its authored walk (or, with `quadruped`, the four-legged robot with its
/// trot), calibrated on screen and then puppeteered.
///
/// # Errors
/// When the bot cannot mimic the clip.
pub fn robot_app(
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
    quadruped: bool,
) -> Result<App, String> {
    let clip = Arc::new(if quadruped {
        puppetry_core::tools::author::quadruped_trot(60.0)
    } else {
        puppetry_core::tools::author::biped_walk(60.0)
    });
    let mut app = base_app(
        &clip,
        &[],
        source,
        settings,
        "glove-puppetry: robot puppet",
        None,
    )?;
    app.insert_resource(RobotClip(clip))
        .add_systems(Startup, setup_robot);
    Ok(app)
}

#[derive(Resource)]
struct RobotClip(Arc<puppetry_core::Clip>);

fn base_app(
    clip: &Arc<puppetry_core::Clip>,
    more: &[(Arc<puppetry_core::Clip>, BlendRole)],
    source: &GloveSourceSpec,
    settings: PuppetrySettings,
    title: &str,
    assets: Option<&Path>,
) -> Result<App, String> {
    let mut app = App::new();
    let mut asset_plugin = AssetPlugin::default();
    if let Some(dir) = assets {
        asset_plugin.file_path = dir.display().to_string();
    }
    app.add_plugins(
        DefaultPlugins
            .set(asset_plugin)
            .set(crate::window_plugin(title)),
    );
    let gloves = if *source == GloveSourceSpec::Bot {
        let clips: Vec<(Arc<puppetry_core::Clip>, BlendRole)> =
            std::iter::once((clip.clone(), BlendRole::Gait))
                .chain(more.iter().cloned())
                .collect();
        let base = puppetry_core::tools::mimic::MimicSettings::default();
        let recordings = puppetry_core::tools::bot::mimic_clips(&clips, &base, |_| base.seed)?;
        let mimicry: HashMap<String, glove_device::Recording> = clips
            .iter()
            .map(|(c, _)| c.name.clone())
            .zip(recordings)
            .collect();
        app.insert_resource(Bot(mimicry))
            .add_systems(Update, start_bot);
        GloveInputPlugin::empty()
    } else {
        crate::source_args::glove_plugin(source)?
    };
    app.add_plugins(gloves)
        .add_plugins(PuppetryPlugin { settings })
        .add_plugins(puppetry::ui::PuppetryUiPlugin)
        .add_systems(
            Update,
            (
                turn_with_intent.after(PuppetrySystems::Control),
                log_calibration,
            ),
        );
    Ok(app)
}

fn setup_robot(
    mut commands: Commands,
    robot: Res<RobotClip>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(3.6, 1.4, 1.2).looking_at(Vec3::new(0.0, 0.85, 0.0), Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(3.0, 6.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(12.0, 12.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.35, 0.4, 0.5))),
    ));
    let root = crate::robots::spawn_robot(
        &mut commands,
        &mut meshes,
        &mut materials,
        &robot.0.skeleton,
        1.0,
        Color::srgb(0.85, 0.45, 0.1),
    )[0];
    // The puppet is a parent of the skeleton, so the game can turn it while the plugin drives the joints.
    let mut puppet = Puppet::new(robot.0.clone());
    puppet.metres_per_unit = 1.0;
    let holder = commands
        .spawn((puppet, Transform::default(), Visibility::default()))
        .id();
    commands.entity(root).insert(ChildOf(holder));
}

fn start_bot(
    mut commands: Commands,
    bot: Res<Bot>,
    mut started: MessageReader<CalibrationStarted>,
) {
    for s in started.read() {
        if let Some(rec) = bot.0.get(&s.clip) {
            commands.insert_resource(ReplaySource::from_recording(rec.clone(), true, true));
        }
    }
}

fn setup(
    mut commands: Commands,
    assets: Res<AssetServer>,
    scene: Res<SceneClip>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Camera3d::default(),
        Transform::from_translation(scene.eye).looking_at(scene.target, Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight {
            shadow_maps_enabled: false,
            ..Default::default()
        },
        Transform::from_xyz(1.0, 4.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(scene.ground, scene.ground))),
        MeshMaterial3d(materials.add(Color::srgb(0.35, 0.5, 0.3))),
    ));
    let handle = assets.load(GltfAssetLabel::Scene(0).from_asset(scene.file.clone()));
    // The reference clips are assets of the same file (its animations as a `ClipLibrary`): edit the file and
    // the puppet calibrates again with the new clips.
    let library: Handle<puppetry::ClipLibrary> = assets.load(scene.file.clone());
    let mut puppet = Puppet::from_asset(library.clone(), Some(&scene.clip));
    for (name, role) in &scene.more {
        puppet = match role {
            BlendRole::Gait => puppet.with_gait_asset(library.clone(), Some(name)),
            BlendRole::Hop => puppet.with_hop_asset(library.clone(), Some(name)),
        };
    }
    puppet.metres_per_unit = scene.metres_per_unit;
    commands.spawn((WorldAssetRoot(handle), puppet, Transform::default()));
}

/// The game's side of locomotion. The demo keeps the Fox on a treadmill (it turns with the wrist but does not
/// travel, so it stays in view); the games move characters with rapier's kinematic character controller at
/// `intent.speed` metres per second.
fn turn_with_intent(
    time: Res<Time>,
    mut q: Query<(&LocomotionIntent, &mut Transform), With<Puppet>>,
) {
    for (intent, mut tf) in &mut q {
        tf.rotate_y(intent.turn_rate * time.delta_secs());
    }
}

fn log_calibration(
    mut done: MessageReader<CalibrationFinished>,
    mut failed: MessageReader<CalibrationFailed>,
) {
    for d in done.read() {
        info!(
            "calibrated (RMS {:.1} deg):\n{}",
            d.quality_degrees, d.report
        );
    }
    for f in failed.read() {
        warn!("calibration failed: {}", f.error);
    }
}
