//! Headless tests of `PuppetryPlugin` (`MinimalPlugins`, manual time steps, a mock glove fed mimicry).

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use glove_device::{FilterSettings, GloveSample, Recording};
use glove_input::{GloveInputPlugin, mock};
use puppetry::ToBevy;
use puppetry::prelude::*;
use puppetry::{PuppetJoints, StageStep, spawn_skeleton};
use puppetry_core::analysis::analyse_clip;
use puppetry_core::looping::make_loop;
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{Clip, Controller};
use std::sync::Arc;
use std::time::Duration;

mod assets;

const DT: f64 = 1.0 / 60.0;

fn walk_loop() -> Option<Arc<Clip>> {
    let clip = puppetry_core::load_bvh(puppetry_testdata::mocap("02_01.bvh")?, Default::default())
        .unwrap();
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    Some(Arc::new(make_loop(&clip, &a).unwrap().clip))
}

fn mimicry(clip: &Clip, seconds: f64) -> Recording {
    let a = analyse_clip(clip, &Default::default()).unwrap();
    synthesize_mimic(
        clip,
        &a,
        &MimicSettings {
            seconds,
            ..Default::default()
        },
    )
    .unwrap()
}

fn app(asset_dir: &std::path::Path, settings: PuppetrySettings) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(bevy::asset::AssetPlugin {
            file_path: asset_dir.display().to_string(),
            ..Default::default()
        })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            DT,
        )))
        .add_plugins(GloveInputPlugin::empty().with_filter(FilterSettings {
            enabled: false,
            ..Default::default()
        }))
        .add_plugins(PuppetryPlugin { settings });
    crate::deny_ambiguities(&mut app);
    app.finish();
    app
}

fn spawn_puppet(app: &mut App, clip: &Arc<Clip>) -> Entity {
    let world = app.world_mut();
    let root = puppetry::spawn_puppet(&mut world.commands(), clip.clone());
    world.flush();
    root
}

fn joint(app: &App, puppet: Entity, name: &str, clip: &Clip) -> Entity {
    let joints = app
        .world()
        .get::<PuppetJoints>(puppet)
        .expect("joints bound");
    joints.0[clip.skeleton.find(name).unwrap()].unwrap()
}

/// Feed one mimicry sample per frame (sample time = frame time) and update.
fn step(app: &mut App, sample: GloveSample, t: f64) {
    let mut s = sample;
    s.time = t;
    mock::push_sample(app.world_mut(), 0, s);
    app.update();
}

fn mode_name(app: &App, puppet: Entity) -> &'static str {
    match app.world().get::<PuppetMode>(puppet).unwrap() {
        PuppetMode::Starting => "starting",
        PuppetMode::Calibrating(_) => "calibrating",
        PuppetMode::Controlling(_) => "controlling",
    }
}

#[test]
fn the_stage_calibrates_from_mimicry_and_the_joints_follow_the_fingers() {
    let Some(clip) = walk_loop() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(
        dir.path(),
        PuppetrySettings {
            countdown: 1.0,
            record_cycles: 7.0,
            auto_accept: true,
            ..Default::default()
        },
    );
    let puppet = spawn_puppet(&mut app, &clip);
    app.world_mut().get_mut::<Puppet>(puppet).unwrap().profile =
        Some(dir.path().join("player.calibration.ron"));
    mock::connect(app.world_mut(), 0);
    let rec = mimicry(&clip, 14.0);
    let mut frame = 0;
    // The fit runs off the frame: frames keep coming (the mimicry goes on) until it is done.
    let started = std::time::Instant::now();
    let mut fitting_frames = 0;
    while mode_name(&app, puppet) != "controlling" && started.elapsed().as_secs() < 60 {
        step(
            &mut app,
            rec.samples[frame % rec.samples.len()],
            frame as f64 * DT,
        );
        frame += 1;
        if let PuppetMode::Calibrating(stage) = app.world().get::<PuppetMode>(puppet).unwrap()
            && stage.step == StageStep::Fitting
        {
            fitting_frames += 1;
        }
    }
    assert!(fitting_frames > 0, "the stage never showed the fit");
    assert_eq!(
        mode_name(&app, puppet),
        "controlling",
        "no calibration after {frame} frames"
    );
    assert!(
        dir.path().join("player.calibration.ron").is_file(),
        "accepted calibration saved"
    );
    // Now the left knee follows the index finger: extended finger (leg forward, swing) vs bent (stance).
    let knee = joint(&app, puppet, "LeftLeg", &clip);
    let mut angles = Vec::new();
    for i in 0..240 {
        let s = rec.samples[(frame + i) % rec.samples.len()];
        step(&mut app, s, (frame + i) as f64 * DT);
        angles.push(app.world().get::<Transform>(knee).unwrap().rotation);
    }
    let spread = angles
        .iter()
        .map(|q| q.angle_between(angles[0]))
        .fold(0.0f32, f32::max);
    assert!(spread > 0.3, "the knee barely moved: {spread} rad");
    let intent = app.world().get::<LocomotionIntent>(puppet).unwrap();
    assert!(intent.moving && intent.speed > 0.0, "{intent:?}");
}

