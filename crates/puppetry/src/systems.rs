use crate::components::{CalibrationFit, Control, PuppetJoints, Stage, StageStep};
use crate::stage::StageEvent;
use crate::{
    CalibrationAsset, CalibrationFailed, CalibrationFinished, CalibrationStarted, ClipLibrary,
    LocomotionIntent, Puppet, PuppetCommand, PuppetGlove, PuppetMode, PuppetrySettings,
};
use bevy::asset::LoadState;
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, block_on, futures_lite::future};
use glove_device::{BendRange, Finger};
use glove_input::{Glove, GloveConnected, GloveRegistry, GloveSampleEvent, GloveSettings};
use puppetry_core::blend::BlendController;
use puppetry_core::skeleton::{Pose, Skeleton};
use puppetry_core::{Calibration, CalibrationOptions, CompiledCalibration, Controller, calibrate};
use std::collections::HashMap;

use crate::convert::ToBevy;

/// Spawn a bare skeleton (one entity per joint, with `Name` and `Transform`, parented as in the skeleton) and
/// return its top entity: the root joint, or for a glTF skeleton with a parent frame
/// ([`Skeleton::parent_frame`]) an entity carrying that frame with the root joint below it, as in the file.
/// Offsets are multiplied by `scale` (give the same value as [`Puppet::joint_units`]).
pub fn spawn_skeleton(commands: &mut Commands, skeleton: &Skeleton, scale: f32) -> Entity {
    let (top, _) = spawn_skeleton_parts(commands, skeleton, scale);
    top
}

/// A bare skeleton of `clip` ([`spawn_skeleton`], at scale 1) with a [`Puppet::new`] of the clip on its top
/// entity: a puppet without a character mesh, for tests, benchmarks and tools. Returns the top entity.
pub fn spawn_puppet(commands: &mut Commands, clip: std::sync::Arc<puppetry_core::Clip>) -> Entity {
    let top = spawn_skeleton(commands, &clip.skeleton, 1.0);
    commands.entity(top).insert(Puppet::new(clip));
    top
}

/// [`spawn_skeleton`], returning every joint's entity in skeleton order (to attach meshes to bones). The first
/// is the root joint, which for a skeleton with a parent frame is not the top entity (see [`spawn_skeleton`]).
pub fn spawn_skeleton_joints(
    commands: &mut Commands,
    skeleton: &Skeleton,
    scale: f32,
) -> Vec<Entity> {
    spawn_skeleton_parts(commands, skeleton, scale).1
}

fn spawn_skeleton_parts(
    commands: &mut Commands,
    skeleton: &Skeleton,
    scale: f32,
) -> (Entity, Vec<Entity>) {
    let frame_entity = skeleton.parent_frame.map(|f| {
        let t = f.translation;
        commands
            .spawn((
                Name::new("parent frame"),
                Transform {
                    translation: t.to_bevy() * scale,
                    rotation: f.rotation.to_bevy(),
                    scale: Vec3::splat(f.scale as f32),
                },
            ))
            .id()
    });
    let mut entities: Vec<Entity> = Vec::with_capacity(skeleton.len());
    for (k, j) in skeleton.joints.iter().enumerate() {
        let (offset, _) = skeleton.file_local(k, j.offset, puppetry_core::DQuat::IDENTITY);
        let t = offset.to_bevy() * scale;
        let mut e = commands.spawn((Name::new(j.name.clone()), Transform::from_translation(t)));
        match (j.parent, frame_entity) {
            (Some(p), _) => {
                e.insert(ChildOf(entities[p]));
            }
            (None, Some(top)) => {
                e.insert(ChildOf(top));
            }
            (None, None) => {}
        }
        entities.push(e.id());
    }
    (frame_entity.unwrap_or(entities[0]), entities)
}

