//! The puppetry plugin's cost per frame against Bevy's own `AnimationPlayer`, for 1, 100 and 1000 characters
//! on the 31-joint CMU skeleton (`02_01.bvh`, cut into a loop), in the same run.
//!
//! Three headless apps per count, each `MinimalPlugins` + `TransformPlugin` + `AssetPlugin` and the same
//! skeletons (spawned by `puppetry::spawn_skeleton`):
//! - `skeletons`: nothing animates them (transform propagation and the schedule alone: the baseline);
//! - `skeletons_moved`: one system sets every joint's rotation each frame and nothing else, so that every
//!   transform changes and propagates: the least any animation system of these characters pays;
//! - `puppetry`: `GloveInputPlugin` + `PuppetryPlugin`, every puppet calibrated and under control, one mock
//!   glove fed one mimicry sample per frame (each puppet runs its own controller on it);
//! - `puppetry_own_calibrations`: the same, but each puppet from its own calibration asset (as if each had
//!   been calibrated by another player: no shared mapping in the cache);
//! - `animation_player`: `AnimationPlugin`, each character an `AnimationPlayer` looping the same clip as an
//!   `AnimationClip` (a rotation curve per joint, the root's translation; linear keys at the clip's frames).
//!
//! One iteration is one `App::update` (a frame of 1/60 s). The ratio is in docs/benchmarks.md. Lives in
//! `glove_games` because that crate already builds Bevy with `bevy_animation`.
//!
//! `cargo bench -p glove_games --bench puppets`.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use bevy::animation::animation_curves::{AnimatableCurve, AnimatedField};
use bevy::animation::graph::{AnimationGraph, AnimationGraphHandle};
use bevy::animation::{
    AnimatedBy, AnimationClip, AnimationPlayer, AnimationPlugin, AnimationTargetId, animated_field,
};
use bevy::math::curve::UnevenSampleAutoCurve;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glove_device::{FilterSettings, Recording};
use glove_input::{GloveInputPlugin, mock};
use puppetry::ToBevy;
use puppetry::prelude::*;
use puppetry::{CalibrationAsset, spawn_skeleton_joints};
use puppetry_core::analysis::analyse_clip;
use puppetry_core::looping::make_loop;
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{CalibrationOptions, Clip, calibrate};
use std::sync::Arc;
use std::time::Duration;

const DT: f64 = 1.0 / 60.0;
const COUNTS: [usize; 3] = [1, 100, 1000];

fn base_app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        bevy::asset::AssetPlugin::default(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        DT,
    )));
    app
}

/// Spawn `n` skeletons a metre apart; returns each one's joints in skeleton order.
fn spawn_skeletons(app: &mut App, clip: &Clip, n: usize) -> Vec<Vec<Entity>> {
    let world = app.world_mut();
    let mut all = Vec::with_capacity(n);
    for i in 0..n {
        let mut commands = world.commands();
        let joints = spawn_skeleton_joints(&mut commands, &clip.skeleton, 1.0);
        commands.entity(joints[0]).insert(Transform::from_xyz(
            (i % 32) as f32,
            0.0,
            (i / 32) as f32,
        ));
        all.push(joints);
    }
    world.flush();
    all
}

fn skeletons_app(clip: &Clip, n: usize) -> App {
    let mut app = base_app();
    app.finish();
    spawn_skeletons(&mut app, clip, n);
    app
}

/// Skeletons whose every joint is turned each frame by one trivial system: the floor of any animation.
fn moved_skeletons_app(clip: &Clip, n: usize) -> App {
    let mut app = skeletons_app(clip, n);
    app.add_systems(
        Update,
        |time: Res<Time>, mut joints: Query<&mut Transform, With<Name>>| {
            let r = Quat::from_rotation_x(time.elapsed_secs().sin());
            for mut t in &mut joints {
                t.rotation = r;
            }
        },
    );
    for _ in 0..10 {
        app.update();
    }
    app
}