#[test]
fn a_failed_calibration_stays_in_the_stage_with_its_message() {
    let Some(clip) = walk_loop() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(
        dir.path(),
        PuppetrySettings {
            countdown: 0.5,
            record_cycles: 3.0,
            auto_accept: true,
            ..Default::default()
        },
    );
    let puppet = spawn_puppet(&mut app, &clip);
    mock::connect(app.world_mut(), 0);
    app.init_resource::<Failures>()
        .add_systems(Update, record_failures.after(PuppetrySystems::Calibration));
    let started = std::time::Instant::now();
    let mut i = 0;
    while (i < 300 || app.world().resource::<Failures>().0.is_empty())
        && started.elapsed().as_secs() < 60
    {
        step(
            &mut app,
            GloveSample::from_raw_bends(0.0, [30, 20, 20, 40, 40]),
            i as f64 * DT,
        );
        i += 1;
    }
    assert_eq!(mode_name(&app, puppet), "calibrating");
    let failures = &app.world().resource::<Failures>().0;
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(failures[0].contains("barely moved"), "{}", failures[0]);
    // Retry restarts the stage.
    app.world_mut().write_message(PuppetCommand::Retry(puppet));
    app.update();
    let PuppetMode::Calibrating(stage) = app.world().get::<PuppetMode>(puppet).unwrap() else {
        panic!()
    };
    assert!(matches!(stage.step, puppetry::StageStep::Countdown(_)));
}

#[derive(Resource, Default)]
struct Failures(Vec<String>);

fn record_failures(mut r: MessageReader<CalibrationFailed>, mut f: ResMut<Failures>) {
    f.0.extend(r.read().map(|e| e.error.clone()));
}

fn calibrated(clip: &Clip) -> puppetry_core::Calibration {
    puppetry_core::calibrate(clip, &mimicry(clip, 12.0), &Default::default()).unwrap()
}

