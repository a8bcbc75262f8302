//! The plugin's assets: corrupt calibration files fail to load naming the file, a BVH clip asset drives the
//! stage and a changed file restarts it, a puppet of several clip assets waits for all, glTF animations load as
//! a library and a corrupt clip file is reported.
use super::*;

/// Corrupt calibration files through the Bevy asset loader inside an app: each ends loaded (then valid, and
/// driving finite poses) or failed with the project's message naming the file; the app never panics.
#[test]
fn corrupt_calibration_assets_fail_to_load_with_the_files_name() {
    use bevy::asset::LoadState;
    use glove_device::random::SplitMix64;
    let Some(clip) = walk_loop() else { return };
    let good = calibrated(&clip).to_ron().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = SplitMix64::new(0xA55E7);
    let cases = 400;
    let mut names = Vec::new();
    for case in 0..cases {
        let mut bytes = good.clone().into_bytes();
        match case % 4 {
            // Cut short anywhere.
            0 => bytes.truncate((rng.uniform() * bytes.len() as f64) as usize),
            // A few bytes changed anywhere.
            1 => {
                for _ in 0..1 + case % 5 {
                    let at = (rng.uniform() * bytes.len() as f64) as usize;
                    bytes[at] = (rng.next_u64() & 0xFF) as u8;
                }
            }
            // Digits changed (indices, counts, values), some to huge numbers.
            2 => {
                let digits: Vec<usize> = (0..bytes.len())
                    .filter(|&i| bytes[i].is_ascii_digit())
                    .collect();
                for _ in 0..1 + case % 7 {
                    let at = digits[(rng.uniform() * digits.len() as f64) as usize];
                    bytes[at] = b'0' + (rng.next_u64() % 10) as u8;
                }
                if case % 8 == 2 {
                    let at = digits[(rng.uniform() * digits.len() as f64) as usize];
                    bytes.splice(at..at, b"99999999999".iter().copied());
                }
            }
            // Whole lines dropped.
            _ => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let keep: Vec<&str> = text.lines().filter(|_| rng.uniform() > 0.01).collect();
                bytes = keep.join("\n").into_bytes();
            }
        }
        let name = format!("case{case}.calibration.ron");
        std::fs::write(dir.path().join(&name), bytes).unwrap();
        names.push(name);
    }
    let mut app = app(dir.path(), PuppetrySettings::default());
    let handles: Vec<Handle<CalibrationAsset>> = names
        .iter()
        .map(|n| app.world().resource::<AssetServer>().load(n.clone()))
        .collect();
    let started = std::time::Instant::now();
    let settled = |app: &App| {
        let server = app.world().resource::<AssetServer>();
        handles.iter().all(|h| {
            matches!(
                server.load_state(h.id()),
                LoadState::Loaded | LoadState::Failed(_)
            )
        })
    };
    while !settled(&app) {
        assert!(
            started.elapsed().as_secs() < 120,
            "the loads did not settle"
        );
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    let (mut loaded, mut failed) = (0, 0);
    let server = app.world().resource::<AssetServer>();
    let assets = app.world().resource::<Assets<CalibrationAsset>>();
    for (h, name) in handles.iter().zip(&names) {
        match server.load_state(h.id()) {
            LoadState::Failed(e) => {
                failed += 1;
                let message = e.to_string();
                assert!(message.contains(name.as_str()), "{name}: {message}");
            }
            _ => {
                loaded += 1;
                let cal = assets.get(h).unwrap().calibration();
                cal.validate().unwrap();
                let mut ctl = Controller::new(cal.clone());
                for i in 0..60 {
                    let v = (i as f32 * 0.2).sin() * 0.5 + 0.5;
                    let out = ctl.update(&GloveSample::from_bends(
                        f64::from(i) / 30.0,
                        [0.5, v, 1.0 - v, 0.5, 0.5],
                    ));
                    assert!(out.coordinates.iter().all(|d| d.is_finite()), "{name}");
                }
            }
        }
    }
    eprintln!("{cases} corrupt calibration assets: {loaded} loaded, {failed} failed");
    assert!(failed > cases / 2 && loaded > 0);
}