/// Puppets under control from a saved calibration, all following one mock glove.
struct PuppetryBench {
    app: App,
    recording: Recording,
    frame: usize,
}

impl PuppetryBench {
    /// `shared`: all puppets start from one calibration asset (one compiled mapping); otherwise each has its own
    /// copy, as if every puppet had been calibrated by a different player.
    fn new(
        clip: &Arc<Clip>,
        calibration: &puppetry_core::Calibration,
        rec: Recording,
        n: usize,
        shared: bool,
    ) -> Self {
        let mut app = base_app();
        app.add_plugins(GloveInputPlugin::empty().with_filter(FilterSettings {
            enabled: false,
            ..Default::default()
        }))
        .add_plugins(PuppetryPlugin::default());
        app.finish();
        let handle = app
            .world_mut()
            .resource_mut::<Assets<CalibrationAsset>>()
            .add(CalibrationAsset::new(calibration.clone()));
        let mut last_hip = None;
        for joints in spawn_skeletons(&mut app, clip, n) {
            last_hip = Some(joints[hip_index(clip)]);
            let mut puppet = Puppet::new(clip.clone());
            puppet.calibration = Some(if shared {
                handle.clone()
            } else {
                app.world_mut()
                    .resource_mut::<Assets<CalibrationAsset>>()
                    .add(CalibrationAsset::new(calibration.clone()))
            });
            app.world_mut().entity_mut(joints[0]).insert(puppet);
        }
        mock::connect(app.world_mut(), 0);
        let mut bench = PuppetryBench {
            app,
            recording: rec,
            frame: 0,
        };
        // Bind the joints, start the controllers and let them lock on to the fingers' cycle.
        for _ in 0..240 {
            bench.step();
        }
        let controlling = bench
            .app
            .world_mut()
            .query::<&PuppetMode>()
            .iter(bench.app.world())
            .filter(|m| matches!(m, PuppetMode::Controlling(_)))
            .count();
        assert_eq!(controlling, n, "every puppet under control before timing");
        let hip = last_hip.expect("at least one puppet");
        let before = rotation(&bench.app, hip);
        for _ in 0..10 {
            bench.step();
        }
        assert_ne!(before, rotation(&bench.app, hip), "the puppets move");
        bench
    }

    /// One frame with one new glove sample.
    fn step(&mut self) {
        let samples = &self.recording.samples;
        let mut s = samples[self.frame % samples.len()];
        s.time = self.frame as f64 * DT;
        self.frame += 1;
        mock::push_sample(self.app.world_mut(), 0, s);
        self.app.update();
    }
}

/// The clip as a Bevy `AnimationClip`: each joint's rotation at every frame, the root's translation; joints
/// are targeted by their name path from the root, as Bevy's glTF loader does.
fn animation_clip(clip: &Clip) -> (AnimationClip, Vec<AnimationTargetId>) {
    let skeleton = &clip.skeleton;
    let mut paths: Vec<Vec<Name>> = Vec::with_capacity(skeleton.len());
    for j in &skeleton.joints {
        let mut path = j.parent.map(|p| paths[p].clone()).unwrap_or_default();
        path.push(Name::new(j.name.clone()));
        paths.push(path);
    }
    let targets: Vec<AnimationTargetId> = paths
        .iter()
        .map(|p| AnimationTargetId::from_names(p.iter()))
        .collect();
    let times: Vec<f32> = (0..=clip.frames.len())
        .map(|f| (f as f64 * clip.frame_time) as f32)
        .collect();
    // Key the first frame again at the end so that the loop closes as the clip's own sampling does.
    let frame = |f: usize| &clip.frames[f % clip.frames.len()];
    let mut out = AnimationClip::default();
    for (j, target) in targets.iter().enumerate() {
        let rotations = times.iter().enumerate().map(|(f, t)| {
            let q = frame(f).rotations[j];
            (*t, q.to_bevy())
        });
        let curve = UnevenSampleAutoCurve::new(rotations).expect("at least two keys");
        out.add_curve_to_target(
            *target,
            AnimatableCurve::new(animated_field!(Transform::rotation), curve),
        );
    }
    let root = times.iter().enumerate().map(|(f, t)| {
        let p = frame(f).translations[0];
        (*t, p.to_bevy())
    });
    out.add_curve_to_target(
        targets[0],
        AnimatableCurve::new(
            animated_field!(Transform::translation),
            UnevenSampleAutoCurve::new(root).expect("at least two keys"),
        ),
    );
    (out, targets)
}