#[test]
fn a_saved_calibration_loads_through_the_asset_system_and_skips_the_stage() {
    let Some(clip) = walk_loop() else { return };
    let dir = tempfile::tempdir().unwrap();
    calibrated(&clip)
        .save(dir.path().join("walk.calibration.ron"))
        .unwrap();
    let mut app = app(dir.path(), PuppetrySettings::default());
    let puppet = spawn_puppet(&mut app, &clip);
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load("walk.calibration.ron");
    app.world_mut()
        .get_mut::<Puppet>(puppet)
        .unwrap()
        .calibration = Some(handle);
    for _ in 0..200 {
        app.update();
        if mode_name(&app, puppet) != "starting" {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(mode_name(&app, puppet), "controlling");
}

/// An app with one puppet of `clip` under control from `cal` (saved in `dir`, loaded through the asset
/// system) and glove 0 connected.
fn controlled(
    clip: &Arc<Clip>,
    cal: &puppetry_core::Calibration,
    dir: &std::path::Path,
    settings: PuppetrySettings,
) -> (App, Entity) {
    cal.save(dir.join("walk.calibration.ron")).unwrap();
    let mut app = app(dir, settings);
    let puppet = spawn_puppet(&mut app, clip);
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load("walk.calibration.ron");
    app.world_mut()
        .get_mut::<Puppet>(puppet)
        .unwrap()
        .calibration = Some(handle);
    mock::connect(app.world_mut(), 0);
    while mode_name(&app, puppet) != "controlling" {
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    (app, puppet)
}

#[test]
fn a_sample_before_pre_update_is_in_that_frames_pose_and_disconnect_leads_to_rest() {
    let Some(clip) = walk_loop() else { return };
    let cal = calibrated(&clip);
    let dir = tempfile::tempdir().unwrap();
    let (mut app, puppet) = controlled(&clip, &cal, dir.path(), PuppetrySettings::default());
    // Drive the plugin and a bare controller with the same samples: each frame's joint rotation equals the
    // controller's output for that frame's sample.
    let mut reference = Controller::new(cal.clone());
    let rec = mimicry(&clip, 6.0);
    let knee = joint(&app, puppet, "LeftLeg", &clip);
    let k = clip.skeleton.find("LeftLeg").unwrap();
    for (i, s) in rec.samples.iter().enumerate() {
        let mut s = *s;
        s.time = 10.0 + i as f64 * DT;
        mock::push_sample(app.world_mut(), 0, s);
        app.update();
        let want = reference.update(&s).pose.rotations[k];
        let got = app.world().get::<Transform>(knee).unwrap().rotation;
        let want = want.to_bevy();
        assert!(
            got.angle_between(want) < 1e-3,
            "frame {i}: pose lags the sample"
        );
    }
    assert!(app.world().get::<LocomotionIntent>(puppet).unwrap().moving);
    // Unplug: the character settles into its rest pose and stops.
    mock::disconnect(app.world_mut(), 0, "unplugged");
    for _ in 0..180 {
        app.update();
    }
    let intent = *app.world().get::<LocomotionIntent>(puppet).unwrap();
    assert!(
        !intent.moving && !intent.glove_active && intent.speed < 0.05,
        "{intent:?}"
    );
    let rest = cal.basis.mean_rotations[k];
    let rest = rest.to_bevy();
    let got = app.world().get::<Transform>(knee).unwrap().rotation;
    assert!(
        got.angle_between(rest) < 0.05,
        "knee {} rad from rest",
        got.angle_between(rest)
    );
}

/// With the feet planted (the settings' `plant_feet`), the pose written to the joints is the planted one, in
/// the same frame as its sample.
#[test]
fn planted_feet_are_in_the_pose_of_the_samples_frame() {
    let Some(clip) = walk_loop() else { return };
    let cal = calibrated(&clip);
    assert!(!cal.feet.is_empty(), "the walk's two feet are found");
    let dir = tempfile::tempdir().unwrap();
    let settings = PuppetrySettings {
        plant_feet: Some(true),
        ..Default::default()
    };
    let (mut app, puppet) = controlled(&clip, &cal, dir.path(), settings);
    let (mut planted, mut free) = (Controller::new(cal.clone()), Controller::new(cal.clone()));
    planted.set_foot_planting(true);
    assert_eq!(planted.foot_planting(), (true, 2));
    let rec = mimicry(&clip, 6.0);
    let knee = joint(&app, puppet, "LeftLeg", &clip);
    let k = clip.skeleton.find("LeftLeg").unwrap();
    let mut differs = 0;
    for (i, s) in rec.samples.iter().enumerate() {
        let mut s = *s;
        s.time = 10.0 + i as f64 * DT;
        mock::push_sample(app.world_mut(), 0, s);
        app.update();
        let want = planted.update(&s).pose.rotations[k];
        let unplanted = free.update(&s).pose.rotations[k];
        let got = app.world().get::<Transform>(knee).unwrap().rotation;
        assert!(
            got.angle_between(want.to_bevy()) < 1e-3,
            "frame {i}: the joint is not the planted pose of its frame"
        );
        if want.angle_between(unplanted) > 1e-4 {
            differs += 1;
        }
    }
    assert!(
        differs > rec.samples.len() / 10,
        "the planter moved the knee in {differs} frames"
    );
}

/// Two puppets, two gloves: each puppet follows its own glove.
#[test]
fn several_puppets_follow_their_own_gloves() {
    let Some(clip) = walk_loop() else { return };
    let cal = calibrated(&clip);
    let dir = tempfile::tempdir().unwrap();
    cal.save(dir.path().join("walk.calibration.ron")).unwrap();
    let mut app = app(dir.path(), PuppetrySettings::default());
    let handle: Handle<CalibrationAsset> = app
        .world()
        .resource::<AssetServer>()
        .load("walk.calibration.ron");
    let puppets: Vec<Entity> = (0..2)
        .map(|slot| {
            let p = spawn_puppet(&mut app, &clip);
            let mut puppet = app.world_mut().get_mut::<Puppet>(p).unwrap();
            puppet.calibration = Some(handle.clone());
            puppet.glove = PuppetGlove::Id(mock::id(slot));
            p
        })
        .collect();
    mock::connect(app.world_mut(), 0);
    mock::connect(app.world_mut(), 1);
    while puppets.iter().any(|p| mode_name(&app, *p) != "controlling") {
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    // One asset, one compiled mapping for both puppets; each has its own controller state.
    let compiled = |p: Entity| match app.world().get::<PuppetMode>(p).unwrap() {
        PuppetMode::Controlling(c) => c.controller.primary().compiled().clone(),
        _ => unreachable!(),
    };
    assert!(compiled(puppets[0]).ptr_eq(&compiled(puppets[1])));
    let rec = mimicry(&clip, 4.0);
    for (i, s) in rec.samples.iter().enumerate() {
        let t = 10.0 + i as f64 * DT;
        let mut a = *s;
        a.time = t;
        mock::push_sample(app.world_mut(), 0, a);
        // Glove 1 holds still.
        mock::push_sample(
            app.world_mut(),
            1,
            GloveSample::from_raw_bends(t, [30, 30, 30, 40, 40]),
        );
        app.update();
    }
    let moving: Vec<bool> = puppets
        .iter()
        .map(|p| app.world().get::<LocomotionIntent>(*p).unwrap().moving)
        .collect();
    assert_eq!(moving, [true, false]);
    let knee = |p: Entity| {
        app.world()
            .get::<Transform>(joint(&app, p, "LeftLeg", &clip))
            .unwrap()
            .rotation
    };
    assert!(knee(puppets[0]).angle_between(knee(puppets[1])) > 1e-3);
}

/// CesiumMan's skeleton hangs below two rotated glTF nodes, which the core bakes into its clip. The plugin
/// spawns that frame as the skeleton's top entity and writes each joint in its parent's frame, so the joints'
/// world positions are the clip's.
#[test]
fn a_skeleton_below_rotated_nodes_takes_the_clips_world_pose() {
    let Some(path) = puppetry_testdata::mocap("CesiumMan.glb") else {
        return;
    };
    let clip = Arc::new(
        puppetry_core::load_gltf_clip(path, &puppetry_core::ClipSelector::Index(0), 60.0).unwrap(),
    );
    assert!(clip.skeleton.parent_frame.is_some());
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(dir.path(), PuppetrySettings::default());
    let top = spawn_puppet(&mut app, &clip);
    for _ in 0..20 {
        app.update();
    }
    let root = joint(&app, top, "Skeleton_torso_joint_1", &clip);
    assert_ne!(
        root, top,
        "the parent frame is an entity above the root joint"
    );
    let PuppetMode::Calibrating(stage) = app.world().get::<PuppetMode>(top).unwrap() else {
        panic!("the stage shows the clip");
    };
    let mut pose = clip.frames[0].clone();
    clip.sample(stage.clip_time, true, &mut pose);
    // Shown in place: the root's horizontal position is the clip's mean.
    let n = clip.frames.len() as f64;
    for k in [0, 2] {
        pose.translations[0][k] = clip
            .frames
            .iter()
            .map(|f| f.translations[0][k])
            .sum::<f64>()
            / n;
    }
    let (world, _) = puppetry_core::skeleton::forward_kinematics(&clip.skeleton, &pose);
    for (j, expected) in world.iter().enumerate() {
        let name = &clip.skeleton.joints[j].name;
        let e = joint(&app, top, name, &clip);
        let got = app.world().get::<GlobalTransform>(e).unwrap().translation();
        let want = expected.to_bevy();
        assert!(got.distance(want) < 1e-4, "{name}: {got} != {want}");
    }
    // Standing: the head is half a metre above the hips.
    let head = joint(&app, top, "Skeleton_neck_joint_2", &clip);
    let y = |e: Entity| {
        app.world()
            .get::<GlobalTransform>(e)
            .unwrap()
            .translation()
            .y
    };
    assert!(y(head) - y(root) > 0.4);
}

/// The stage shows the glove live from the countdown on: its trace holds the fingers' bends as they arrive and
/// keeps only the last window of them.
#[test]
fn the_stage_traces_the_fingers_live_from_the_countdown_on() {
    let Some(clip) = walk_loop() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(dir.path(), PuppetrySettings::default());
    let puppet = spawn_puppet(&mut app, &clip);
    mock::connect(app.world_mut(), 0);
    let stage = |app: &App| match app.world().get::<PuppetMode>(puppet).unwrap() {
        PuppetMode::Calibrating(stage) => {
            let points: Vec<puppetry::TracePoint> = stage.trace.points().copied().collect();
            (
                stage.step.clone(),
                stage.clip_time,
                stage.trace.window(),
                points,
            )
        }
        _ => panic!("in the stage"),
    };
    let raw = |f: usize| (f * 7 % 64) as u8;
    for f in 0..400 {
        step(
            &mut app,
            GloveSample::from_raw_bends(f as f64 * DT, [0, raw(f), 63 - raw(f), 0, 0]),
            f as f64 * DT,
        );
        if f == 30 {
            let (step, _, _, points) = stage(&app);
            assert!(matches!(step, StageStep::Countdown(_)), "{step:?}");
            assert!(points.len() >= 25, "{} points", points.len());
            let last = points.last().unwrap();
            assert_eq!(last.index, f32::from(raw(f)) / 63.0);
            assert_eq!(last.middle, f32::from(63 - raw(f)) / 63.0);
            assert_eq!(last.wrist_height, None);
        }
    }
    let (step, now, window, points) = stage(&app);
    assert!(matches!(step, StageStep::Recording(_)), "{step:?}");
    assert!(points.first().unwrap().time >= now - window - 1e-9);
    let expected = window / DT;
    assert!(
        (points.len() as f64 - expected).abs() <= 2.0,
        "{} points for a {window} s window",
        points.len()
    );
}

/// The stage loops the clip in place: the CMU walk travels forward, but on the puppet its root only bobs.
#[test]
fn the_stage_shows_the_clip_in_place() {
    let Some(clip) = walk_loop() else { return };
    let travel = clip.frames.last().unwrap().translations[0][2] - clip.frames[0].translations[0][2];
    assert!(travel.abs() > 10.0, "the clip travels ({travel} units)");
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(dir.path(), PuppetrySettings::default());
    let puppet = spawn_puppet(&mut app, &clip);
    let root = |app: &App| {
        let e = joint(app, puppet, "Hips", &clip);
        app.world().get::<Transform>(e).unwrap().translation
    };
    app.update();
    app.update();
    let first = root(&app);
    let (mut lo, mut hi) = (first.y, first.y);
    for _ in 0..60 {
        app.update();
        let now = root(&app);
        assert!(
            (now.x - first.x).abs() < 1e-4 && (now.z - first.z).abs() < 1e-4,
            "{now} vs {first}"
        );
        (lo, hi) = (lo.min(now.y), hi.max(now.y));
    }
    assert!(hi - lo > 0.1, "the hips bob ({lo}..{hi})");
}

#[test]
fn a_puppet_made_from_a_raw_take_shows_its_loop() {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let take = Arc::new(puppetry_core::load_bvh(path, Default::default()).unwrap());
    assert!(!analyse_clip(&take, &Default::default()).unwrap().loops);
    let puppet = Puppet::new(take.clone());
    // The stage shows the take's loop of two whole cycles, which calibrate() then uses unchanged.
    let shown = analyse_clip(&puppet.clip, &Default::default()).unwrap();
    assert!(shown.loops);
    assert!(puppet.clip.frames.len() < take.frames.len());
    assert!((puppet.clip.duration() - 2.0 * shown.period).abs() < 0.05);
    // A loop is kept as it is (the same Arc).
    let looped = walk_loop().unwrap();
    assert!(Arc::ptr_eq(&Puppet::new(looped.clone()).clip, &looped));
}

/// Messages of one type, collected by a reader system ordered after the plugin's.
#[derive(Resource)]
struct Collected<M: Message + Clone>(Vec<M>);

impl<M: Message + Clone> Default for Collected<M> {
    fn default() -> Self {
        Collected(Vec::new())
    }
}

fn collect<M: Message + Clone>(mut r: MessageReader<M>, mut c: ResMut<Collected<M>>) {
    c.0.extend(r.read().cloned());
}

fn update_until(app: &mut App, what: &str, done: impl Fn(&App) -> bool) {
    for _ in 0..2000 {
        if done(app) {
            return;
        }
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("timed out waiting for {what}");
}

/// What the player is asked for at this frame of a puppet's stage, and the clip it is on.
fn stage_of(app: &App, puppet: Entity) -> Option<(StageStep, usize)> {
    match app.world().get::<PuppetMode>(puppet)? {
        PuppetMode::Calibrating(s) => Some((s.step.clone(), s.clip_index)),
        _ => None,
    }
}

/// A hand held still at `bend` (every finger), for the bend-range steps.
fn hand(bend: f32) -> GloveSample {
    GloveSample::from_bends(0.0, [bend; 5])
}

/// Play a player through a puppet's stage: the open hand and the fist when asked, then each clip's mimicry
/// (from `mimic`, by clip index) from the moment its countdown starts, for at most `frames` frames or until
/// control starts or the stage fails. Returns the frames played.
fn play_the_stage(
    app: &mut App,
    puppet: Entity,
    mimic: &[Recording],
    fist: f32,
    frames: usize,
) -> usize {
    let mut frame = 0;
    let mut clip_start = (usize::MAX, 0);
    while frame < frames && mode_name(app, puppet) != "controlling" {
        let t = frame as f64 * DT;
        let sample = match stage_of(app, puppet) {
            Some((StageStep::OpenHand(_), _)) => hand(0.05),
            Some((StageStep::Fist(_), _)) => hand(fist),
            Some((StageStep::Failed(_), _)) => break,
            Some((_, clip)) => {
                if clip_start.0 != clip {
                    clip_start = (clip, frame);
                }
                let rec = &mimic[clip];
                rec.samples[(frame - clip_start.1) % rec.samples.len()]
            }
            None => hand(0.05),
        };
        step(app, sample, t);
        frame += 1;
    }
    frame
}

#[test]
fn a_walk_and_a_hop_calibrate_in_one_stage_after_the_bend_range_and_the_profile_keeps_them_all() {
    use puppetry_core::tools::author::{biped_hop, biped_walk};
    let (walk, hop) = (Arc::new(biped_walk(60.0)), Arc::new(biped_hop(60.0)));
    let dir = tempfile::tempdir().unwrap();
    let settings = PuppetrySettings {
        countdown: 0.5,
        record_cycles: 6.0,
        auto_accept: true,
        fit_off_frame: false,
        bend_range_seconds: 0.5,
        ..Default::default()
    };
    let mut app = app(dir.path(), settings.clone());
    app.init_resource::<Collected<CalibrationStarted>>()
        .add_systems(
            Update,
            collect::<CalibrationStarted>.after(PuppetrySystems::Control),
        );
    let profile = dir.path().join("ana.profile.ron");
    let world = app.world_mut();
    let top = spawn_skeleton(&mut world.commands(), &walk.skeleton, 1.0);
    world.flush();
    let mut puppet = Puppet::new(walk.clone()).with_hop(hop.clone());
    puppet.profile = Some(profile.clone());
    world.entity_mut(top).insert(puppet);
    world.flush();
    mock::connect(app.world_mut(), 0);
    let a = analyse_clip(&hop, &Default::default()).unwrap();
    let hop_mimicry = synthesize_mimic(
        &hop,
        &a,
        &MimicSettings {
            seconds: 12.0,
            wrist: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mimic = [mimicry(&walk, 12.0), hop_mimicry];
    play_the_stage(&mut app, top, &mimic, 0.9, 60 * 60);
    assert_eq!(mode_name(&app, top), "controlling");
    let started: Vec<String> = app
        .world()
        .resource::<Collected<CalibrationStarted>>()
        .0
        .iter()
        .map(|s| s.clip.clone())
        .collect();
    assert_eq!(started, ["robot_walk", "robot_hop"], "each clip in turn");
    let PuppetMode::Controlling(control) = app.world().get::<PuppetMode>(top).unwrap() else {
        unreachable!()
    };
    assert_eq!(control.controller.len(), 2);
    // The open hand read 3 of 63 and the fist 57: that is the player's range, and the glove uses it.
    let range = control.bend_range.expect("the bend range was measured");
    assert_eq!((range.min[1], range.max[1]), (3, 57));
    app.update();
    let glove = app
        .world()
        .resource::<glove_input::GloveRegistry>()
        .iter()
        .next()
        .unwrap()
        .1;
    assert_eq!(
        app.world()
            .get::<glove_input::GloveSettings>(glove)
            .unwrap()
            .bend_range,
        Some(range)
    );
    // The profile holds both clips' calibrations and the range.
    let saved = puppetry_core::Profile::load(&profile).unwrap();
    let names: Vec<&str> = saved
        .calibrations
        .iter()
        .map(|c| c.clip_name.as_str())
        .collect();
    assert_eq!(names, ["robot_walk", "robot_hop"]);
    assert_eq!(saved.bend_range, Some(range));

    // Loaded as an asset, the profile skips the stage (and the bend range) for both clips ...
    let mut again = self::app(dir.path(), settings.clone());
    let world = again.world_mut();
    let top = spawn_skeleton(&mut world.commands(), &walk.skeleton, 1.0);
    world.flush();
    let handle = world.resource::<AssetServer>().load("ana.profile.ron");
    let mut puppet = Puppet::new(walk.clone()).with_hop(hop.clone());
    (puppet.profile, puppet.calibration) = (Some(profile.clone()), Some(handle));
    world.entity_mut(top).insert(puppet);
    world.flush();
    update_until(&mut again, "the profile loads", |app| {
        mode_name(app, top) != "starting"
    });
    assert_eq!(mode_name(&again, top), "controlling");

    // ... and a profile made before the hop was added calibrates only the hop, keeping the walk and the range.
    let walk_only = puppetry_core::Profile::new(Some(range), vec![saved.calibrations[0].clone()]);
    walk_only.save(dir.path().join("walk.profile.ron")).unwrap();
    let mut partial = self::app(dir.path(), settings);
    let world = partial.world_mut();
    let top = spawn_skeleton(&mut world.commands(), &walk.skeleton, 1.0);
    world.flush();
    let handle = world.resource::<AssetServer>().load("walk.profile.ron");
    let mut puppet = Puppet::new(walk).with_hop(hop);
    puppet.calibration = Some(handle);
    world.entity_mut(top).insert(puppet);
    world.flush();
    update_until(&mut partial, "the partial profile loads", |app| {
        mode_name(app, top) != "starting"
    });
    let (step, clip) = stage_of(&partial, top).expect("in the stage");
    assert_eq!(clip, 1, "the walk is skipped");
    assert!(
        matches!(step, StageStep::Countdown(_)),
        "no bend range again: {step:?}"
    );
}

#[test]
fn fingers_that_do_not_close_fail_the_bend_range_and_retry_measures_again() {
    let walk = Arc::new(puppetry_core::tools::author::biped_walk(60.0));
    let dir = tempfile::tempdir().unwrap();
    let mut app = app(
        dir.path(),
        PuppetrySettings {
            bend_range_seconds: 0.3,
            ..Default::default()
        },
    );
    app.init_resource::<Failures>()
        .add_systems(Update, record_failures.after(PuppetrySystems::Control));
    let puppet = spawn_puppet(&mut app, &walk);
    app.world_mut().get_mut::<Puppet>(puppet).unwrap().profile =
        Some(dir.path().join("bo.profile.ron"));
    mock::connect(app.world_mut(), 0);
    // The player never makes a fist: the fingers stay where the open hand was.
    play_the_stage(&mut app, puppet, &[], 0.07, 60);
    let (now, _) = stage_of(&app, puppet).unwrap();
    let StageStep::Failed(message) = now else {
        panic!("the bend range should fail, not {now:?}")
    };
    assert!(
        message.contains("index") && message.contains("middle") && message.contains("fist"),
        "{message}"
    );
    assert_eq!(app.world().resource::<Failures>().0.len(), 1);
    app.world_mut().write_message(PuppetCommand::Retry(puppet));
    step(&mut app, hand(0.05), 2.0);
    assert!(matches!(
        stage_of(&app, puppet),
        Some((StageStep::OpenHand(_), 0))
    ));
}