fn clip_asset_app(dir: &std::path::Path) -> App {
    let mut app = app(dir, PuppetrySettings::default());
    app.init_resource::<Collected<CalibrationStarted>>()
        .init_resource::<Collected<CalibrationFailed>>()
        .add_systems(
            Update,
            (collect::<CalibrationStarted>, collect::<CalibrationFailed>)
                .after(PuppetrySystems::Control),
        );
    app
}

/// A BVH reference clip through the `AssetServer`: the puppet waits for it, binds its joints and starts the
/// stage; when the asset changes (hot reload) it starts over with the new clip.
#[test]
fn a_bvh_clip_asset_drives_the_stage_and_a_changed_file_restarts_it() {
    use puppetry::ClipLibrary;
    let source =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/clips/robot_walk.bvh");
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(&source, dir.path().join("walk.bvh")).unwrap();
    let mut app = clip_asset_app(dir.path());
    let handle: Handle<ClipLibrary> = app.world().resource::<AssetServer>().load("walk.bvh");
    let clip = puppetry_core::load_bvh(&source, Default::default()).unwrap();
    let puppet = {
        let world = app.world_mut();
        let mut commands = world.commands();
        let root = spawn_skeleton(&mut commands, &clip.skeleton, 1.0);
        commands
            .entity(root)
            .insert(Puppet::from_asset(handle.clone(), None));
        world.flush();
        root
    };
    update_until(&mut app, "the stage", |app| {
        mode_name(app, puppet) == "calibrating"
    });
    let got = &app.world().get::<Puppet>(puppet).unwrap().clip;
    assert_eq!(got.skeleton.joints.len(), clip.skeleton.joints.len());
    assert_eq!(got.frames.len(), clip.frames.len());
    assert!(app.world().get::<PuppetJoints>(puppet).is_some());
    assert_eq!(
        app.world()
            .resource::<Collected<CalibrationStarted>>()
            .0
            .len(),
        1
    );
    // The file changes: here the asset is replaced in place, as the file watcher's reload does.
    let mut slower = clip.clone();
    slower.frame_time *= 1.25;
    app.world_mut()
        .resource_mut::<Assets<ClipLibrary>>()
        .insert(
            handle.id(),
            ClipLibrary::new(vec![("walk".into(), Arc::new(slower.clone()))]),
        )
        .unwrap();
    update_until(&mut app, "the restarted stage", |app| {
        app.world()
            .resource::<Collected<CalibrationStarted>>()
            .0
            .len()
            == 2
    });
    let got = &app.world().get::<Puppet>(puppet).unwrap().clip;
    assert!((got.frame_time - slower.frame_time).abs() < 1e-12);
    assert_eq!(mode_name(&app, puppet), "calibrating");
}