fn animation_app(clip: &Clip, n: usize) -> App {
    let mut app = base_app();
    app.add_plugins(AnimationPlugin);
    app.finish();
    let (anim, targets) = animation_clip(clip);
    let world = app.world_mut();
    let clip_handle = world.resource_mut::<Assets<AnimationClip>>().add(anim);
    let (graph, node) = AnimationGraph::from_clip(clip_handle);
    let graph = world.resource_mut::<Assets<AnimationGraph>>().add(graph);
    let mut last_hip = None;
    for joints in spawn_skeletons(&mut app, clip, n) {
        last_hip = Some(joints[hip_index(clip)]);
        let world = app.world_mut();
        for (joint, target) in joints.iter().zip(&targets) {
            world
                .entity_mut(*joint)
                .insert((*target, AnimatedBy(joints[0])));
        }
        let mut player = AnimationPlayer::default();
        player.play(node).repeat();
        world
            .entity_mut(joints[0])
            .insert((player, AnimationGraphHandle(graph.clone())));
    }
    for _ in 0..240 {
        app.update();
    }
    let hip = last_hip.expect("at least one character");
    let before = rotation(&app, hip);
    for _ in 0..10 {
        app.update();
    }
    assert_ne!(before, rotation(&app, hip), "the animation players move");
    app
}

/// The joint whose motion shows that a character is animated.
fn hip_index(clip: &Clip) -> usize {
    clip.skeleton.find("LeftUpLeg").expect("a CMU skeleton")
}

fn rotation(app: &App, joint: Entity) -> Quat {
    app.world()
        .get::<Transform>(joint)
        .expect("a joint")
        .rotation
}

fn frame_cost(c: &mut Criterion) {
    let Some(path) = puppetry_testdata::mocap("02_01.bvh") else {
        return;
    };
    let raw = puppetry_core::load_bvh(path, Default::default()).unwrap();
    let analysis = analyse_clip(&raw, &Default::default()).unwrap();
    let clip = Arc::new(make_loop(&raw, &analysis).unwrap().clip);
    let analysis = analyse_clip(&clip, &Default::default()).unwrap();
    let rec = synthesize_mimic(&clip, &analysis, &MimicSettings::default()).unwrap();
    let calibration = calibrate(&clip, &rec, &CalibrationOptions::default()).unwrap();

    let mut group = c.benchmark_group("frame_31_joints");
    for n in COUNTS {
        let mut app = skeletons_app(&clip, n);
        group.bench_with_input(BenchmarkId::new("skeletons", n), &n, |b, _| {
            b.iter(|| app.update())
        });
        drop(app);
        let mut app = moved_skeletons_app(&clip, n);
        group.bench_with_input(BenchmarkId::new("skeletons_moved", n), &n, |b, _| {
            b.iter(|| app.update())
        });
        drop(app);
        for (name, shared) in [("puppetry", true), ("puppetry_own_calibrations", false)] {
            if n == 1 && !shared {
                continue;
            }
            let mut puppets = PuppetryBench::new(&clip, &calibration, rec.clone(), n, shared);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| puppets.step())
            });
        }
        let mut app = animation_app(&clip, n);
        group.bench_with_input(BenchmarkId::new("animation_player", n), &n, |b, _| {
            b.iter(|| app.update())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(4));
    targets = frame_cost
}
criterion_main!(benches);