/// Give each puppet whose clip is an asset ([`Puppet::from_asset`]) its clip once loaded, and again when the
/// file changes (hot reload): the joints are bound anew and the puppet starts over in the calibration stage (a
/// calibration is made for one clip; a saved one is left out). A failed load is reported once.
pub(crate) fn resolve_clip_assets(
    mut commands: Commands,
    libraries: Res<Assets<ClipLibrary>>,
    server: Res<AssetServer>,
    mut events: MessageReader<AssetEvent<ClipLibrary>>,
    mut puppets: Query<(Entity, &mut Puppet, &mut PuppetMode)>,
    mut failed: MessageWriter<CalibrationFailed>,
    mut reported: Local<std::collections::HashSet<Entity>>,
) {
    let changed: Vec<AssetId<ClipLibrary>> = events
        .read()
        .filter_map(|e| match e {
            AssetEvent::Modified { id } => Some(*id),
            _ => None,
        })
        .collect();
    'puppets: for (entity, mut puppet, mut mode) in &mut puppets {
        // A puppet without clip assets is always ready, so it stops here too.
        let reload = puppet.clip_ready
            && puppet
                .clip_sources()
                .any(|(_, s)| changed.contains(&s.library.id()));
        if puppet.clip_ready && !reload {
            continue;
        }
        let mut clips = Vec::new();
        for (i, source) in puppet.clip_sources() {
            let id = source.library.id();
            let wanted = source.clip.as_deref();
            let Some(library) = libraries.get(id) else {
                if let LoadState::Failed(err) = server.load_state(id)
                    && reported.insert(entity)
                {
                    let error = format!("the reference clip could not be loaded: {err}");
                    warn!("puppet {entity}: {error}");
                    failed.write(CalibrationFailed {
                        puppet: entity,
                        error,
                    });
                }
                continue 'puppets;
            };
            let Some(clip) = library.get(wanted) else {
                if reported.insert(entity) {
                    let names: Vec<&str> = library.names().collect();
                    let error = format!(
                        "the reference clip file has no clip {:?}; it has {}",
                        wanted.unwrap_or(""),
                        names.join(", ")
                    );
                    warn!("puppet {entity}: {error}");
                    failed.write(CalibrationFailed {
                        puppet: entity,
                        error,
                    });
                }
                continue 'puppets;
            };
            clips.push((i, clip.clone()));
        }
        if reload {
            info!("puppet {entity}: a reference clip changed on disk; calibrating again");
            puppet.calibration = None;
        }
        reported.remove(&entity);
        for (i, clip) in clips {
            puppet.set_clip(i, clip);
        }
        puppet.clip_ready = true;
        *mode = PuppetMode::Starting;
        commands.entity(entity).remove::<PuppetJoints>();
    }
}

/// The entities of `skeleton`'s joints among `root` and its descendants, by `Name` (the first of a name), once
/// most of them are there (`None` before: a glTF scene spawns its nodes a few frames after its root). A joint
/// not found stays `None` and is left still. For a game's own playback of a clip on a character (see
/// [`write_pose`]).
pub fn find_joints(
    root: Entity,
    skeleton: &Skeleton,
    children: &Query<&Children>,
    names: &Query<&Name>,
) -> Option<PuppetJoints> {
    let mut by_name: HashMap<&str, Entity> = HashMap::new();
    for e in std::iter::once(root).chain(children.iter_descendants(root)) {
        if let Ok(n) = names.get(e) {
            by_name.entry(n.as_str()).or_insert(e);
        }
    }
    let joints: Vec<Option<Entity>> = skeleton
        .joints
        .iter()
        .map(|j| by_name.get(j.name.as_str()).copied())
        .collect();
    let found = joints.iter().filter(|j| j.is_some()).count();
    (found * 2 >= joints.len() && found > 0).then_some(PuppetJoints(joints))
}

/// Find each puppet's joints among its descendants by name (including the puppet itself).
pub(crate) fn bind_joints(
    mut commands: Commands,
    puppets: Query<(Entity, &Puppet), Without<PuppetJoints>>,
    children: Query<&Children>,
    names: Query<&Name>,
) {
    for (entity, puppet) in &puppets {
        if !puppet.clip_ready {
            continue;
        }
        if let Some(joints) = find_joints(entity, &puppet.clip.skeleton, &children, &names) {
            let missing = joints.0.iter().filter(|j| j.is_none()).count();
            if missing > 0 {
                warn!(
                    "puppet {entity}: {missing} of {} joints not found by name; they stay still",
                    joints.0.len()
                );
            }
            commands.entity(entity).insert(joints);
        }
    }
}

