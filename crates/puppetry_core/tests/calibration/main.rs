//! The paper's calibration and control on real motion capture, with synthesized and hand-made mimicry.

use glove_data::Script;
use glove_data::{Finger, GloveSample, Recording};
use puppetry_core::RotationExt;
use puppetry_core::analysis::analyse_clip;
use puppetry_core::calibrate;
use puppetry_core::calibration::{CalibrationError, CalibrationOptions, Category, DriverSignal};
use puppetry_core::controller::{CompiledCalibration, Controller};
use puppetry_core::coordinates::Coordinate;
use puppetry_core::looping::make_loop;
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::{Clip, ClipSelector, load_bvh, load_gltf_clip};
use puppetry_testdata::mocap;

fn cmu_walk_loop() -> Option<Clip> {
    let clip = load_bvh(mocap("02_01.bvh")?, Default::default()).unwrap();
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    Some(make_loop(&clip, &a).unwrap().clip)
}

fn fox_walk() -> Option<Clip> {
    Some(load_gltf_clip(mocap("Fox.glb")?, &ClipSelector::parse("Walk"), 60.0).unwrap())
}

fn mimic(clip: &Clip, s: MimicSettings) -> Recording {
    let a = analyse_clip(clip, &Default::default()).unwrap();
    synthesize_mimic(clip, &a, &s).unwrap()
}

fn for_seconds(seconds: f64) -> MimicSettings {
    MimicSettings {
        seconds,
        ..Default::default()
    }
}

fn category(cal: &puppetry_core::Calibration, joint: &str) -> Vec<Category> {
    let j = cal.skeleton.find(joint).unwrap();
    cal.coordinates
        .iter()
        .filter(|d| matches!(d.kind, Coordinate::Rotation { joint, .. } if joint == j))
        .map(|d| d.category)
        .collect()
}

fn driver_of(cal: &puppetry_core::Calibration, joint: &str) -> Option<DriverSignal> {
    let j = cal.skeleton.find(joint).unwrap();
    cal.coordinates
        .iter()
        .filter(|d| matches!(d.kind, Coordinate::Rotation { joint, .. } if joint == j))
        .find_map(|d| d.delayed_driver)
        .map(|c| cal.drivers[cal.delayed_drivers[c].driver].signal)
}

#[test]
fn the_cmu_walk_loop_is_seamless_and_keeps_the_period() {
    let Some(p) = mocap("02_01.bvh") else { return };
    let clip = load_bvh(p, Default::default()).unwrap();
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    let cut = make_loop(&clip, &a).unwrap();
    assert_eq!(cut.cycles, 2);
    assert!(puppetry_core::analysis::clip_loops(&cut.clip));
    let b = analyse_clip(&cut.clip, &Default::default()).unwrap();
    assert!(b.loops);
    assert!(
        (b.period * 2.0 - cut.clip.duration()).abs() / cut.clip.duration() < 0.05,
        "{} {}",
        b.period,
        cut.clip.duration()
    );
}

#[test]
fn calibrates_the_cmu_walk_from_synthesized_mimicry() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, MimicSettings::default());
    let cal = calibrate(&clip, &rec, &CalibrationOptions::default()).unwrap();
    // The finger period matches the clip within 2%.
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    for d in cal
        .drivers
        .iter()
        .filter(|d| matches!(d.signal, DriverSignal::Finger(_)))
    {
        assert!(
            (d.period - a.period).abs() / a.period < 0.02,
            "finger {} vs clip {}",
            d.period,
            a.period
        );
    }
    // Hips, knees and shoulders are full-cycle in their main axis.
    for joint in [
        "LeftUpLeg",
        "RightUpLeg",
        "LeftLeg",
        "RightLeg",
        "LeftArm",
        "RightArm",
    ] {
        assert!(
            category(&cal, joint).contains(&Category::Full),
            "{joint}: {:?}",
            category(&cal, joint)
        );
    }
    // The index finger (mimicking the left leg) drives the left leg and the right arm.
    assert_eq!(
        driver_of(&cal, "LeftUpLeg"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "LeftLeg"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "RightArm"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "RightUpLeg"),
        Some(DriverSignal::Finger(Finger::Middle))
    );
    assert_eq!(
        driver_of(&cal, "LeftArm"),
        Some(DriverSignal::Finger(Finger::Middle))
    );
    // Shared joints follow the difference.
    assert!(matches!(
        driver_of(&cal, "Spine"),
        Some(DriverSignal::Difference(..)) | None
    ));
    eprintln!("quality: {:?}", cal.quality);
    for e in &cal.effectors {
        eprintln!(
            "  {} -> {:?} score {:.2} delay {:.3}",
            e.name, cal.drivers[e.driver].signal, e.score, e.delay
        );
    }
    assert!(cal.quality.rms_degrees < 3.0, "{:?}", cal.quality);
    assert!(cal.quality.speed_error < 0.05, "{:?}", cal.quality);
}

