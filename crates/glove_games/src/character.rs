//! The characters a player can pick, and their models: RobotExpressive (a skinned glTF character with a walk,
//! a run and a jump, `../shared/data/mocap/RobotExpressive.glb`), and the project's two box robots with their
//! authored walk and trot.
//!
//! The model hangs below the [`crate::game::PlayerCharacter`] capsule on a [`CharacterModel`] holder: in glove modes the
//! holder carries the `Puppet` (its clips blended by cadence), in keyboard modes a [`ClipPlayback`] that plays
//! the walk at the character's speed.

use bevy::prelude::*;
use puppetry::prelude::*;
use puppetry::{BlendRole, PuppetJoints};
use puppetry_core::{Clip, ClipSelector, Pose};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// The characters a player can pick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CharacterKind {
    /// RobotExpressive: a skinned robot (CC0, Quaternius) with `Walking` and `Running` blended by the fingers'
    /// cadence and `Jump` for the hop. Needs its file (see [`mocap_dir`]).
    #[default]
    Expressive,
    /// The biped box robot and its authored walk.
    Robot,
    /// The four-legged box robot and its trot.
    Dog,
}

/// A character's reference clips: a walk, and where it has them a run (blended by cadence) and a hop.
#[derive(Clone, Debug)]
pub struct CharacterClips {
    /// The walk (the first clip calibrated; it names the calibration).
    pub walk: Arc<Clip>,
    /// A run of the same skeleton.
    pub run: Option<Arc<Clip>>,
    /// A hop or jump of the same skeleton.
    pub hop: Option<Arc<Clip>>,
}

impl CharacterClips {
    /// The clips after the walk, with their roles in the blend (run, then hop).
    pub fn more(&self) -> Vec<(Arc<Clip>, BlendRole)> {
        let run = self.run.iter().map(|c| (c.clone(), BlendRole::Gait));
        let hop = self.hop.iter().map(|c| (c.clone(), BlendRole::Hop));
        run.chain(hop).collect()
    }

    /// Every clip with its role in the blend, the walk first.
    pub fn with_roles(&self) -> Vec<(Arc<Clip>, BlendRole)> {
        std::iter::once((self.walk.clone(), BlendRole::Gait))
            .chain(self.more())
            .collect()
    }

    /// Every clip, the walk first.
    pub fn all(&self) -> Vec<Arc<Clip>> {
        std::iter::once(self.walk.clone())
            .chain(self.more().into_iter().map(|(c, _)| c))
            .collect()
    }
}

/// The shared motion-capture folder: `$GLOVE_PUPPETRY_MOCAP` if set, else `../shared/data/mocap` from the
/// working directory (a run from the repository root), else beside the repository the program was built from.
pub fn mocap_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("GLOVE_PUPPETRY_MOCAP") {
        return PathBuf::from(dir);
    }
    let here = PathBuf::from("../shared/data/mocap");
    let dir = if here.is_dir() {
        here
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mocap")
    };
    std::fs::canonicalize(&dir).unwrap_or(dir)
}

/// RobotExpressive's file name in [`mocap_dir`].
pub const EXPRESSIVE_FILE: &str = "RobotExpressive.glb";

/// RobotExpressive's clips, read once per process (every trial of a session shares them).
fn expressive_clips() -> Result<CharacterClips, String> {
    static CLIPS: OnceLock<Result<CharacterClips, String>> = OnceLock::new();
    CLIPS
        .get_or_init(|| {
            let path = mocap_dir().join(EXPRESSIVE_FILE);
            let bytes = glove_device::files::read_input(&path, glove_device::files::MAX_INPUT_BYTES)
                .map_err(|e| {
                format!(
                    "{}: {e}; RobotExpressive is read from the shared motion capture folder (set GLOVE_PUPPETRY_MOCAP to the folder that holds {EXPRESSIVE_FILE}), or pick the robot or dog character",
                    path.display()
                )
            })?;
            let label = path.display().to_string();
            let clip = |name: &str| -> Result<Arc<Clip>, String> {
                puppetry_core::load_gltf_clip_from_bytes(
                    &bytes,
                    &label,
                    &ClipSelector::Name(name.into()),
                    60.0,
                    &mut |uri| Err(format!("a .glb holds its buffers; {uri:?} is not one")),
                )
                .map(Arc::new)
                .map_err(|e| e.to_string())
            };
            Ok(CharacterClips {
                walk: clip("Walking")?,
                run: Some(clip("Running")?),
                hop: Some(clip("Jump")?),
            })
        })
        .clone()
}