/// Start each new puppet: under control from its saved calibrations once loaded (the profile's calibration
/// of each of its clips), else in the calibration stage for the clips the profile lacks.
pub(crate) fn load_calibrations(
    assets: Res<Assets<CalibrationAsset>>,
    server: Res<AssetServer>,
    settings: Res<PuppetrySettings>,
    mut puppets: Query<(Entity, &Puppet, &mut PuppetMode)>,
    mut started: MessageWriter<CalibrationStarted>,
) {
    for (entity, puppet, mut mode) in &mut puppets {
        if !matches!(*mode, PuppetMode::Starting) || !puppet.clip_ready {
            continue;
        }
        let n = puppet.clip_count();
        let mut loaded: Vec<Option<CompiledCalibration>> = vec![None; n];
        let mut bend_range = None;
        if let Some(handle) = &puppet.calibration {
            if let Some(asset) = assets.get(handle) {
                bend_range = asset.bend_range();
                for (i, slot) in loaded.iter_mut().enumerate() {
                    let name = puppet.clip_at(i).map(|(c, _)| c.name.as_str());
                    *slot = name.and_then(|n| asset.compiled_for(n)).cloned();
                }
                // A lone calibration given to a one-clip puppet is for that clip, whatever its name.
                if n == 1 && loaded[0].is_none() && asset.all_compiled().len() == 1 {
                    loaded[0] = Some(asset.compiled().clone());
                }
                if loaded.iter().all(Option::is_some) {
                    let controllers = loaded
                        .into_iter()
                        .flatten()
                        .map(Controller::from_compiled)
                        .collect();
                    match blended(puppet, controllers, &settings) {
                        Ok(controller) => {
                            info!(
                                "puppet {entity}: loaded calibration for {}",
                                controller
                                    .calibrations()
                                    .map(|c| format!("{:?}", c.clip_name))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            );
                            *mode = PuppetMode::Controlling(Box::new(Control {
                                controller,
                                bend_range,
                                last: None,
                                last_seen: 0.0,
                            }));
                            continue;
                        }
                        Err(e) => {
                            warn!(
                                "puppet {entity}: saved calibrations cannot be used ({e}); calibrating"
                            );
                            loaded = vec![None; n];
                        }
                    }
                }
            } else {
                match server.load_state(handle.id()) {
                    LoadState::Failed(err) => warn!(
                        "puppet {entity}: saved calibration could not be loaded ({err}); calibrating"
                    ),
                    _ => continue,
                }
            }
        }
        let accepted = loaded
            .into_iter()
            .map(|c| c.map(|c| c.calibration().clone()))
            .collect();
        *mode = begin_stage(
            entity,
            puppet,
            &settings,
            accepted,
            bend_range,
            &mut started,
        );
    }
}

/// The puppet's clips' controllers blended, in clip order, with their roles; their feet planted as the
/// settings say (or as each calibration says).
fn blended(
    puppet: &Puppet,
    controllers: Vec<Controller>,
    settings: &PuppetrySettings,
) -> Result<BlendController, puppetry_core::blend::BlendError> {
    let members = controllers
        .into_iter()
        .enumerate()
        .map(|(i, mut c)| {
            if let Some(on) = settings.plant_feet {
                c.set_foot_planting(on);
            }
            (c, puppet.clip_at(i).map_or(Default::default(), |(_, r)| r))
        })
        .collect();
    BlendController::with_roles(members)
}

/// Whether a puppet's stage measures the bend range first: it has a profile to save, the profile has none,
/// and the settings measure one.
fn measures_bend_range(
    puppet: &Puppet,
    settings: &PuppetrySettings,
    known: Option<BendRange>,
) -> bool {
    puppet.profile.is_some() && known.is_none() && settings.bend_range_seconds > 0.0
}

/// The calibration stage for the first clip without a calibration in `accepted` (by clip index), after the
/// bend-range steps where they are needed.
fn begin_stage(
    entity: Entity,
    puppet: &Puppet,
    settings: &PuppetrySettings,
    mut accepted: Vec<Option<Calibration>>,
    bend_range: Option<BendRange>,
    started: &mut MessageWriter<CalibrationStarted>,
) -> PuppetMode {
    accepted.resize(puppet.clip_count(), None);
    let index = accepted.iter().position(Option::is_none).unwrap_or(0);
    let (clip, _) = puppet
        .clip_at(index)
        .unwrap_or((&puppet.clip, Default::default()));
    let step = if measures_bend_range(puppet, settings, bend_range) {
        StageStep::OpenHand(settings.bend_range_seconds)
    } else {
        StageStep::Countdown(settings.countdown)
    };
    let mut stage = Stage::for_clip(step, clip, index);
    stage.accepted = accepted;
    stage.bend_range = bend_range;
    started.write(CalibrationStarted {
        puppet: entity,
        clip: clip.name.clone(),
    });
    PuppetMode::Calibrating(Box::new(stage))
}