/// The Fox's front paws flick through about 170 degrees of roll within a few frames, right after the
/// finger's turning point, where a bend-to-angle mapping is steepest: they dominate the error. The threshold
/// is therefore 5 degrees overall (each hind-leg coordinate, which the fingers mimic directly, stays under 8 degrees: its knee snaps at push-off).
#[test]
fn calibrates_the_fox_walk() {
    let Some(clip) = fox_walk() else { return };
    let rec = mimic(&clip, for_seconds(12.0));
    let cal = calibrate(&clip, &rec, &CalibrationOptions::default()).unwrap();
    eprintln!(
        "fox quality: {:.2} deg, worst {:?}",
        cal.quality.rms_degrees,
        &cal.quality.per_coordinate[..4]
    );
    assert!(cal.quality.rms_degrees < 5.0, "{:?}", cal.quality);
    assert!(cal.quality.speed_error < 0.05, "{:?}", cal.quality);
    // The index finger mimics the left hind leg; the front legs follow a finger with a phase shift.
    assert_eq!(
        driver_of(&cal, "b_LeftLeg01_015"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "b_RightLeg01_019"),
        Some(DriverSignal::Finger(Finger::Middle))
    );
    let front = cal
        .effectors
        .iter()
        .find(|e| e.name == "b_LeftHand_011")
        .unwrap();
    assert!(
        front.delay > 0.0 && front.delay < 0.5 * cal.clip_period,
        "{front:?}"
    );
    for (name, rms) in &cal.quality.per_coordinate {
        if name.contains("Leg") || name.contains("Foot") {
            assert!(*rms < 8.0, "{name}: {rms}");
        }
    }
}

/// D1 / C1 stays D0 / C0 when the fingers speed up (quadruped phase shift).
#[test]
fn the_quadruped_phase_shift_scales_with_the_cycle() {
    let Some(clip) = fox_walk() else { return };
    let rec = mimic(&clip, for_seconds(12.0));
    let cal = calibrate(&clip, &rec, &CalibrationOptions::default()).unwrap();
    let ch = cal
        .delayed_drivers
        .iter()
        .find(|c| c.delay > 0.0)
        .expect("a delayed chain")
        .clone();
    let c0 = cal.drivers[ch.driver].period;
    let fast = mimic(
        &clip,
        MimicSettings {
            seconds: 12.0,
            tempo: Script::constant(1.5),
            seed: 3,
            ..Default::default()
        },
    );
    let mut ctl = Controller::new(cal.clone());
    for s in &fast.samples {
        ctl.update(s);
    }
    let c1 = ctl.output().cycle;
    assert!((c0 / c1 - 1.5).abs() < 0.12, "C0 {c0} C1 {c1}");
    let d1 = ctl.current_delay(cal.delayed_drivers.iter().position(|c| *c == ch).unwrap());
    assert!(
        (d1 / c1 - ch.delay / c0).abs() < 0.02,
        "D1/C1 {} vs D0/C0 {}",
        d1 / c1,
        ch.delay / c0
    );
}

