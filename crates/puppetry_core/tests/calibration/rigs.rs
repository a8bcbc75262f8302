//! The same take on other rigs: a static reference root above the pelvis with every joint given 6 channels,
//! the travel moved to a floor root, the take turned Z-up, and scaled by 100. Each must calibrate like the
//! original: the same finger-to-limb matching, the same driven coordinates, the same generated motion.
use super::*;
use glam::{DQuat, DVec3};
use puppetry_core::rotation::{Axis, RotationExt};
use puppetry_core::skeleton::{Channel, Joint};
use puppetry_core::{
    BvhOptions, PrepareOptions, Reference, calibrate_reference, parse_bvh, prepare_reference,
};

const ALL6: [Channel; 6] = [
    Channel::Position(Axis::X),
    Channel::Position(Axis::Y),
    Channel::Position(Axis::Z),
    Channel::Rotation(Axis::Z),
    Channel::Rotation(Axis::Y),
    Channel::Rotation(Axis::X),
];

/// A new root joint above the file's root, with the given per-frame translation split.
fn add_root(clip: &Clip, name: &str, split: impl Fn([f64; 3]) -> ([f64; 3], [f64; 3])) -> Clip {
    let mut out = clip.clone();
    out.raw_channels = None;
    for j in &mut out.skeleton.joints {
        j.parent = Some(j.parent.map_or(0, |p| p + 1));
    }
    out.skeleton.joints.insert(
        0,
        Joint {
            name: name.into(),
            parent: None,
            offset: [0.0; 3],
            channels: ALL6.to_vec(),
            rotation_order: [Axis::Z, Axis::Y, Axis::X],
            end_site: None,
        },
    );
    for f in &mut out.frames {
        let (top, below) = split(f.translations[0]);
        f.translations[0] = below;
        f.translations.insert(0, top);
        f.rotations.insert(0, DQuat::IDENTITY);
    }
    out
}

/// Through BVH text and back, as a user's file would arrive.
fn as_file(clip: &Clip) -> Clip {
    let text = puppetry_core::write_bvh(clip);
    parse_bvh(&text, "variant.bvh", Default::default()).unwrap()
}

/// A BVH clip prepared as `puppetry` prepares it: its up axis detected.
fn prepared(clip: Clip) -> Reference {
    prepared_up(clip, true)
}

/// A glTF clip prepared as `puppetry` and the plugin prepare it: Y-up by the format, its up axis not guessed.
fn prepared_gltf(clip: Clip) -> Reference {
    prepared_up(clip, false)
}

fn prepared_up(clip: Clip, detect_up: bool) -> Reference {
    let options = PrepareOptions {
        detect_up,
        drop_first_frame: None,
        max_loop_cycles: None,
    };
    prepare_reference(clip, options, &Default::default()).unwrap()
}