/// Give each puppet's glove the player's bend range (measured in the stage or loaded with the profile).
pub(crate) fn give_bend_ranges(
    registry: Res<GloveRegistry>,
    gloves: Query<(Entity, Has<GloveConnected>), With<Glove>>,
    puppets: Query<(&Puppet, &PuppetMode)>,
    mut glove_settings: Query<&mut GloveSettings>,
) {
    for (puppet, mode) in &puppets {
        let Some(range) = mode.bend_range() else {
            continue;
        };
        if let Some(glove) = resolve_glove(puppet.glove, &registry, &gloves)
            && let Ok(mut settings) = glove_settings.get_mut(glove)
            && settings.bend_range != Some(range)
        {
            settings.bend_range = Some(range);
        }
    }
}

/// Resolve a puppet's glove to an entity.
fn resolve_glove(
    which: PuppetGlove,
    registry: &GloveRegistry,
    gloves: &Query<(Entity, Has<GloveConnected>), With<Glove>>,
) -> Option<Entity> {
    match which {
        PuppetGlove::Entity(e) => Some(e),
        PuppetGlove::Id(id) => registry.entity(id),
        PuppetGlove::Any => gloves.iter().find(|(_, c)| *c).map(|(e, _)| e),
    }
}

/// Accept, retry, recalibrate.
pub(crate) fn handle_commands(
    mut commands: MessageReader<PuppetCommand>,
    settings: Res<PuppetrySettings>,
    mut puppets: Query<(&Puppet, &mut PuppetMode)>,
    mut started: MessageWriter<CalibrationStarted>,
) {
    for cmd in commands.read() {
        let (PuppetCommand::Accept(e) | PuppetCommand::Retry(e) | PuppetCommand::Recalibrate(e)) =
            *cmd;
        let Ok((puppet, mut mode)) = puppets.get_mut(e) else {
            continue;
        };
        match cmd {
            PuppetCommand::Accept(_) => {
                if let PuppetMode::Calibrating(stage) = &mut *mode
                    && let Some(cal) = stage.pending.take()
                {
                    accept(e, puppet, &mut mode, cal, &settings, &mut started);
                }
            }
            PuppetCommand::Retry(_) => {
                // The clip being calibrated again, keeping the clips accepted before it and the bend range.
                let accepted = match &*mode {
                    PuppetMode::Calibrating(s) => s.accepted.clone(),
                    _ => Vec::new(),
                };
                let range = mode.bend_range();
                *mode = begin_stage(e, puppet, &settings, accepted, range, &mut started);
            }
            PuppetCommand::Recalibrate(_) => {
                // Every clip again; the player's hand has not changed, so the bend range stays.
                let range = mode.bend_range();
                *mode = begin_stage(e, puppet, &settings, Vec::new(), range, &mut started);
            }
        }
    }
}

/// An accepted calibration of the stage's clip: the stage goes on to the next clip without one, or, with every
/// clip calibrated, the profile is saved and control starts.
fn accept(
    entity: Entity,
    puppet: &Puppet,
    mode: &mut PuppetMode,
    cal: Calibration,
    settings: &PuppetrySettings,
    started: &mut MessageWriter<CalibrationStarted>,
) {
    let PuppetMode::Calibrating(stage) = mode else {
        return;
    };
    let mut accepted = std::mem::take(&mut stage.accepted);
    accepted.resize(puppet.clip_count(), None);
    let index = stage.clip_index.min(accepted.len() - 1);
    accepted[index] = Some(cal);
    let bend_range = stage.bend_range;
    if accepted.iter().any(Option::is_none) {
        let mut next = begin_stage(entity, puppet, settings, accepted, bend_range, started);
        // The bend range was measured (or skipped) before the first clip: the next clip starts counting down.
        if let PuppetMode::Calibrating(s) = &mut next {
            s.step = StageStep::Countdown(settings.countdown);
        }
        *mode = next;
        return;
    }
    let cals: Vec<Calibration> = accepted.into_iter().flatten().collect();
    if let Some(path) = &puppet.profile {
        let saved = if cals.len() == 1 && bend_range.is_none() {
            cals[0].save(path).map_err(|e| e.to_string())
        } else {
            puppetry_core::Profile::new(bend_range, cals.clone())
                .save(path)
                .map_err(|e| e.to_string())
        };
        match saved {
            Ok(()) => info!("puppet {entity}: calibration saved to {}", path.display()),
            Err(e) => error!("puppet {entity}: {e}"),
        }
    }
    match blended(
        puppet,
        cals.into_iter().map(Controller::new).collect(),
        settings,
    ) {
        Ok(controller) => {
            *mode = PuppetMode::Controlling(Box::new(Control {
                controller,
                bend_range,
                last: None,
                last_seen: 0.0,
            }));
        }
        Err(e) => {
            error!("puppet {entity}: {e}");
            stage.step = StageStep::Failed(e.to_string());
        }
    }
}