impl CharacterKind {
    /// Every character, in the launcher's order.
    pub const ALL: [CharacterKind; 3] = [
        CharacterKind::Expressive,
        CharacterKind::Robot,
        CharacterKind::Dog,
    ];

    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CharacterKind::Expressive => "expressive",
            CharacterKind::Robot => "robot",
            CharacterKind::Dog => "dog",
        }
    }

    /// Name in the launcher.
    pub fn label(self) -> &'static str {
        match self {
            CharacterKind::Expressive => "RobotExpressive (walk, run, jump)",
            CharacterKind::Robot => "Box robot (walk)",
            CharacterKind::Dog => "Four-legged robot (trot)",
        }
    }

    /// Parse a name.
    ///
    /// # Errors
    /// A message listing the characters.
    pub fn parse(text: &str) -> Result<Self, String> {
        CharacterKind::ALL
            .into_iter()
            .find(|c| c.name() == text)
            .ok_or_else(|| {
                format!("unknown character {text:?}; the characters are expressive, robot and dog")
            })
    }

    /// The character's reference clips.
    ///
    /// # Errors
    /// RobotExpressive's file cannot be read or has not the clips (the message says where it was looked for).
    pub fn clips(self) -> Result<CharacterClips, String> {
        match self {
            CharacterKind::Expressive => expressive_clips(),
            CharacterKind::Robot => Ok(CharacterClips {
                walk: Arc::new(puppetry_core::tools::author::biped_walk(60.0)),
                run: None,
                hop: None,
            }),
            CharacterKind::Dog => Ok(CharacterClips {
                walk: Arc::new(puppetry_core::tools::author::quadruped_trot(60.0)),
                run: None,
                hop: None,
            }),
        }
    }

    /// Metres per clip unit of the model in the games (RobotExpressive is a giant in its file: about 4 m to the
    /// top of its head; at 0.4 it is 1.6 m, within the games' 1.7 m capsule, and walks at 1.3 m/s).
    pub fn scale(self) -> f32 {
        match self {
            CharacterKind::Expressive => 0.4,
            CharacterKind::Robot | CharacterKind::Dog => 1.0,
        }
    }

    /// The box robots' colour.
    pub fn colour(self) -> Color {
        match self {
            CharacterKind::Robot | CharacterKind::Expressive => Color::srgb(0.85, 0.45, 0.1),
            CharacterKind::Dog => Color::srgb(0.2, 0.55, 0.85),
        }
    }
}

/// The holder of the character's model (a child of the [`crate::game::PlayerCharacter`]): carries the `Puppet` in glove
/// modes and a [`ClipPlayback`] in keyboard modes.
#[derive(Component, Debug)]
pub struct CharacterModel;

/// Plays the walk in place at the character's speed (keyboard mode's animation), settling into the clip's
/// mean pose when the character stands.
#[derive(Component)]
pub struct ClipPlayback {
    clip: Arc<Clip>,
    joints: Option<PuppetJoints>,
    time: f64,
    speed: f64,
    pose: Pose,
    rest: Pose,
    scale: f32,
}

impl ClipPlayback {
    /// A player of `clip` whose joints are found by name below its entity (once a glTF scene has spawned).
    pub fn new(clip: Arc<Clip>, scale: f32) -> Self {
        let rest = clip.mean_pose();
        ClipPlayback {
            speed: clip_speed(&clip),
            pose: rest.clone(),
            rest,
            clip,
            joints: None,
            time: 0.0,
            scale,
        }
    }
}

/// The clip's forward speed, clip units per second: its root travel over its duration, or (a clip walking in
/// place) one unit per second.
pub fn clip_speed(clip: &Clip) -> f64 {
    let (Some(first), Some(last)) = (clip.frames.first(), clip.frames.last()) else {
        return 1.0;
    };
    let (Some(a), Some(b)) = (first.translations.first(), last.translations.first()) else {
        return 1.0;
    };
    let d = ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
    let t = clip.duration() - clip.frame_time;
    if t > 0.0 && d > 1e-6 { d / t } else { 1.0 }
}

