//! The windowed games: the launcher (pick a game, a character, an input and a player profile, or run an
//! evaluation session), the level's meshes, a following camera, and the HUD.

use crate::bots::GloveBotSettings;
use crate::character::CharacterKind;
use crate::controls::{ControlMode, ControlsPlugin, GloveLog, PlayerSetup};
use crate::evaluation::{Condition, PlannedTrial, ResultsWriter, Session};
use crate::game::{
    ActiveLevel, CharacterMotion, GamePlugin, GameSystems, LevelEntity, Obstacle, ObstacleKind,
    Player, Trial, TrialFinished, TrialInfo, TrialPhase, reset_trial,
};
use crate::level::{GameKind, Level};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};
use bevy_rapier3d::prelude::Collider;
use glove_input::{ChannelSources, GloveConnected, GloveInputPlugin, GloveSource, ReplaySource};
use puppetry::prelude::*;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;

/// What the window shows.
#[derive(Resource, Clone, Debug, PartialEq, Eq)]
pub enum Screen {
    /// The launcher.
    Launcher,
    /// A trial (calibration stage included).
    Playing,
    /// Between the trials of a session: who and what is next.
    Between(String),
}

/// The launcher's choices.
#[derive(Resource, Clone, Debug)]
pub struct LauncherChoice {
    /// The level file.
    pub level: PathBuf,
    /// The character.
    pub character: CharacterKind,
    /// The input.
    pub input: InputChoice,
    /// A replay file for [`InputChoice::Replay`].
    pub replay: String,
    /// The player's profile name (calibrations are saved as `profiles/NAME.calibration.ron`).
    pub profile: String,
    /// Calibrate again even if the profile has a calibration.
    pub recalibrate: bool,
    /// An evaluation session file.
    pub session: String,
    /// The participant to run in the session.
    pub participant: usize,
    /// The last error to show.
    pub error: Option<String>,
}

/// Inputs the launcher offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputChoice {
    /// Arrow keys.
    Keyboard,
    /// A P5 glove.
    P5,
    /// The keyboard/mouse glove (J/K walk, mouse turns, Space hops).
    VirtualGlove,
    /// A glove recording, looped.
    Replay,
    /// The glove bot.
    GloveBot,
    /// The keyboard bot.
    KeyboardBot,
}

impl InputChoice {
    const ALL: [InputChoice; 6] = [
        InputChoice::Keyboard,
        InputChoice::P5,
        InputChoice::VirtualGlove,
        InputChoice::Replay,
        InputChoice::GloveBot,
        InputChoice::KeyboardBot,
    ];

    fn label(self) -> &'static str {
        match self {
            InputChoice::Keyboard => "Keyboard (arrows)",
            InputChoice::P5 => "P5 glove",
            InputChoice::VirtualGlove => "Virtual glove (J/K, mouse, Space)",
            InputChoice::Replay => "Glove recording (replay)",
            InputChoice::GloveBot => "Glove bot",
            InputChoice::KeyboardBot => "Keyboard bot",
        }
    }

    /// Parse a command-line name: `keyboard`, `p5`, `virtual`, `replay:FILE`, `glove-bot`, `keyboard-bot`.
    ///
    /// # Errors
    /// A message listing the names.
    pub fn parse(text: &str) -> Result<(InputChoice, String), String> {
        Ok(match text.split_once(':') {
            Some(("replay", f)) if !f.is_empty() => (InputChoice::Replay, f.to_owned()),
            _ => (
                match text {
                    "keyboard" => InputChoice::Keyboard,
                    "p5" => InputChoice::P5,
                    "virtual" => InputChoice::VirtualGlove,
                    "glove-bot" => InputChoice::GloveBot,
                    "keyboard-bot" => InputChoice::KeyboardBot,
                    _ => {
                        return Err(format!(
                            "unknown input {text:?}; use keyboard, p5, virtual, replay:FILE.csv, glove-bot or keyboard-bot"
                        ));
                    }
                },
                String::new(),
            ),
        })
    }
}

impl Default for LauncherChoice {
    fn default() -> Self {
        LauncherChoice {
            level: GameKind::Maze.default_level(),
            character: CharacterKind::default(),
            input: InputChoice::Keyboard,
            replay: String::new(),
            profile: "player".into(),
            recalibrate: false,
            session: crate::level::assets_dir()
                .join("sessions/pilot.ron")
                .display()
                .to_string(),
            participant: 0,
            error: None,
        }
    }
}