/// A fit's result into the stage: the report to review, or the failure and its message.
fn finish_fit(
    entity: Entity,
    clip: &str,
    stage: &mut Stage,
    result: Result<puppetry_core::Calibration, puppetry_core::CalibrationError>,
    finished: &mut MessageWriter<CalibrationFinished>,
    failed: &mut MessageWriter<CalibrationFailed>,
) {
    match result {
        Ok(cal) => {
            let report = cal.report();
            info!("puppet {entity}: calibrated\n{report}");
            finished.write(CalibrationFinished {
                puppet: entity,
                clip: clip.to_owned(),
                report: report.clone(),
                quality_degrees: cal.quality.rms_degrees,
            });
            stage.step = StageStep::Review(report);
            stage.pending = Some(cal);
        }
        Err(e) => {
            warn!("puppet {entity}: calibration failed: {e}");
            failed.write(CalibrationFailed {
                puppet: entity,
                error: e.to_string(),
            });
            stage.step = StageStep::Failed(e.to_string());
        }
    }
}

/// The calibration stage: loop the clip on the puppet, count down, record the mimicry, fit (off the frame,
/// unless [`PuppetrySettings::fit_off_frame`] is off).
#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
pub(crate) fn run_calibration_stage(
    time: Res<Time>,
    settings: Res<PuppetrySettings>,
    registry: Res<GloveRegistry>,
    gloves: Query<(Entity, Has<GloveConnected>), With<Glove>>,
    mut samples: MessageReader<GloveSampleEvent>,
    mut new: Local<Vec<(Entity, glove_device::GloveSample)>>,
    mut mine: Local<Vec<glove_device::GloveSample>>,
    mut puppets: Query<(Entity, &Puppet, &mut PuppetMode, Option<&PuppetJoints>)>,
    mut transforms: Query<&mut Transform>,
    mut finished: MessageWriter<CalibrationFinished>,
    mut failed: MessageWriter<CalibrationFailed>,
    mut commands: Commands,
    mut fits: Query<&mut CalibrationFit>,
    mut started: MessageWriter<CalibrationStarted>,
) {
    // This frame's samples, in a buffer kept between frames.
    new.clear();
    new.extend(samples.read().map(|s| (s.entity, s.sample)));
    let new = &*new;
    let dt = time.delta_secs_f64();
    for (entity, puppet, mut mode, joints) in &mut puppets {
        let PuppetMode::Calibrating(stage) = &mut *mode else {
            continue;
        };
        let Some((clip, _)) = puppet.clip_at(stage.clip_index) else {
            continue;
        };
        let glove = resolve_glove(puppet.glove, &registry, &gloves);
        mine.clear();
        mine.extend(
            new.iter()
                .filter(|(e, _)| Some(*e) == glove)
                .map(|(_, s)| *s),
        );
        match stage.advance(dt, &mine, &settings) {
            StageEvent::None => {}
            StageEvent::BendRangeMeasured(range) => info!(
                "puppet {entity}: bend range index {}..{}, middle {}..{}",
                range.min[Finger::Index.index()],
                range.max[Finger::Index.index()],
                range.min[Finger::Middle.index()],
                range.max[Finger::Middle.index()]
            ),
            StageEvent::BendRangeFailed(error) => {
                warn!("puppet {entity}: bend range: {error}");
                failed.write(CalibrationFailed {
                    puppet: entity,
                    error,
                });
            }
            StageEvent::Fit(rec) => {
                if settings.fit_off_frame {
                    let clip = clip.clone();
                    let task = AsyncComputeTaskPool::get().spawn(async move {
                        calibrate(&clip, &rec, &CalibrationOptions::default())
                    });
                    commands.entity(entity).insert(CalibrationFit(task));
                } else {
                    let result = calibrate(clip, &rec, &CalibrationOptions::default());
                    finish_fit(
                        entity,
                        &clip.name,
                        stage,
                        result,
                        &mut finished,
                        &mut failed,
                    );
                }
            }
        }
        if matches!(stage.step, StageStep::Fitting)
            && let Ok(mut fit) = fits.get_mut(entity)
            && let Some(result) = block_on(future::poll_once(&mut fit.0))
        {
            commands.entity(entity).remove::<CalibrationFit>();
            finish_fit(
                entity,
                &clip.name,
                stage,
                result,
                &mut finished,
                &mut failed,
            );
        }
        // The reference clip loops on the puppet throughout the stage.
        if let Some(joints) = joints {
            let pose = stage.loop_pose(clip);
            write_pose(
                pose,
                &clip.skeleton,
                joints,
                puppet.joint_units,
                &mut transforms,
            );
        }
        if settings.auto_accept
            && let PuppetMode::Calibrating(stage) = &mut *mode
            && let Some(cal) = stage.pending.take()
        {
            accept(entity, puppet, &mut mode, cal, &settings, &mut started);
        }
    }
}