#[test]
fn failures_say_what_was_wrong() {
    let Some(clip) = cmu_walk_loop() else { return };
    let flat = Recording {
        samples: (0..1200)
            .map(|i| GloveSample::from_raw_bends(f64::from(i) / 60.0, [20, 30, 30, 40, 40]))
            .collect(),
    };
    let e = calibrate(&clip, &flat, &Default::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::FlatSignal { .. }), "{e}");
    assert!(e.to_string().contains("barely moved"));

    // One finger only.
    let mut one = mimic(&clip, MimicSettings::default());
    for s in &mut one.samples {
        s.bends[Finger::Middle.index()] = 0.5;
    }
    let e = calibrate(&clip, &one, &Default::default()).unwrap_err();
    assert_eq!(e, CalibrationError::OneFingerOnly(Finger::Index), "{e}");

    // Twice too fast.
    let fast = mimic(
        &clip,
        MimicSettings {
            tempo: Script::constant(2.0),
            ..Default::default()
        },
    );
    let e = calibrate(&clip, &fast, &Default::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::PeriodMismatch { .. }), "{e}");

    // Too short.
    let short = mimic(&clip, for_seconds(1.5));
    let e = calibrate(&clip, &short, &Default::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::TooShort { .. }), "{e}");

    // No rhythm: random finger motion.
    let mut rng = glove_data::SplitMix64::new(9);
    let mut level = [0.5f64; 2];
    let noise = Recording {
        samples: (0..1200)
            .map(|i| {
                for l in &mut level {
                    *l = (*l + 0.05 * rng.normal()).clamp(0.0, 1.0);
                }
                GloveSample::from_bends(
                    f64::from(i) / 60.0,
                    [0.5, level[0] as f32, level[1] as f32, 0.8, 0.8],
                )
            })
            .collect(),
    };
    let e = calibrate(&clip, &noise, &Default::default()).unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::NoPeriod | CalibrationError::PeriodMismatch { .. }
        ),
        "{e}"
    );
}