/// A puppet whose walk and hop are both assets waits for both, starts the stage with both, starts over when
/// the second one changes, and names a clip the file does not have.
#[test]
fn a_puppet_of_several_clip_assets_waits_for_all_and_restarts_when_any_changes() {
    use puppetry::ClipLibrary;
    let clips = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/clips");
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(clips.join("robot_walk.bvh"), dir.path().join("walk.bvh")).unwrap();
    std::fs::copy(clips.join("robot_hop.bvh"), dir.path().join("hop.bvh")).unwrap();
    let walk = puppetry_core::load_bvh(clips.join("robot_walk.bvh"), Default::default()).unwrap();
    let hop = puppetry_core::load_bvh(clips.join("robot_hop.bvh"), Default::default()).unwrap();
    let mut app = clip_asset_app(dir.path());
    let server = app.world().resource::<AssetServer>().clone();
    let walk_handle: Handle<ClipLibrary> = server.load("walk.bvh");
    let hop_handle: Handle<ClipLibrary> = server.load("hop.bvh");
    let spawn = |app: &mut App, puppet: Puppet| {
        let world = app.world_mut();
        let mut commands = world.commands();
        let root = spawn_skeleton(&mut commands, &walk.skeleton, 1.0);
        commands.entity(root).insert(puppet);
        world.flush();
        root
    };
    let puppet = spawn(
        &mut app,
        Puppet::from_asset(walk_handle.clone(), None).with_hop_asset(hop_handle.clone(), None),
    );
    assert_eq!(mode_name(&app, puppet), "starting");
    update_until(&mut app, "the stage", |app| {
        mode_name(app, puppet) == "calibrating"
    });
    let p = app.world().get::<Puppet>(puppet).unwrap();
    assert_eq!(p.clip_count(), 2);
    let (second, role) = p.clip_at(1).unwrap();
    assert_eq!(role, puppetry::BlendRole::Hop);
    assert_eq!(second.skeleton.joints.len(), hop.skeleton.joints.len());
    assert!(!second.frames.is_empty());
    assert_eq!(p.clip_sources().map(|(i, _)| i).collect::<Vec<_>>(), [0, 1]);
    let started = |app: &App| {
        app.world()
            .resource::<Collected<CalibrationStarted>>()
            .0
            .len()
    };
    assert_eq!(started(&app), 1);
    // The hop's file changes: the puppet starts over, with the new hop.
    let mut slower = hop.clone();
    slower.frame_time *= 1.5;
    app.world_mut()
        .resource_mut::<Assets<ClipLibrary>>()
        .insert(
            hop_handle.id(),
            ClipLibrary::new(vec![("hop".into(), Arc::new(slower.clone()))]),
        )
        .unwrap();
    update_until(&mut app, "the restarted stage", |app| started(app) == 2);
    let p = app.world().get::<Puppet>(puppet).unwrap();
    assert!((p.clip_at(1).unwrap().0.frame_time - slower.frame_time).abs() < 1e-12);
    // A clip the file does not have is named, with the clips it has.
    let other = spawn(
        &mut app,
        Puppet::from_asset(walk_handle.clone(), None).with_gait_asset(hop_handle, Some("Run")),
    );
    update_until(&mut app, "the failure", |app| {
        app.world()
            .resource::<Collected<CalibrationFailed>>()
            .0
            .iter()
            .any(|f| f.puppet == other)
    });
    let failure = app
        .world()
        .resource::<Collected<CalibrationFailed>>()
        .0
        .iter()
        .find(|f| f.puppet == other)
        .unwrap()
        .clone();
    assert!(
        failure.error.contains("\"Run\"") && failure.error.contains("hop"),
        "{}",
        failure.error
    );
    assert_eq!(mode_name(&app, other), "starting");
}

/// Every animation of a glTF file is a clip of one `ClipLibrary`, asked for by type; a corrupt BVH is a
/// failed load whose message names the file and reaches the puppet as `CalibrationFailed`.
#[test]
fn gltf_animations_load_as_a_library_and_a_corrupt_clip_file_is_reported() {
    use puppetry::ClipLibrary;
    let Some(fox) = puppetry_testdata::mocap("Fox.glb") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(&fox, dir.path().join("Fox.glb")).unwrap();
    std::fs::write(
        dir.path().join("bad.bvh"),
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n",
    )
    .unwrap();
    let mut app = clip_asset_app(dir.path());
    let server = app.world().resource::<AssetServer>().clone();
    let library: Handle<ClipLibrary> = server.load("Fox.glb");
    let bad: Handle<ClipLibrary> = server.load("bad.bvh");
    let puppet = app
        .world_mut()
        .spawn(Puppet::from_asset(bad.clone(), None))
        .id();
    update_until(&mut app, "both loads", |app| {
        app.world()
            .resource::<Assets<ClipLibrary>>()
            .get(&library)
            .is_some()
            && app
                .world()
                .resource::<Collected<CalibrationFailed>>()
                .0
                .len()
                == 1
    });
    let names: Vec<String> = app
        .world()
        .resource::<Assets<ClipLibrary>>()
        .get(&library)
        .unwrap()
        .names()
        .map(str::to_owned)
        .collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    let walk = app
        .world()
        .resource::<Assets<ClipLibrary>>()
        .get(&library)
        .unwrap();
    assert_eq!(walk.get(Some("Walk")).unwrap().skeleton.joints.len(), 24);
    let failure = &app.world().resource::<Collected<CalibrationFailed>>().0[0];
    assert_eq!(failure.puppet, puppet);
    assert!(failure.error.contains("bad.bvh"), "{}", failure.error);
    assert_eq!(mode_name(&app, puppet), "starting");
    // Reported once, not every frame.
    for _ in 0..10 {
        app.update();
    }
    assert_eq!(
        app.world()
            .resource::<Collected<CalibrationFailed>>()
            .0
            .len(),
        1
    );
}