fn driven(cal: &puppetry_core::Calibration) -> Vec<(String, Category, Option<DriverSignal>)> {
    let mut v: Vec<_> = cal
        .coordinates
        .iter()
        .filter(|d| d.kind.is_rotation() && d.category != Category::Exceptional)
        .map(|d| {
            (
                d.kind.name(&cal.skeleton),
                d.category,
                d.delayed_driver
                    .map(|c| cal.drivers[cal.delayed_drivers[c].driver].signal),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn other_rigs_of_the_cmu_walk_calibrate_like_the_original() {
    let Some(p) = mocap("02_01.bvh") else { return };
    let take = load_bvh(p, Default::default()).unwrap();
    let original = prepared(take.clone());
    let rec = synthesize_mimic(&original.clip, &original.analysis, &for_seconds(16.0)).unwrap();
    let base = calibrate_reference(&original, &rec, &Default::default()).unwrap();
    let names: Vec<String> = take
        .skeleton
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();

    let mut static_root = add_root(&take, "Reference", |t| ([0.0; 3], t));
    for j in &mut static_root.skeleton.joints {
        j.channels = ALL6.to_vec();
    }
    let floor_root = add_root(&take, "Floor", |t| ([t[0], 0.0, t[2]], [0.0, t[1], 0.0]));
    let mut z_up = take.clone();
    z_up.raw_channels = None;
    let turn = DQuat::from_axis_angle(DVec3::new(1.0, 0.0, 0.0), std::f64::consts::FRAC_PI_2);
    let o = turn.mul_vec3(DVec3::from(z_up.skeleton.joints[0].offset));
    z_up.skeleton.joints[0].offset = [o.x, o.y, o.z];
    for f in &mut z_up.frames {
        let t = turn.mul_vec3(DVec3::from(f.translations[0]));
        f.translations[0] = [t.x, t.y, t.z];
        f.rotations[0] = turn.mul_quat(f.rotations[0]);
    }
    let mut scaled = take.clone();
    scaled.raw_channels = None;
    for j in &mut scaled.skeleton.joints {
        j.offset = j.offset.map(|c| c * 100.0);
        j.end_site = j.end_site.map(|e| e.map(|c| c * 100.0));
    }
    for f in &mut scaled.frames {
        for t in &mut f.translations {
            *t = t.map(|c| c * 100.0);
        }
    }

    for (label, variant) in [
        ("static reference root, 6 channels everywhere", static_root),
        ("travel on a floor root", floor_root),
        ("Z-up", z_up),
        ("scaled by 100", scaled),
    ] {
        let reference = prepared(as_file(&variant));
        assert_eq!(
            reference.cut.frames,
            original.cut.frames,
            "{label}: {}",
            reference.describe()
        );
        let cal = calibrate_reference(&reference, &rec, &Default::default())
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_eq!(
            cal.skeleton.joints[cal.travel_joint].name != "Floor",
            label != "travel on a floor root",
            "{label}: travel on {}",
            cal.skeleton.joints[cal.travel_joint].name
        );
        // The same finger for each limb.
        for e in &base.effectors {
            let m = cal.effectors.iter().find(|m| m.name == e.name);
            let m = m.unwrap_or_else(|| panic!("{label}: no effector {}", e.name));
            assert_eq!(
                cal.drivers[m.driver].signal, base.drivers[e.driver].signal,
                "{label}: {}",
                e.name
            );
        }
        // The same driven coordinates (the added root joints drive nothing).
        assert_eq!(driven(&cal), driven(&base), "{label}");
        // The same generated motion, joint by joint below the pelvis.
        let (mut a, mut b) = (Controller::new(base.clone()), Controller::new(cal.clone()));
        let mut worst: f64 = 0.0;
        for s in &rec.samples {
            let (pa, pb) = (a.update(s).pose.clone(), b.update(s).pose.clone());
            for (ja, name) in names.iter().enumerate().skip(1) {
                let jb = cal.skeleton.find(name).unwrap();
                let d = pa.rotations[ja]
                    .conjugate()
                    .mul_quat(pb.rotations[jb])
                    .rotation_angle();
                worst = worst.max(d.to_degrees());
            }
        }
        assert!(
            worst < 0.5,
            "{label}: generated motion differs by {worst:.2} deg"
        );
    }
}

#[test]
fn raw_takes_are_cut_into_loops_and_loops_pass_through() {
    let Some(p) = mocap("02_01.bvh") else { return };
    let take = load_bvh(p, Default::default()).unwrap();
    let r = prepared(take.clone());
    assert!(!r.cut.unchanged && r.cut.cycles == 2, "{}", r.describe());
    assert!(r.analysis.loops);
    assert!(r.describe().contains("2 cycles"), "{}", r.describe());
    // A loop passes through unchanged.
    let again = prepared(r.clip.clone());
    assert!(again.cut.unchanged, "{}", again.describe());
    assert_eq!(again.clip.frames.len(), r.clip.frames.len());
    // A take that stands for a second before walking: the standing part is left out.
    let take = load_bvh(mocap("02_01.bvh").unwrap(), Default::default()).unwrap();
    let mut standing = take.clone();
    standing.raw_channels = None;
    let still = standing.frames[0].clone();
    let n = (1.0 / standing.frame_time) as usize;
    for _ in 0..n {
        standing.frames.insert(0, still.clone());
    }
    let s = prepared(standing);
    assert!(s.cut.start >= n - 2, "{}", s.describe());
    assert!((s.analysis.period - r.analysis.period).abs() < 0.05);
    // The two-stride run calibrates from a raw take.
    let Some(run) = mocap("cc_002_03.bvh") else {
        return;
    };
    let run = prepared(load_bvh(run, Default::default()).unwrap());
    let rec = synthesize_mimic(&run.clip, &run.analysis, &for_seconds(12.0)).unwrap();
    let cal = calibrate_reference(&run, &rec, &Default::default()).unwrap();
    assert!(!cal.quality.per_coordinate.is_empty());
    assert!(cal.report().contains("of the take"), "{}", cal.report());
}

#[test]
fn the_up_axis_of_a_quadruped_standing_in_place_is_found() {
    // The authored trot without its travel (longer than tall), turned Z-up and written as a file.
    let mut trot = puppetry_core::tools::author::quadruped_trot(60.0);
    let z0 = trot.frames[0].translations[0][2];
    for f in &mut trot.frames {
        f.translations[0][2] = z0;
    }
    let turn = DQuat::from_axis_angle(DVec3::new(1.0, 0.0, 0.0), std::f64::consts::FRAC_PI_2);
    for f in &mut trot.frames {
        let t = turn.mul_vec3(DVec3::from(f.translations[0]));
        f.translations[0] = [t.x, t.y, t.z];
        f.rotations[0] = turn.mul_quat(f.rotations[0]);
    }
    puppetry_core::bvh::ensure_channels(&mut trot);
    let file = as_file(&trot);
    let up = puppetry_core::body::detect_up(&file);
    assert!(up.z > 0.99, "{up:?}");
    // And the CMU walk, in place, Y-up as it is.
    let Some(p) = mocap("02_01.bvh") else { return };
    let mut walk = load_bvh(p, Default::default()).unwrap();
    for f in &mut walk.frames {
        f.translations[0][0] = 0.0;
        f.translations[0][2] = 0.0;
    }
    let up = puppetry_core::body::detect_up(&walk);
    assert!(up.y > 0.99, "{up:?}");
    // The CMU jumps, Y-up, start with the arms raised: not upside down.
    let Some(p) = mocap("01_01.bvh") else { return };
    let jumps = load_bvh(
        p,
        BvhOptions {
            drop_first_frame: true,
        },
    )
    .unwrap();
    let up = puppetry_core::body::detect_up(&jumps);
    assert!(up.y > 0.99, "{up:?}");
}

#[test]
fn a_long_take_gives_a_loop_of_a_few_cycles() {
    let Some(p) = mocap("02_01.bvh") else { return };
    let r = prepared(load_bvh(p, Default::default()).unwrap());
    // Twelve and a half cycles: the loop six times over, then half of it (so the take does not loop).
    let mut long = r.clip.clone();
    long.frames.clear();
    for _ in 0..6 {
        long.frames.extend(r.clip.frames.iter().cloned());
    }
    long.frames
        .extend(r.clip.frames[..r.clip.frames.len() / 2].iter().cloned());
    let started = std::time::Instant::now();
    let l = prepared(long);
    assert!(!l.cut.unchanged, "{}", l.describe());
    assert_eq!(
        l.cut.cycles,
        puppetry_core::looping::MAX_LOOP_CYCLES,
        "{}",
        l.describe()
    );
    assert!((l.analysis.period - r.analysis.period).abs() < 0.02);
    eprintln!("a 14 s take prepared in {:?}", started.elapsed());
}

#[test]
fn the_character_creator_rig_finds_its_pelvis_and_limbs() {
    let Some(p) = mocap("cc_002_01.bvh") else {
        return;
    };
    let r = prepared(load_bvh(p, Default::default()).unwrap());
    let sk = &r.clip.skeleton;
    assert_eq!(sk.joints[r.analysis.body.pelvis].name, "CC_Base_Hip");
    assert_eq!(sk.joints[r.analysis.body.travel_joint].name, "RL_BoneRoot");
    let rec = synthesize_mimic(&r.clip, &r.analysis, &for_seconds(16.0)).unwrap();
    let cal = calibrate_reference(&r, &rec, &Default::default()).unwrap();
    assert_eq!(
        driver_of(&cal, "CC_Base_L_Thigh"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "CC_Base_R_Thigh"),
        Some(DriverSignal::Finger(Finger::Middle))
    );
    // A twist bone beside the thigh follows the thigh, not a difference of fingers.
    assert_eq!(
        driver_of(&cal, "CC_Base_L_ThighTwist01"),
        Some(DriverSignal::Finger(Finger::Index))
    );
}

#[test]
fn the_game_rig_with_feet_beside_the_legs_calibrates() {
    let Some(p) = mocap("RobotExpressive.glb") else {
        return;
    };
    let clip = load_gltf_clip(p, &ClipSelector::parse("Walking"), 60.0).unwrap();
    let r = prepared(clip);
    let rec = synthesize_mimic(&r.clip, &r.analysis, &for_seconds(12.0)).unwrap();
    let cal = calibrate_reference(&r, &rec, &Default::default()).unwrap();
    // The feet are animated by translation: those are coordinates, driven by a finger.
    let foot = cal.skeleton.find("FootL").unwrap();
    assert!(cal.coordinates.iter().any(
        |d| matches!(d.kind, Coordinate::Translation { joint, .. } if joint == foot)
            && d.category != Category::Exceptional
    ));
    assert!(
        matches!(driver_of(&cal, "UpperLegL"), Some(DriverSignal::Finger(_))),
        "{}",
        cal.report()
    );
}

#[test]
fn a_window_that_moves_nothing_is_refused() {
    // Two clean cycles of the walk with the legs frozen: nothing of the legs can follow the fingers.
    let Some(p) = mocap("02_01.bvh") else { return };
    let r = prepared(load_bvh(p, Default::default()).unwrap());
    let rec = synthesize_mimic(&r.clip, &r.analysis, &for_seconds(12.0)).unwrap();
    let mut frozen = r.clip.clone();
    let legs: Vec<usize> = [
        "LHipJoint",
        "RHipJoint",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "LeftToeBase",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "RightToeBase",
    ]
    .iter()
    .map(|n| frozen.skeleton.find(n).unwrap())
    .collect();
    let first = frozen.frames[0].clone();
    for f in &mut frozen.frames {
        for &j in &legs {
            f.rotations[j] = first.rotations[j];
        }
    }
    match calibrate(&frozen, &rec, &Default::default()) {
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.contains("clip") || m.contains("legs") || m.contains("limb"),
                "{m}"
            );
        }
        Ok(cal) => panic!("a clip with frozen legs calibrated:\n{}", cal.report()),
    }
}

/// A clip is a hop, mimicked with the wrist, when its feet move together, as a two-footed jump's; a bound whose
/// feet land apart (the Fox's run) is followed with two fingers, which calibrate it (docs/fidelity.md: 3.16 deg
/// against 18.48 with the wrist).
#[test]
fn jumps_are_hops_and_the_foxs_bound_is_for_the_fingers() {
    use puppetry_core::tools::eval::is_hop;
    let hop = prepared(puppetry_core::tools::author::biped_hop(60.0));
    assert!(is_hop(&hop));
    let walk = prepared(puppetry_core::tools::author::biped_walk(60.0));
    assert!(!is_hop(&walk));
    let (Some(fox), Some(jumps)) = (mocap("Fox.glb"), mocap("01_01.bvh")) else {
        return;
    };
    let run = load_gltf_clip(fox, &ClipSelector::parse("Run"), 60.0).unwrap();
    assert!(!is_hop(&prepared(run)));
    assert!(is_hop(&prepared(
        load_bvh(jumps, Default::default()).unwrap()
    )));
}

/// A good player calibrating the games' run is not told it reproduces poorly. RobotExpressive's run rolls its
/// IK foot through about 290 degrees a cycle, so the few hundredths of a second by which the warp reads each
/// turn of a noisy 6-bit finger off (a flat tip, a bend step) cost 8-10.5 deg at the warp's own clip time on
/// the recording, where another take measures 3.4 deg; the quality now compares each half cycle at the best
/// clip time within the warp's timing spread (docs/fidelity.md, "The quality allows for the warp's timing").
#[test]
fn a_good_player_calibrating_the_games_run_is_not_warned() {
    let Some(robot) = mocap("RobotExpressive.glb") else {
        return;
    };
    let run = prepared_gltf(load_gltf_clip(robot, &ClipSelector::parse("Running"), 60.0).unwrap());
    for seed in 1..=3 {
        let player = puppetry_core::tools::player::PlayerSettings {
            seed,
            ..Default::default()
        };
        let take = puppetry_core::tools::player::play(&run.clip, &run.analysis, &player).unwrap();
        let cal = calibrate_reference(&run, &take.recording, &Default::default())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(
            cal.quality.rms_degrees < 0.75 * puppetry_core::calibration::POOR_QUALITY_DEGREES,
            "seed {seed}: {:?}",
            cal.quality
        );
        assert!(cal.warnings.is_empty(), "seed {seed}: {:?}", cal.warnings);
    }
}

/// `puppetry eval --plot` draws one leg's hip and knee: on the Character Creator rig, whose feet end in five
/// toe effectors each, it drew both calves (the leg above its own toes was dropped as shared); on
/// RobotExpressive, whose hands hang within the band of the low effectors and follow the fingers too, it drew
/// an arm.
#[test]
fn the_plot_draws_one_legs_hip_and_knee() {
    use puppetry_core::tools::eval::{PlayerKind, evaluate};
    let (Some(cc), Some(robot)) = (mocap("cc_002_01.bvh"), mocap("RobotExpressive.glb")) else {
        return;
    };
    let walk = prepared(load_bvh(cc, Default::default()).unwrap());
    let f = evaluate(&walk, PlayerKind::Realistic, &Default::default(), true).unwrap();
    assert_eq!(f.plotted, ["CC_Base_L_Thigh.rx", "CC_Base_L_Calf.rx"]);
    let walk = prepared_gltf(load_gltf_clip(robot, &ClipSelector::parse("Walking"), 60.0).unwrap());
    let f = evaluate(&walk, PlayerKind::Realistic, &Default::default(), true).unwrap();
    let side = |name: &str| name.split('.').next().and_then(|j| j.chars().last());
    assert!(
        f.plotted
            .iter()
            .all(|p| !p.contains("Arm") && !p.contains("Hand")),
        "{:?}",
        f.plotted
    );
    assert_eq!(side(&f.plotted[0]), side(&f.plotted[1]), "{:?}", f.plotted);
}