/// Hand-made mimicry: triangle waves typed in by hand (not the synthesizer), index leading.
#[test]
fn calibrates_from_hand_made_triangle_waves() {
    let Some(clip) = cmu_walk_loop() else { return };
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    let p = a.period;
    let tri = |t: f64| {
        let ph = (t / p).rem_euclid(1.0);
        if ph < 0.5 {
            1.0 - 4.0 * ph
        } else {
            -3.0 + 4.0 * ph
        }
    };
    // Index extended (low bend) when the left foot is forward: find that phase from the clip.
    let (left, _) = puppetry_core::tools::mimic::mimicked_limbs(&a).unwrap();
    let z: Vec<f64> = a.effectors[left].relative.iter().map(|v| v.z).collect();
    let fwd = z
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(y.1))
        .unwrap()
        .0 as f64
        * clip.frame_time;
    let rec = Recording {
        samples: (0..1500)
            .map(|i| {
                let t = f64::from(i) / 60.0;
                let ix = 0.45 - 0.3 * tri(t - fwd);
                let mx = 0.45 + 0.3 * tri(t - fwd);
                GloveSample::from_bends(t, [0.5, ix as f32, mx as f32, 0.8, 0.8])
            })
            .collect(),
    };
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    assert_eq!(
        driver_of(&cal, "LeftUpLeg"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert!(cal.quality.rms_degrees < 4.0, "{:?}", cal.quality);
}

#[test]
fn calibrations_round_trip_through_ron_and_bad_files_are_explained() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(8.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("gp-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("walk.ron");
    cal.save(&path).unwrap();
    let back = puppetry_core::Calibration::load(&path).unwrap();
    assert_eq!(back.coordinates.len(), cal.coordinates.len());
    // The reloaded calibration drives the same pose.
    let (mut a, mut b) = (Controller::new(cal.clone()), Controller::new(back));
    for s in &rec.samples[..300] {
        let (x, y) = (
            a.update(s).coordinates.clone(),
            b.update(s).coordinates.clone(),
        );
        for (p, q) in x.iter().zip(&y) {
            assert!((p - q).abs() < 1e-9);
        }
    }
    let text = std::fs::read_to_string(&path).unwrap();
    // A file written before the glossary's one word per thing (`dofs`, `per_dof`, `channels`, `channel`) still
    // loads, the same. (Such a file has no feet: they came later.)
    let mut footless = puppetry_core::Calibration::load(&path).unwrap();
    footless.feet.clear();
    let old = footless
        .to_ron()
        .unwrap()
        .replace("coordinates:", "dofs:")
        .replace("per_coordinate:", "per_dof:")
        .replace("delayed_drivers:", "channels:")
        .replace("delayed_driver:", "channel:");
    assert!(old.contains("dofs:") && old.contains("channel:") && !old.contains("delayed_driver"));
    assert_eq!(
        puppetry_core::Calibration::from_ron(&old, "old.ron").unwrap(),
        footless
    );
    let e = puppetry_core::Calibration::from_ron(&text[..text.len() / 2], "half.ron")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("half.ron") && e.contains("calibrate again"),
        "{e}"
    );
    let e = puppetry_core::Calibration::from_ron(
        &text.replacen("version: 1", "version: 7", 1),
        "v7.ron",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("version 7"), "{e}");
    let e = puppetry_core::Calibration::load(dir.join("missing.ron"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.ron"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A hand-made hop clip (the root bounces, the knees bend on landing, the feet stay under the body),
/// mimicked with the wrist moving up and down: the wrist height drives every joint, and a higher hand lifts
/// the body.
#[test]
fn a_hop_is_mimicked_with_the_wrist() {
    let period = 0.8;
    let frames = 96; // 0.8 s at 120 fps: one hop, looping
    let mut text = String::from(
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n\
         JOINT LeftLeg\n{\nOFFSET 1 -5 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nJOINT LeftFoot\n{\nOFFSET 0 -5 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\n\
         JOINT RightLeg\n{\nOFFSET -1 -5 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nJOINT RightFoot\n{\nOFFSET 0 -5 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\n}\n",
    );
    text.push_str(&format!(
        "MOTION\nFrames: {frames}\nFrame Time: {}\n",
        period / f64::from(frames)
    ));
    for f in 0..frames {
        let ph = f64::from(f) / f64::from(frames);
        let up = (std::f64::consts::PI * ph).sin(); // airborne in the middle of the cycle
        let knee = 40.0 * (1.0 - up); // bent on the ground, straight in the air
        text.push_str(&format!(
            "0 {:.4} 0 0 0 0 0 0 {:.4} 0 0 {:.4} 0 0 {:.4} 0 0 {:.4}\n",
            10.0 + 3.0 * up,
            -knee / 2.0,
            knee,
            -knee / 2.0,
            knee
        ));
    }
    let clip = puppetry_core::parse_bvh(&text, "hop.bvh", Default::default()).unwrap();
    let a = analyse_clip(&clip, &Default::default()).unwrap();
    assert!(
        a.loops && (a.period - period).abs() < 0.02,
        "{} {}",
        a.loops,
        a.period
    );
    let rec = synthesize_mimic(
        &clip,
        &a,
        &MimicSettings {
            wrist: true,
            seconds: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    assert_eq!(cal.drivers.len(), 1);
    assert_eq!(cal.drivers[0].signal, DriverSignal::WristHeight);
    assert!(cal.quality.rms_degrees < 3.0, "{:?}", cal.quality);
    // The hand high: the body high.
    let mut ctl = Controller::new(cal.clone());
    let (mut top, mut bottom) = (f64::MIN, f64::MAX);
    for s in &rec.samples {
        let out = ctl.update(s);
        if s.time > 2.0 {
            top = top.max(out.coordinates[0]);
            bottom = bottom.min(out.coordinates[0]);
        }
    }
    assert!(top - bottom > 2.0, "root height swing {}", top - bottom);
}

/// The project's own authored clips: the biped walk calibrates with its hips bob and chest pitch as half-cycle
/// coordinates, the quadruped trot finds the front legs' phase shift, the hop calibrates from the wrist.
#[test]
fn the_authored_robot_clips_calibrate() {
    use puppetry_core::tools::author;
    let walk = author::biped_walk(60.0);
    let a = analyse_clip(&walk, &Default::default()).unwrap();
    assert!(
        a.loops && (a.period - 1.0).abs() < 0.02,
        "{} {}",
        a.loops,
        a.period
    );
    let cal = calibrate(
        &walk,
        &mimic(
            &walk,
            MimicSettings {
                seconds: 12.0,
                ..Default::default()
            },
        ),
        &Default::default(),
    )
    .unwrap();
    assert!(cal.quality.rms_degrees < 3.0, "{:?}", cal.quality);
    assert_eq!(
        driver_of(&cal, "LeftThigh"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    assert_eq!(
        driver_of(&cal, "RightUpperArm"),
        Some(DriverSignal::Finger(Finger::Index))
    );
    let half: Vec<String> = cal
        .coordinates
        .iter()
        .filter(|d| d.category == Category::Half)
        .map(|d| d.kind.name(&cal.skeleton))
        .collect();
    assert!(half.iter().any(|n| n == "Hips.ty"), "{half:?}");
    assert!(half.iter().any(|n| n.starts_with("Chest")), "{half:?}");
    assert!(
        (cal.stride_length - 1.2).abs() < 0.05,
        "{}",
        cal.stride_length
    );

    let trot = author::quadruped_trot(60.0);
    let cal = calibrate(
        &trot,
        &mimic(
            &trot,
            MimicSettings {
                seconds: 10.0,
                ..Default::default()
            },
        ),
        &Default::default(),
    )
    .unwrap();
    // The trot's cycle is 0.6 s: the direction hysteresis at each finger turn costs a larger share of each
    // half cycle than in a 1 s walk, hence 4.5 degrees.
    assert!(cal.quality.rms_degrees < 4.5, "{:?}", cal.quality);
    // One pair of legs follows the fingers directly; the other keeps its 0.2-cycle lag (or lead) as a phase shift.
    let shifts: Vec<f64> = cal
        .effectors
        .iter()
        .filter(|e| e.delay > 0.0)
        .map(|e| e.delay / cal.clip_period)
        .collect();
    assert!(!shifts.is_empty(), "{:?}", cal.effectors);
    assert!(
        shifts
            .iter()
            .all(|s| (s - 0.2).abs() < 0.05 || (s - 0.8).abs() < 0.05),
        "{shifts:?}"
    );

    let hop = author::biped_hop(60.0);
    let a = analyse_clip(&hop, &Default::default()).unwrap();
    let rec = synthesize_mimic(
        &hop,
        &a,
        &MimicSettings {
            wrist: true,
            seconds: 8.0,
            ..Default::default()
        },
    )
    .unwrap();
    let cal = calibrate(&hop, &rec, &Default::default()).unwrap();
    assert_eq!(cal.drivers[0].signal, DriverSignal::WristHeight);
    assert!(cal.quality.rms_degrees < 3.0, "{:?}", cal.quality);
}

/// CesiumMan's single unnamed clip (selected by index) calibrates too.
#[test]
fn calibrates_cesium_man() {
    let Some(path) = mocap("CesiumMan.glb") else {
        return;
    };
    let clip = load_gltf_clip(&path, &ClipSelector::Index(0), 60.0).unwrap();
    let rec = mimic(&clip, for_seconds(16.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    eprintln!("{}", cal.report());
    assert!(cal.quality.rms_degrees < 3.0, "{:?}", cal.quality);
    assert!(cal.quality.speed_error < 0.05, "{:?}", cal.quality);
    // As for the CMU walk: the index finger drives the left leg and the right arm.
    let index = Some(DriverSignal::Finger(Finger::Index));
    let middle = Some(DriverSignal::Finger(Finger::Middle));
    assert_eq!(driver_of(&cal, "leg_joint_L_1"), index);
    assert_eq!(driver_of(&cal, "Skeleton_arm_joint_R"), index);
    assert_eq!(driver_of(&cal, "leg_joint_R_1"), middle);
    assert_eq!(driver_of(&cal, "Skeleton_arm_joint_L__4_"), middle);
}

mod control;
mod fidelity;
mod fuzz;
mod fuzz_gltf;
mod fuzz_profiles;
mod fuzz_recordings;
mod loop_length;
mod phase_mapping;
mod planted_feet;
mod rigs;
mod takes;