/// A session being run in the window.
#[derive(Resource)]
pub struct SessionRun {
    session: Session,
    level: Level,
    writer: ResultsWriter,
    trials_dir: PathBuf,
    pending: VecDeque<PlannedTrial>,
    current: Option<PlannedTrial>,
    glove: InputChoice,
}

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
        .add_plugins(GloveInputPlugin::empty())
        .add_plugins(PuppetryPlugin {
            settings: PuppetrySettings {
                countdown: 3.0,
                ..Default::default()
            },
        })
        .add_plugins(puppetry::ui::PuppetryUiPlugin)
        .add_plugins(GamePlugin {
            level: level.clone(),
        })
        .add_plugins(ControlsPlugin)
        .add_plugins(crate::sound::SoundCuePlugin)
        .insert_resource(PlayerSetup::new(
            ControlMode::Keyboard,
            CharacterKind::Robot,
        )?)
        .insert_resource(options.choice.clone())
        .insert_resource(ClearColor(Color::srgb(0.55, 0.7, 0.85)))
        .insert_resource(Screen::Launcher)
        .add_systems(Startup, setup_scene)
        .add_systems(
            Update,
            (decorate_level, decorate_ground)
                .after(GameSystems::Spawn)
                .before(GameSystems::Input),
        )
        .add_systems(
            Update,
            (
                follow_camera,
                keep_calibration,
                session_results,
                keys_after_trial,
            )
                .after(GameSystems::Score),
        )
        .add_systems(Update, apply_launcher_request.before(GameSystems::Spawn))
        .add_systems(EguiPrimaryContextPass, (launcher_ui, hud_ui));
    // Below 20 frames per second the game slows down rather than taking physics steps too long for the
    // character controller (a slow software renderer stays playable and collisions stay exact).
    app.world_mut()
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(std::time::Duration::from_millis(50));
    // Nothing spawns until a game is started.
    app.world_mut().resource_mut::<Trial>().phase = TrialPhase::Finished;
    if !options.launcher {
        let choice = options.choice;
        start_game(app.world_mut(), &choice, level, TrialInfo::default())?;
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

fn glove_mode(choice: &LauncherChoice, world: &mut World) -> Result<ControlMode, String> {
    Ok(match choice.input {
        InputChoice::Keyboard => ControlMode::Keyboard,
        InputChoice::KeyboardBot => ControlMode::KeyboardBot,
        InputChoice::GloveBot => ControlMode::GloveBot(GloveBotSettings::default()),
        InputChoice::P5 => {
            #[cfg(feature = "hid")]
            if !world.contains_resource::<P5Started>() {
                world.insert_resource(P5Started);
                world.resource_mut::<ChannelSources>().add(
                    GloveSource::P5,
                    glove_device::spawn_p5_service(glove_device::ServiceConfig::default()),
                );
            }
            #[cfg(not(feature = "hid"))]
            return Err("this build has no P5 support (feature `hid`)".into());
            #[cfg(feature = "hid")]
            ControlMode::Glove
        }
        InputChoice::VirtualGlove => {
            if !world.contains_resource::<glove_input::VirtualGloveSource>() {
                world.insert_resource(glove_input::VirtualGloveSource::new(Default::default()));
            }
            ControlMode::Glove
        }
        InputChoice::Replay => {
            let source = ReplaySource::load(&glove_input::ReplayConfig {
                path: choice.replay.clone().into(),
                looping: true,
                real_time: true,
            })
            .map_err(|e| e.to_string())?;
            world.insert_resource(source);
            ControlMode::Glove
        }
    })
}

#[derive(Resource)]
struct P5Started;

/// The player's profile file for a character (`profiles/NAME-CHARACTER.profile.ron`: the bend range and
/// one calibration per clip of the character).
pub fn profile_path(name: &str, character: CharacterKind) -> PathBuf {
    let clean: String = name
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
        .collect();
    PathBuf::from("profiles").join(format!(
        "{}-{}.profile.ron",
        if clean.is_empty() { "player" } else { &clean },
        character.name()
    ))
}

fn start_game(
    world: &mut World,
    choice: &LauncherChoice,
    level: Level,
    info: TrialInfo,
) -> Result<(), String> {
    let mode = glove_mode(choice, world)?;
    let keep = world
        .get_resource::<PlayerSetup>()
        .filter(|s| s.mode.uses_glove() && s.character == choice.character)
        .and_then(|s| s.calibration.clone());
    let mut setup = PlayerSetup::prepared(mode, choice.character)?;
    setup.countdown = 3.0;
    if matches!(setup.mode, ControlMode::Glove) {
        let profile = profile_path(&choice.profile, choice.character);
        if !choice.recalibrate {
            // The puppet takes what the profile has (its bend range, the clips it calibrated) and the stage
            // calibrates the rest.
            setup.calibration = keep.or_else(|| match puppetry_core::Profile::load(&profile) {
                Ok(p) => Some(Arc::new(p)),
                Err(e) => {
                    if profile.exists() {
                        warn!("{e}");
                    }
                    None
                }
            });
        }
        let _ = std::fs::create_dir_all("profiles");
        setup.profile = Some(profile);
    }
    let info = TrialInfo {
        input: setup.mode.name().into(),
        condition: if info.condition.is_empty() {
            setup.mode.condition().into()
        } else {
            info.condition
        },
        ..info
    };
    world.insert_resource(setup);
    reset_trial(world, level, info);
    world.insert_resource(Screen::Playing);
    Ok(())
}

fn decorate_level(
    mut commands: Commands,
    level: Res<ActiveLevel>,
    added: Query<(Entity, &Obstacle, &Collider), Added<Obstacle>>,
    new_player: Query<(), Added<Player>>,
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
type PlayerNotCamera = (With<Player>, Without<GameCamera>);

fn follow_camera(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    players: Query<(&Transform, &CharacterMotion), PlayerNotCamera>,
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

/// Keep an accepted calibration for the next trials (sessions calibrate once per participant).
fn keep_calibration(puppets: Query<&PuppetMode>, mut setup: ResMut<PlayerSetup>) {
    if setup.calibration.is_some() {
        return;
    }
    let controlling = puppets.iter().find_map(|m| match m {
        PuppetMode::Controlling(c) => Some(puppetry_core::Profile::new(
            c.bend_range,
            c.controller.calibrations().cloned().collect(),
        )),
        _ => None,
    });
    if let Some(profile) = controlling {
        setup.calibration = Some(Arc::new(profile));
    }
}

/// Save every finished trial of free play (result, path, glove recording, calibration) in this folder.
#[derive(Resource, Clone, Debug)]
pub struct SaveTrials(pub PathBuf);

#[derive(Default)]
struct SavedCount(u32);

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn session_results(
    mut commands: Commands,
    mut finished: MessageReader<TrialFinished>,
    run: Option<ResMut<SessionRun>>,
    trial: Res<Trial>,
    log: Res<GloveLog>,
    setup: Res<PlayerSetup>,
    save: Option<Res<SaveTrials>>,
    mut count: Local<SavedCount>,
) {
    let Some(mut run) = run else {
        if let Some(dir) = save.as_ref().map(|s| s.0.clone()) {
            for f in finished.read() {
                let n = count.0;
                count.0 += 1;
                let saved = crate::headless::HeadlessRun {
                    result: f.0.clone(),
                    glove: log.0.clone(),
                    path: trial.path.clone(),
                };
                let stem = format!("{}-{}-{n}", f.0.game, f.0.input);
                match crate::headless::save_trial(&dir, &stem, &saved, setup.calibration.as_deref())
                {
                    Ok(files) => info!("trial saved: {}", files.result.display()),
                    Err(e) => error!("cannot save the trial: {e}"),
                }
            }
        }
        finished.clear();
        return;
    };
    for f in finished.read() {
        let Some(current) = run.current.take() else {
            continue;
        };
        let next = describe_next(&run);
        if current.is_practice() {
            commands.insert_resource(Screen::Between(format!("Practice over. {next}")));
            continue;
        }
        let msg = match run.writer.append(&f.0) {
            Ok(()) => format!(
                "Trial saved: {:.1} s, {} collisions. {next}",
                f.0.time_s, f.0.collisions
            ),
            Err(e) => {
                format!("COULD NOT SAVE THE TRIAL: {e}. Stop the session and check the disk.")
            }
        };
        if run.session.save_trials {
            let saved = crate::headless::HeadlessRun {
                result: f.0.clone(),
                glove: log.0.clone(),
                path: trial.path.clone(),
            };
            let dir = run.trials_dir.clone();
            if let Err(e) = crate::headless::save_trial(
                &dir,
                &current.stem(),
                &saved,
                setup.calibration.as_deref(),
            ) {
                error!("cannot save the trial's recording: {e}");
            }
        }
        commands.insert_resource(Screen::Between(msg));
    }
}

fn describe_next(run: &SessionRun) -> String {
    match run.pending.front() {
        Some(t) if t.is_practice() => format!(
            "Next: {} practice for {} (untimed). Press Enter to start.",
            t.condition.name(),
            t.participant
        ),
        Some(t) => format!(
            "Next: {} trial {} of {} for {}. Press Enter to start.",
            t.condition.name(),
            t.trial,
            run.session.trials,
            t.participant
        ),
        None => {
            "The session is complete for this participant. Press Enter for the launcher.".into()
        }
    }
}

/// Start the next trial of the running session (or go back to the launcher when it is done).
fn next_session_trial(world: &mut World) -> Result<(), String> {
    let Some(mut run) = world.remove_resource::<SessionRun>() else {
        return Ok(());
    };
    let Some(t) = run.pending.pop_front() else {
        world.insert_resource(Screen::Launcher);
        return Ok(());
    };
    let mut choice = world.resource::<LauncherChoice>().clone();
    choice.input = match t.condition {
        Condition::Glove => run.glove,
        Condition::Keyboard => InputChoice::Keyboard,
    };
    choice.profile.clone_from(&t.participant);
    let mut level = run.level.clone();
    let info = TrialInfo {
        participant: t.participant.clone(),
        condition: t.condition.name().into(),
        trial: t.trial,
        practice: t.is_practice(),
        ..Default::default()
    };
    if t.is_practice() {
        level.time_limit = run.session.practice_seconds;
    }
    run.current = Some(t);
    let result = start_game(world, &choice, level, info);
    world.insert_resource(run);
    result
}

fn keys_after_trial(world: &mut World) {
    let Some(keys) = world.get_resource::<ButtonInput<KeyCode>>() else {
        return;
    };
    let enter = keys.just_pressed(KeyCode::Enter);
    let escape = keys.just_pressed(KeyCode::Escape);
    let screen = world.resource::<Screen>().clone();
    let finished = world.resource::<Trial>().phase == TrialPhase::Finished;
    match screen {
        Screen::Between(_) if enter => {
            if let Err(e) = next_session_trial(world) {
                world.resource_mut::<LauncherChoice>().error = Some(e);
                world.insert_resource(Screen::Launcher);
            }
        }
        Screen::Playing if finished && !world.contains_resource::<SessionRun>() && enter => {
            let choice = world.resource::<LauncherChoice>().clone();
            let level = world.resource::<ActiveLevel>().0.clone();
            let info = world.resource::<TrialInfo>().clone();
            if let Err(e) = start_game(world, &choice, level, info) {
                world.resource_mut::<LauncherChoice>().error = Some(e);
            }
        }
        Screen::Launcher if escape => {
            world.write_message(AppExit::Success);
        }
        Screen::Playing | Screen::Between(_) if escape => {
            world.remove_resource::<SessionRun>();
            reset_trial(
                world,
                world.resource::<ActiveLevel>().0.clone(),
                TrialInfo::default(),
            );
            world.resource_mut::<Trial>().phase = TrialPhase::Finished;
            world.insert_resource(Screen::Launcher);
        }
        _ => {}
    }
}

fn start_session(world: &mut World, choice: &LauncherChoice) -> Result<(), String> {
    let file = PathBuf::from(&choice.session);
    let session = Session::load(&file).map_err(|e| e.to_string())?;
    let level = Level::load(session.level_path(&file)).map_err(|e| e.to_string())?;
    let results = Session::resolve(&file, &session.results);
    let done = crate::evaluation::read_results_if_any(&results)
        .map_err(|e| e.to_string())?
        .rows;
    let participant = session
        .participants
        .get(choice.participant)
        .cloned()
        .ok_or("pick a participant")?;
    let pending: VecDeque<PlannedTrial> = session
        .pending(&done)
        .into_iter()
        .filter(|t| t.participant == participant)
        .collect();
    let writer = ResultsWriter::open(&results).map_err(|e| e.to_string())?;
    let glove = match choice.input {
        InputChoice::Keyboard | InputChoice::KeyboardBot => InputChoice::P5,
        other => other,
    };
    let trials_dir = crate::evaluation::trials_dir(&results);
    let run = SessionRun {
        session,
        level,
        writer,
        trials_dir,
        pending,
        current: None,
        glove,
    };
    let msg = describe_next(&run);
    world.insert_resource(run);
    world.insert_resource(Screen::Between(format!("Session for {participant}. {msg}")));
    Ok(())
}

/// Requests from the launcher UI, applied with world access.
#[derive(Resource)]
enum LauncherRequest {
    Play,
    Session,
}

fn launcher_ui(
    mut commands: Commands,
    mut contexts: EguiContexts,
    screen: Res<Screen>,
    mut choice: ResMut<LauncherChoice>,
) -> Result {
    if *screen != Screen::Launcher {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("glove-puppetry")
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .resizable(false)
        .collapsible(false)
        .show(ctx, |ui| {
            ui.heading("Play");
            let levels = Level::list(&crate::level::assets_dir().join("levels"));
            egui::ComboBox::from_label("Level")
                .selected_text(
                    levels
                        .iter()
                        .find(|(p, _)| *p == choice.level)
                        .and_then(|(_, l)| l.as_ref().ok().map(|l| l.name.clone()))
                        .unwrap_or_else(|| choice.level.display().to_string()),
                )
                .show_ui(ui, |ui| {
                    for (path, level) in &levels {
                        match level {
                            Ok(l) => {
                                let label = format!("{} ({})", l.name, l.game.name());
                                ui.selectable_value(&mut choice.level, path.clone(), label);
                            }
                            Err(e) => {
                                ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                            }
                        }
                    }
                });
            egui::ComboBox::from_label("Character")
                .selected_text(choice.character.label())
                .show_ui(ui, |ui| {
                    for c in CharacterKind::ALL {
                        ui.selectable_value(&mut choice.character, c, c.label());
                    }
                });
            egui::ComboBox::from_label("Input")
                .selected_text(choice.input.label())
                .show_ui(ui, |ui| {
                    for i in InputChoice::ALL {
                        ui.selectable_value(&mut choice.input, i, i.label());
                    }
                });
            if choice.input == InputChoice::Replay {
                ui.horizontal(|ui| {
                    ui.label("Recording (CSV)");
                    ui.text_edit_singleline(&mut choice.replay);
                });
            }
            ui.horizontal(|ui| {
                ui.label("Player profile");
                ui.text_edit_singleline(&mut choice.profile);
            });
            if matches!(
                choice.input,
                InputChoice::P5 | InputChoice::VirtualGlove | InputChoice::Replay
            ) {
                let saved = profile_path(&choice.profile, choice.character);
                ui.label(if saved.exists() {
                    format!("calibration saved in {}", saved.display())
                } else {
                    "no saved calibration: the glove is calibrated first".into()
                });
                ui.checkbox(&mut choice.recalibrate, "Calibrate again");
            }
            if ui.button("Start").clicked() {
                commands.insert_resource(LauncherRequest::Play);
            }
            ui.separator();
            ui.heading("Evaluation session");
            ui.horizontal(|ui| {
                ui.label("Session file");
                ui.text_edit_singleline(&mut choice.session);
            });
            match Session::load(std::path::Path::new(&choice.session)) {
                Ok(s) => {
                    ui.label(format!(
                        "{}: {} participants, {} trials per condition",
                        s.name,
                        s.participants.len(),
                        s.trials
                    ));
                    let current = choice.participant.min(s.participants.len() - 1);
                    egui::ComboBox::from_label("Participant")
                        .selected_text(s.participants[current].clone())
                        .show_ui(ui, |ui| {
                            for (i, p) in s.participants.iter().enumerate() {
                                ui.selectable_value(&mut choice.participant, i, p);
                            }
                        });
                    ui.label(
                        "The glove condition uses the input above (keyboard inputs mean the P5).",
                    );
                    if ui.button("Start session").clicked() {
                        commands.insert_resource(LauncherRequest::Session);
                    }
                }
                Err(e) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                }
            }
            if let Some(e) = &choice.error {
                ui.separator();
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
        });
    Ok(())
}

/// Apply the launcher's request (needs the whole world).
pub fn apply_launcher_request(world: &mut World) {
    let Some(request) = world.remove_resource::<LauncherRequest>() else {
        return;
    };
    let choice = world.resource::<LauncherChoice>().clone();
    let result = match request {
        LauncherRequest::Play => Level::load(&choice.level)
            .map_err(|e| e.to_string())
            .and_then(|level| start_game(world, &choice, level, TrialInfo::default())),
        LauncherRequest::Session => start_session(world, &choice),
    };
    world.resource_mut::<LauncherChoice>().error = result.err();
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn hud_ui(
    mut contexts: EguiContexts,
    screen: Res<Screen>,
    level: Res<ActiveLevel>,
    trial: Res<Trial>,
    setup: Res<PlayerSetup>,
    info: Res<TrialInfo>,
    players: Query<&CharacterMotion, With<Player>>,
    puppets: Query<(&PuppetMode, &LocomotionIntent)>,
    gloves: Query<(), With<GloveConnected>>,
    countdown: Res<crate::controls::Countdown>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Screen::Between(msg) = &*screen {
        egui::Window::new("Session")
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .collapsible(false)
            .show(ctx, |ui| {
                ui.label(msg);
                ui.label("Esc: stop the session (finished trials are saved).");
            });
        return Ok(());
    }
    if *screen != Screen::Playing {
        return Ok(());
    }
    egui::Window::new("HUD")
        .title_bar(false)
        .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-12.0, 12.0))
        .resizable(false)
        .show(ctx, |ui| {
            let l = &level.0;
            ui.strong(if info.practice {
                format!("{} (practice)", l.name)
            } else {
                l.name.clone()
            });
            ui.label(format!("time {:.1} s", trial.time));
            ui.label(format!("collisions {}", trial.collisions));
            match l.game {
                GameKind::Hop => {
                    ui.label(format!(
                        "cleared {} of {}",
                        trial.cleared(),
                        trial.passed.len()
                    ));
                }
                GameKind::Zigzag => {
                    ui.label(match trial.shot {
                        None => "shot: not yet".to_string(),
                        Some(true) => "shot: hit".into(),
                        Some(false) => "shot: missed".into(),
                    });
                }
                GameKind::Maze => {}
            }
            ui.separator();
            ui.label(format!("input: {}", setup.mode.name()));
            if setup.mode.uses_glove() {
                ui.label(if gloves.is_empty() {
                    "glove: not connected".to_string()
                } else {
                    "glove: connected".into()
                });
                for (mode, intent) in &puppets {
                    if let PuppetMode::Controlling(c) = mode {
                        let cycle = c.output().cycle;
                        ui.label(format!(
                            "cadence {:.2} Hz{}",
                            if cycle > 0.0 { 1.0 / cycle } else { 0.0 },
                            if intent.glove_active {
                                ""
                            } else {
                                " (no input)"
                            }
                        ));
                    }
                }
            }
            if let Ok(m) = players.single() {
                ui.label(format!("speed {:.2} m/s", m.speed));
            }
            if let Some(msg) = &trial.message {
                ui.colored_label(egui::Color32::YELLOW, msg);
            }
            match trial.phase {
                TrialPhase::Waiting if !setup.mode.uses_glove() => {
                    ui.heading(format!(
                        "{:.0}",
                        (setup.countdown - countdown.0).max(0.0).ceil()
                    ));
                }
                TrialPhase::Waiting => {
                    ui.label("calibrate the glove to start");
                }
                TrialPhase::Finished => {
                    if let Some(r) = &trial.result {
                        ui.separator();
                        ui.strong(if r.reached_goal {
                            "finished"
                        } else {
                            "time is up"
                        });
                        ui.label(format!("{:.1} s, {} collisions", r.time_s, r.collisions));
                    }
                    ui.label("Enter: again   Esc: launcher");
                }
                _ => {}
            }
        });
    Ok(())
}