/// Spawn the character's model below a new [`CharacterModel`] holder, a child of `player` with its feet on the
/// ground. With `visuals` the model is drawn (RobotExpressive's scene from the asset server, the box robots'
/// boxes); without (headless) it is the bare skeleton, which the puppet drives all the same. Returns the holder.
pub fn spawn_model(
    commands: &mut Commands,
    kind: CharacterKind,
    clip: &Clip,
    player: Entity,
    visuals: Option<ModelVisuals<'_>>,
) -> Entity {
    let scale = kind.scale();
    let holder = commands
        .spawn((
            CharacterModel,
            Transform::from_xyz(0.0, -crate::game::CENTER_HEIGHT, 0.0),
            Visibility::default(),
            ChildOf(player),
        ))
        .id();
    // The puppet shows its clip in place at the clip's mean root position: move the model so that this is the
    // capsule's centre (a clip that travels, like the box robots' walk, would otherwise walk half a stride
    // away from where it collides).
    let [mx, _, mz] = clip.mean_translation(0);
    let centre = Vec3::new(-mx as f32, 0.0, -mz as f32) * scale;
    let model = commands
        .spawn((
            Name::new("character model"),
            Transform::from_translation(centre).with_scale(Vec3::splat(scale)),
            Visibility::default(),
            ChildOf(holder),
        ))
        .id();
    match (kind, visuals) {
        (CharacterKind::Expressive, Some(v)) => {
            let scene = v.assets.load(
                bevy::gltf::GltfAssetLabel::Scene(0)
                    .from_asset(format!("{MOCAP_SOURCE}://{EXPRESSIVE_FILE}")),
            );
            commands.entity(model).insert(WorldAssetRoot(scene));
        }
        (_, Some(v)) => {
            let top = crate::robots::spawn_robot(
                commands,
                v.meshes,
                v.materials,
                &clip.skeleton,
                1.0,
                kind.colour(),
            )[0];
            commands.entity(top).insert(ChildOf(model));
        }
        (_, None) => {
            let top = puppetry::spawn_skeleton(commands, &clip.skeleton, 1.0);
            commands.entity(top).insert(ChildOf(model));
        }
    }
    holder
}

/// The asset source the games register for [`mocap_dir`] (`mocap://RobotExpressive.glb`).
pub const MOCAP_SOURCE: &str = "mocap";

/// Register [`MOCAP_SOURCE`], the asset source of [`mocap_dir`] that RobotExpressive's scene is loaded from.
/// Call it before adding `AssetPlugin` (`DefaultPlugins`).
pub fn register_mocap_source(app: &mut App) {
    use bevy::asset::{AssetApp, io::AssetSourceBuilder};
    let dir = mocap_dir();
    app.register_asset_source(
        MOCAP_SOURCE,
        AssetSourceBuilder::platform_default(&dir.display().to_string(), None),
    );
}

/// What drawing a model needs.
pub struct ModelVisuals<'a> {
    /// Loads RobotExpressive's scene.
    pub assets: &'a AssetServer,
    /// The box robots' meshes.
    pub meshes: &'a mut Assets<Mesh>,
    /// The box robots' materials.
    pub materials: &'a mut Assets<StandardMaterial>,
}

/// A puppet of the character's clips: the walk, then the run and the hop where it has them.
pub fn puppet_of(clips: &CharacterClips, kind: CharacterKind) -> Puppet {
    let mut puppet = Puppet::new(clips.walk.clone());
    for (clip, role) in clips.more() {
        puppet = match role {
            BlendRole::Gait => puppet.with_gait(clip),
            BlendRole::Hop => puppet.with_hop(clip),
        };
    }
    puppet.metres_per_unit = kind.scale();
    puppet
}

/// Keyboard mode's animation: the walk in place, at a rate that matches the character's speed; standing, the
/// character settles into the walk's mean pose (walking slowly, part way).
pub(crate) fn play_clips(
    time: Res<Time>,
    players: Query<&crate::game::CharacterMotion, With<crate::game::PlayerCharacter>>,
    mut clips: Query<(Entity, &mut ClipPlayback, &ChildOf)>,
    children: Query<&Children>,
    names: Query<&Name>,
    mut transforms: Query<&mut Transform>,
) {
    for (entity, mut player, parent) in &mut clips {
        let Ok(motion) = players.get(parent.parent()) else {
            continue;
        };
        if player.joints.is_none() {
            player.joints = puppetry::find_joints(entity, &player.clip.skeleton, &children, &names);
        }
        // The clip's speed in metres per second at this model's scale.
        let rate = f64::from(motion.speed) / (player.speed * f64::from(player.scale));
        player.time += time.delta_secs_f64() * rate;
        let walk = f64::from((motion.speed / 0.4).clamp(0.0, 1.0));
        let p = &mut *player;
        p.clip.sample(p.time, true, &mut p.pose);
        for (j, (r, t)) in p
            .pose
            .rotations
            .iter_mut()
            .zip(p.pose.translations.iter_mut())
            .enumerate()
        {
            *r = p.rest.rotations[j].slerp(*r, walk);
            let rest = p.rest.translations[j];
            for (k, v) in t.iter_mut().enumerate() {
                *v = rest[k] + (*v - rest[k]) * walk;
            }
        }
        // In place: the root keeps its mean position on the ground plane.
        if let Some(root) = p.pose.translations.first_mut() {
            (root[0], root[2]) = (p.rest.translations[0][0], p.rest.translations[0][2]);
        }
        if let Some(joints) = &p.joints {
            puppetry::write_pose(&p.pose, &p.clip.skeleton, joints, 1.0, &mut transforms);
        }
    }
}