/// Write a pose of a clip's skeleton to its joint entities' local transforms, clip units times `scale` (a glTF
/// skeleton's baked parent frame taken back out: the engine keeps the nodes above the root joint). What the
/// plugin does each frame; public for a game's own playback of a clip (a keyboard mode's walk).
pub fn write_pose(
    pose: &Pose,
    skeleton: &Skeleton,
    joints: &PuppetJoints,
    scale: f32,
    transforms: &mut Query<&mut Transform>,
) {
    for (j, e) in joints.0.iter().enumerate() {
        let (Some(e), Some(r), Some(t)) = (e, pose.rotations.get(j), pose.translations.get(j))
        else {
            continue;
        };
        if j >= skeleton.len() {
            continue;
        }
        let (t, r) = skeleton.file_local(j, *t, *r);
        if let Ok(mut tf) = transforms.get_mut(*e) {
            tf.rotation = r.to_bevy();
            tf.translation = t.to_bevy() * scale;
        }
    }
}

/// Feed each controlled puppet its glove's new samples (or, with none for a while, let it settle to rest),
/// and publish its locomotion intent.
pub(crate) fn run_controllers(
    time: Res<Time>,
    settings: Res<PuppetrySettings>,
    registry: Res<GloveRegistry>,
    gloves: Query<(Entity, Has<GloveConnected>), With<Glove>>,
    mut samples: MessageReader<GloveSampleEvent>,
    mut new: Local<Vec<(Entity, glove_device::GloveSample)>>,
    mut puppets: Query<(&Puppet, &mut PuppetMode, &mut LocomotionIntent)>,
) {
    // This frame's samples, in a buffer kept between frames.
    new.clear();
    new.extend(samples.read().map(|s| (s.entity, s.sample)));
    let new = &*new;
    let now = time.elapsed_secs_f64();
    let dt = time.delta_secs_f64();
    // Puppets are independent: their controllers run in parallel (as Bevy's animation players do).
    puppets
        .par_iter_mut()
        .for_each(|(puppet, mut mode, mut intent)| {
            let PuppetMode::Controlling(control) = &mut *mode else {
                return;
            };
            let glove = resolve_glove(puppet.glove, &registry, &gloves);
            let connected = glove.is_some_and(|g| gloves.get(g).is_ok_and(|(_, c)| c));
            let mut fed = false;
            if let Some(g) = glove {
                for (_, s) in new.iter().filter(|(e, _)| *e == g) {
                    control.controller.update(s);
                    control.last = Some(*s);
                    control.last_seen = now;
                    fed = true;
                }
            }
            let stale = now - control.last_seen > f64::from(settings.glove_timeout);
            if !fed && (stale || !connected) {
                // No input: keep the controller's clock running on the last sample so it settles into rest.
                if let Some(mut last) = control.last {
                    last.time += dt;
                    control.controller.update(&last);
                    control.last = Some(last);
                }
            }
            let out = control.controller.output();
            *intent = LocomotionIntent {
                speed: out.speed as f32 * puppet.metres_per_unit,
                turn_rate: (out.turn_rate as f32).to_radians(),
                hop: out.hop as f32,
                moving: out.moving,
                glove_active: connected && !stale,
            };
        });
}

/// Write each controlled puppet's pose to its joints' transforms.
pub(crate) fn write_joint_transforms(
    puppets: Query<(&Puppet, &PuppetMode, &PuppetJoints)>,
    mut transforms: Query<&mut Transform>,
) {
    for (puppet, mode, joints) in &puppets {
        if let PuppetMode::Controlling(control) = mode {
            write_pose(
                &control.output().pose,
                &puppet.clip.skeleton,
                joints,
                puppet.joint_units,
                &mut transforms,
            );
        }
    }
}
