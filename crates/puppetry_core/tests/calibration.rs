//! The paper's calibration and control on real motion capture, with synthesized and hand-made mimicry.

use glove_data::Script;
use glove_data::{Finger, GloveSample, Recording};
use puppetry_core::RotationExt;
use puppetry_core::analysis::analyse_clip;
use puppetry_core::calibration::{
    CalibrationError, CalibrationOptions, Category, DriverSignal, calibrate,
};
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
fn faster_fingers_give_a_shorter_cycle_and_extrapolation_is_bounded() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, MimicSettings::default());
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let c0 = cal.drivers[0].period;
    // 10 s at tempo 1, then 1.5.
    let control = mimic(
        &clip,
        MimicSettings {
            tempo: Script::parse("0:1,10:1,10.01:1.5").unwrap(),
            seconds: 20.0,
            seed: 5,
            ..Default::default()
        },
    );
    let mut ctl = Controller::new(cal.clone());
    let mut cycle_after = None;
    for s in &control.samples {
        let out = ctl.update(s);
        if s.time > 10.0 + 2.0 * c0 / 1.5 && cycle_after.is_none() {
            cycle_after = Some(out.cycle);
        }
    }
    let c1 = cycle_after.unwrap();
    assert!((c0 / c1 - 1.5).abs() < 0.1, "C0 {c0} C1 {c1}");

    // Fingers 30% beyond the calibrated range: joints go at most 15% of the finger range (times the mapping's
    // end slope) beyond what the mapping reaches inside the range, and never past the joint limits.
    let d = &cal.drivers[0];
    let range = d.hi - d.lo;
    let mut ctl = Controller::new(cal.clone());
    let bounds: Vec<Option<(f64, f64)>> = cal
        .coordinates
        .iter()
        .map(|mapping| {
            let (inc, dec) = (mapping.inc.as_ref()?, mapping.dec.as_ref()?);
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            let mut slope: f64 = 0.0;
            for f in [inc, dec] {
                for i in 0..=200 {
                    let y = f.eval(f.lo + (f.hi - f.lo) * f64::from(i) / 200.0);
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
                slope = slope.max(f.slope(f.lo).abs()).max(f.slope(f.hi).abs());
            }
            let reach = slope * 0.15 * (inc.hi - inc.lo);
            Some((
                (lo - reach).max(mapping.limits.0),
                (hi + reach).min(mapping.limits.1),
            ))
        })
        .collect();
    let mut beyond = 0;
    for i in 0..2400 {
        let t = f64::from(i) / 120.0;
        let ph = (t / c0).rem_euclid(1.0);
        let wave = 0.5 - 0.5 * (std::f64::consts::TAU * ph).cos();
        let x = d.lo - 0.3 * range + 1.6 * range * wave;
        let y = d.lo - 0.3 * range + 1.6 * range * (1.0 - wave);
        let s = GloveSample::from_bends(
            t,
            [
                0.5,
                x.clamp(0.0, 1.0) as f32,
                y.clamp(0.0, 1.0) as f32,
                0.8,
                0.8,
            ],
        );
        let out = ctl.update(&s);
        if x > d.hi || x < d.lo {
            beyond += 1;
        }
        for (k, b) in bounds.iter().enumerate() {
            let Some((lo, hi)) = b else { continue };
            let v = out.coordinates[k];
            let mapping = &cal.coordinates[k];
            assert!(
                v >= mapping.limits.0 - 1e-9 && v <= mapping.limits.1 + 1e-9,
                "{} past its limits",
                mapping.kind.name(&cal.skeleton)
            );
            // Rest blending can pull toward the rest value, which lies inside the clip's range.
            let (lo, hi) = (lo.min(mapping.rest), hi.max(mapping.rest));
            assert!(
                v >= lo - 1e-6 && v <= hi + 1e-6,
                "{} = {v} outside {lo}..{hi}",
                mapping.kind.name(&cal.skeleton)
            );
        }
    }
    assert!(
        beyond > 500,
        "the test signal must spend time beyond the range"
    );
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
    // loads, the same.
    let old = text
        .replace("coordinates:", "dofs:")
        .replace("per_coordinate:", "per_dof:")
        .replace("delayed_drivers:", "channels:")
        .replace("delayed_driver:", "channel:");
    assert!(old.contains("dofs:") && old.contains("channel:") && !old.contains("delayed_driver"));
    assert_eq!(
        puppetry_core::Calibration::from_ron(&old, "old.ron").unwrap(),
        puppetry_core::Calibration::load(&path).unwrap()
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

#[test]
fn fingers_stopping_settle_into_the_rest_pose() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(10.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let mut ctl = Controller::new(cal.clone());
    for s in &rec.samples {
        ctl.update(s);
    }
    assert!(ctl.output().moving && ctl.output().speed > 0.0);
    let last = *rec.samples.last().unwrap();
    for i in 1..=300 {
        let mut s = last;
        s.time += f64::from(i) / 60.0;
        ctl.update(&s);
    }
    let out = ctl.output();
    assert!(
        !out.moving
            && out.speed < 0.01 * cal.stride_length / cal.clip_period
            && out.rest_blend > 0.95,
        "{} {} {}",
        out.moving,
        out.speed,
        out.rest_blend
    );
    for (k, d) in cal.coordinates.iter().enumerate() {
        assert!(
            (out.coordinates[k] - d.rest).abs() <= 0.05 * (d.clip_range.1 - d.clip_range.0) + 1e-9
        );
    }
}

/// A LucidGloves-style glove tracks no wrist: the calibration takes its fingers alone, the joystick turns
/// (through the same gain and dead zone as a wrist's yaw) and the joystick's click hops; a tracked wrist's
/// glove does not hop on that button.
#[test]
fn a_glove_without_a_wrist_steers_with_its_joystick_and_hops_with_a_button() {
    let Some(clip) = cmu_walk_loop() else { return };
    let mut rec = mimic(&clip, for_seconds(10.0));
    for s in &mut rec.samples {
        s.wrist = None;
        s.joystick = Some([0.0, 0.0]);
    }
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let settings = &cal.settings;
    let mut ctl = Controller::new(cal.clone());
    let mut run = |joystick: [f32; 2], buttons: u8, wrist: bool| {
        let mut out = (0.0, 0.0, false);
        for s in &rec.samples[..300] {
            let mut s = *s;
            s.joystick = Some(joystick);
            s.buttons = glove_data::Buttons(buttons);
            if wrist {
                s.wrist = Some(glove_data::WristPose {
                    position: [0.0, cal.wrist_height as f32, 0.3],
                    orientation: None,
                });
            }
            let o = ctl.update(&s);
            out = (o.turn_rate, o.hop, o.moving);
        }
        out
    };
    let (turn, hop, moving) = run([1.0, 0.0], 0, false);
    let want = -settings.turn_gain * (settings.joystick_yaw - settings.yaw_deadzone);
    assert!(
        (turn - want).abs() < 1e-9 && turn < 0.0,
        "full right: {turn}"
    );
    assert_eq!(hop, 0.0);
    assert!(moving, "the fingers still walk");
    let (turn, _, _) = run([-0.5, 0.3], 0, false);
    assert!(turn > 0.0, "half left turns left: {turn}");
    let (turn, _, _) = run([0.05, 0.0], 0, false);
    assert_eq!(turn, 0.0, "a joystick's drift is inside the dead zone");
    let (_, hop, _) = run([0.0, 0.0], glove_data::Buttons::C, false);
    assert_eq!(hop, settings.button_hop_rise);
    assert!(hop > settings.hop_threshold);
    let (_, hop, _) = run([0.0, 0.0], glove_data::Buttons::A, false);
    assert_eq!(hop, 0.0, "another button does not hop");
    let (_, hop, _) = run([0.0, 0.0], glove_data::Buttons::C, true);
    assert_eq!(hop, 0.0, "a tracked wrist hops with the wrist only");
    // Files saved before these settings load with their defaults.
    let text = ron::to_string(&cal).unwrap();
    let old = text
        .replace(&format!(",joystick_yaw:{:?}", settings.joystick_yaw), "")
        .replace(&format!(",hop_buttons:{}", settings.hop_buttons), "")
        .replace(
            &format!(",button_hop_rise:{:?}", settings.button_hop_rise),
            "",
        );
    assert!(
        !old.contains("joystick_yaw"),
        "{}",
        &old[..200.min(old.len())]
    );
    let back: puppetry_core::Calibration = ron::from_str(&old).unwrap();
    assert_eq!(back.settings, cal.settings);
}

#[test]
fn controllers_sharing_one_compiled_calibration_stay_independent() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, MimicSettings::default());
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let fast = mimic(
        &clip,
        MimicSettings {
            tempo: Script::constant(1.5),
            seed: 11,
            ..Default::default()
        },
    );
    let compiled = CompiledCalibration::new(cal.clone());
    let mut shared = [
        Controller::from_compiled(compiled.clone()),
        Controller::from_compiled(compiled.clone()),
    ];
    assert!(shared[0].compiled().ptr_eq(shared[1].compiled()));
    let mut own = [Controller::new(cal.clone()), Controller::new(cal)];
    assert!(!own[0].compiled().ptr_eq(&compiled));
    for (a, b) in rec.samples.iter().zip(&fast.samples) {
        for (k, s) in [a, b].into_iter().enumerate() {
            shared[k].update(s);
            own[k].update(s);
            assert_eq!(shared[k].output().coordinates, own[k].output().coordinates);
            assert_eq!(shared[k].output().speed, own[k].output().speed);
        }
    }
    // The two recordings differ, so the two shared controllers ended in different states.
    assert_ne!(shared[0].output().cycle, shared[1].output().cycle);
}

#[test]
fn minutes_of_play_leave_the_rest_blend_exactly_live() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(10.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let mut ctl = Controller::new(cal);
    // Four minutes at 30 Hz: long enough for an unsnapped exponential approach to reach the subnormals
    // (a factor 0.875 a frame passes 1e-308 after about 5300 frames).
    let span = rec.samples.last().unwrap().time + 1.0 / 240.0;
    let frames = 240 * 30;
    for f in 0..frames {
        let t = f64::from(f) / 30.0;
        let mut s = rec.samples[((t % span) * 240.0) as usize % rec.samples.len()];
        s.time = t;
        ctl.update(&s);
        let b = ctl.output().rest_blend;
        assert!(b == 0.0 || b.is_normal(), "frame {f}: rest blend {b:e}");
    }
    assert!(ctl.output().moving);
    assert_eq!(ctl.output().rest_blend, 0.0);
}

/// Walk and run of one character, each mimicked once: fast fingers give the run's pose, not a sped-up walk,
/// and the switch does not pop.
#[test]
fn walk_and_run_blend_by_cadence() {
    let Some(path) = mocap("Fox.glb") else { return };
    let walk = load_gltf_clip(&path, &ClipSelector::parse("Walk"), 60.0).unwrap();
    let run = load_gltf_clip(&path, &ClipSelector::parse("Run"), 60.0).unwrap();
    let cal_walk = calibrate(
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
    let cal_run = calibrate(
        &run,
        &mimic(
            &run,
            MimicSettings {
                seconds: 12.0,
                seed: 2,
                ..Default::default()
            },
        ),
        &Default::default(),
    )
    .unwrap();
    let (walk_period, run_period) = (cal_walk.clip_period, cal_run.clip_period);
    // The Fox's Run is a bounding gait with a longer cycle than its walk (1.16 s vs 0.71 s): the blend follows
    // whichever cadence (and amplitude) each clip was mimicked at, so the test uses the clips' own cycles.
    assert!(
        (run_period - walk_period).abs() > 0.2,
        "Fox Run cycle {run_period} vs Walk {walk_period}"
    );
    let mut blend = puppetry_core::blend::BlendController::new(vec![cal_walk, cal_run]).unwrap();
    // Mimic the walk at its own tempo, then the run at its own (a ramp between them).
    let settings = MimicSettings {
        seconds: 24.0,
        tempo: Script::parse("0:1,8:1,12:0.7,24:0.7").unwrap(),
        seed: 7,
        ..Default::default()
    };
    // Fingers follow the run's limbs, first slowed to the walk's cadence, then at the run's own.
    let rec = mimic(
        &run,
        MimicSettings {
            tempo: Script::parse(&format!(
                "0:{},8:{},12:1,24:1",
                run_period / walk_period,
                run_period / walk_period
            ))
            .unwrap(),
            ..settings
        },
    );
    let mut early = Vec::new();
    let mut late = Vec::new();
    // A pop is the blend turning a joint further in one frame than either clip's own controller does.
    let mut max_pop: f64 = 0.0;
    let mut prev: Option<[Vec<puppetry_core::DQuat>; 3]> = None;
    for s in &rec.samples {
        let rots = blend.update(s).pose.rotations.clone();
        let w = blend.weights();
        if (5.0..8.0).contains(&s.time) {
            early.push(w[1]);
        }
        if (20.0..24.0).contains(&s.time) {
            late.push(w[1]);
        }
        let now = [
            rots,
            blend.member_output(0).unwrap().pose.rotations.clone(),
            blend.member_output(1).unwrap().pose.rotations.clone(),
        ];
        if let Some(p) = &prev {
            for j in 0..now[0].len() {
                let step = |k: usize| {
                    p[k][j]
                        .conjugate()
                        .mul_quat(now[k][j])
                        .rotation_angle()
                        .to_degrees()
                };
                max_pop = max_pop.max(step(0) - step(1).max(step(2)));
            }
        }
        prev = Some(now);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&early) < 0.3,
        "run weight while walking: {}",
        mean(&early)
    );
    assert!(
        mean(&late) > 0.7,
        "run weight while running: {}",
        mean(&late)
    );
    assert!(
        max_pop < 5.0,
        "the blend turned a joint {max_pop} deg further in one frame than either clip"
    );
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

mod rigs {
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

    fn prepared(clip: Clip) -> Reference {
        let options = PrepareOptions {
            detect_up: true,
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
}

mod fidelity {
    //! Fidelity for the realistic player on another take than the one calibrated on (docs/fidelity.md). The
    //! bounds are today's figures with a margin: they catch regressions; the targets are in the docs.
    use super::*;
    use puppetry_core::tools::eval::{PlayerKind, evaluate};
    use puppetry_core::{PrepareOptions, prepare_reference};

    #[test]
    fn the_realistic_player_drives_the_cmu_take_on_another_take() {
        let Some(p) = mocap("02_01.bvh") else { return };
        let options = PrepareOptions {
            detect_up: true,
            drop_first_frame: None,
            max_loop_cycles: None,
        };
        let r = prepare_reference(
            load_bvh(p, Default::default()).unwrap(),
            options,
            &Default::default(),
        )
        .unwrap();
        let f = evaluate(&r, PlayerKind::Realistic, &Default::default(), true).unwrap();
        assert!(f.leg_rms < 4.2, "{}", f.summary(true));
        assert!(
            f.tempo_ratio.is_some_and(|r| (r / 1.5 - 1.0).abs() < 0.02),
            "{}",
            f.summary(false)
        );
        assert!(f.speed_error < 0.05, "{}", f.summary(false));
        assert!(
            f.per_joint.iter().any(|(n, _)| n == "LeftLeg"),
            "{:?}",
            f.per_joint
        );
    }
}

mod takes {
    use super::*;

    #[test]
    fn a_t_pose_reference_frame_is_detected() {
        let Some(jumps) = mocap("01_01.bvh") else {
            return;
        };
        let clip = load_bvh(jumps, Default::default()).unwrap();
        assert!(puppetry_core::body::first_frame_is_reference(&clip));
        let Some(walk) = mocap("02_01.bvh") else {
            return;
        };
        let clip = load_bvh(walk, Default::default()).unwrap();
        assert!(!puppetry_core::body::first_frame_is_reference(&clip));
    }

    #[test]
    fn a_match_below_the_documented_score_is_refused() {
        let Some(clip) = cmu_walk_loop() else { return };
        let rec = mimic(&clip, for_seconds(12.0));
        let options = CalibrationOptions {
            min_match_score: 0.99,
            ..Default::default()
        };
        match calibrate(&clip, &rec, &options) {
            Err(e @ CalibrationError::WeakMatch { .. }) => {
                let m = e.to_string();
                assert!(m.contains("extend") && m.contains("0.99"), "{m}");
            }
            other => panic!("{:?}", other.map(|c| c.report())),
        }
        // The default accepts a real mimic.
        assert!(calibrate(&clip, &rec, &Default::default()).is_ok());
    }
}

mod fuzz {
    //! Corrupt and hostile calibration files through the whole pipeline: load, drive the controller, report and
    //! plot. No case may panic, run away, or put a non-finite number into a pose.
    use super::*;
    use glove_data::SplitMix64;
    use puppetry_core::Calibration;

    #[test]
    fn corrupt_calibration_files_never_panic_or_poison_a_pose() {
        let walk = puppetry_core::tools::author::biped_walk(30.0);
        let mut cal =
            calibrate(&walk, &mimic(&walk, for_seconds(8.0)), &Default::default()).unwrap();
        for d in &mut cal.coordinates {
            d.samples_inc.clear();
            d.samples_dec.clear();
        }
        let text = cal.to_ron().unwrap();
        let nums = puppetry_testdata::number_spans(&text);
        assert!(nums.len() > 100, "{}", nums.len());
        let hostile = [
            "NaN", "inf", "-inf", "1e300", "-1e300", "0", "-1", "999", "1e-300", "3", "65536",
        ];
        let mut rng = SplitMix64::new(11);
        let samples: Vec<GloveSample> = (0..60)
            .map(|i| {
                let t = f64::from(i) / 30.0;
                let v = (0.5 + 0.6 * (t * 6.0).sin()) as f32;
                GloveSample::from_bends(t, [0.5, v, 1.0 - v, 0.5, 0.5])
            })
            .collect();
        let (mut loaded, mut refused) = (0, 0);
        let cases = 10_000;
        let started = std::time::Instant::now();
        for case in 0..cases {
            let mut t = text.clone();
            match case % 4 {
                // One number made hostile.
                0 | 1 => {
                    let (s, l) = nums[(rng.next_u64() % nums.len() as u64) as usize];
                    let v = hostile[(rng.next_u64() % hostile.len() as u64) as usize];
                    t.replace_range(s..s + l, v);
                }
                // Several numbers at once.
                2 => {
                    for _ in 0..4 {
                        let (s, l) = nums[(rng.next_u64() % nums.len() as u64) as usize];
                        let v = hostile[(rng.next_u64() % hostile.len() as u64) as usize];
                        if s + l <= t.len() && t.is_char_boundary(s) && t.is_char_boundary(s + l) {
                            t.replace_range(s..s + l, v);
                        }
                    }
                }
                // Truncated anywhere.
                _ => {
                    let mut at = (rng.next_u64() % t.len() as u64) as usize;
                    while !t.is_char_boundary(at) {
                        at -= 1;
                    }
                    t.truncate(at);
                }
            }
            let one = std::time::Instant::now();
            let outcome = std::panic::catch_unwind(|| {
                let Ok(cal) = Calibration::from_ron(&t, "fuzz.ron") else {
                    return false;
                };
                let _ = cal.report();
                for d in &cal.coordinates {
                    let _ = puppetry_core::tools::plot::mapping_svg(&cal, d);
                }
                let mut ctl = Controller::new(cal);
                for s in &samples {
                    let o = ctl.update(s);
                    assert!(
                        o.coordinates.iter().all(|v| v.is_finite()),
                        "non-finite coordinate"
                    );
                    assert!(o.speed.is_finite() && o.turn_rate.is_finite() && o.hop.is_finite());
                    for (r, tr) in o.pose.rotations.iter().zip(&o.pose.translations) {
                        assert!([r.w, r.x, r.y, r.z].iter().all(|v| v.is_finite()));
                        assert!(tr.iter().all(|v| v.is_finite()));
                    }
                }
                true
            });
            match outcome {
                Ok(true) => loaded += 1,
                Ok(false) => refused += 1,
                Err(_) => panic!("case {case} panicked on:\n{}", &t),
            }
            assert!(
                one.elapsed().as_secs_f64() < 2.0,
                "case {case} took {:?}",
                one.elapsed()
            );
        }
        eprintln!(
            "{cases} corrupt calibrations: {loaded} loaded and drove finite poses, {refused} refused, in {:.1} s",
            started.elapsed().as_secs_f64()
        );
        assert!(loaded > 0 && refused > 0);
    }
}

mod fuzz_recordings {
    //! Corrupt recordings through the whole pipeline: read, calibrate, drive, write the BVH, read it back.
    use super::*;
    use glove_data::SplitMix64;
    use puppetry_core::Calibration;

    #[test]
    fn corrupt_recordings_never_panic_and_what_is_written_reads_back() {
        let walk = puppetry_core::tools::author::biped_walk(30.0);
        let rec = mimic(&walk, for_seconds(5.0));
        let path = std::env::temp_dir().join(format!("gp-fuzz-rec-{}.csv", std::process::id()));
        rec.save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).ok();
        let lines: Vec<&str> = text.lines().collect();
        let hostile = [
            "NaN", "inf", "-1", "64", "1e39", "1e300", "", "x", "0", "63", "1e15", "-1e9", "0.5",
        ];
        let mut rng = SplitMix64::new(5);
        let (mut calibrated, mut refused) = (0, 0);
        let cases = 10_000;
        for case in 0..cases {
            let mut rows: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
            for _ in 0..1 + rng.next_u64() % 6 {
                let r = 1 + (rng.next_u64() as usize % (rows.len() - 1));
                let mut cells: Vec<String> = rows[r].split(',').map(str::to_owned).collect();
                let c = rng.next_u64() as usize % cells.len();
                cells[c] = hostile[rng.next_u64() as usize % hostile.len()].to_owned();
                rows[r] = cells.join(",");
            }
            if case % 5 == 0 {
                let keep = 1 + rng.next_u64() as usize % rows.len();
                rows.truncate(keep);
            }
            let t = rows.join("\n");
            let outcome = std::panic::catch_unwind(|| {
                let Ok(rec) = Recording::read(t.as_bytes(), std::path::Path::new("fuzz.csv"))
                else {
                    return false;
                };
                let Ok(cal) = calibrate(&walk, &rec, &Default::default()) else {
                    return false;
                };
                cal.validate().unwrap();
                let back = Calibration::from_ron(&cal.to_ron().unwrap(), "fuzz.ron").unwrap();
                let mut ctl = Controller::new(back);
                let mut frames = Vec::new();
                for s in &rec.samples {
                    frames.push(ctl.update(s).pose.clone());
                }
                let mut out = Clip {
                    name: "fuzz".into(),
                    skeleton: cal.skeleton.clone(),
                    frame_time: 1.0 / 30.0,
                    frames,
                    raw_channels: None,
                };
                puppetry_core::bvh::ensure_channels(&mut out);
                let bvh = puppetry_core::write_bvh(&out);
                let read = puppetry_core::parse_bvh(&bvh, "fuzz.bvh", Default::default()).unwrap();
                assert_eq!(read.frames.len(), out.frames.len());
                true
            });
            match outcome {
                Ok(true) => calibrated += 1,
                Ok(false) => refused += 1,
                Err(_) => panic!("case {case} panicked on:\n{t}"),
            }
        }
        eprintln!(
            "{cases} corrupt recordings: {calibrated} calibrated and read back, {refused} refused"
        );
        assert!(calibrated > 0 && refused > 0);
    }
}

mod fuzz_gltf {
    //! Corrupt glTF characters through import and analysis: no panic, no hang, no runaway allocation.
    use super::*;
    use glove_data::SplitMix64;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Panics raised inside the gltf crate, counted by a hook this test installs (the importer installs none;
    /// it catches them and reports a corrupt file). Other panics go to the hook that was there.
    static GLTF_PANICS: AtomicUsize = AtomicUsize::new(0);

    fn count_gltf_reader_panics() {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                let in_gltf = info
                    .location()
                    .is_some_and(|l| l.file().replace('\\', "/").contains("/gltf-"));
                if in_gltf {
                    GLTF_PANICS.fetch_add(1, Ordering::Relaxed);
                } else {
                    previous(info);
                }
            }));
        });
    }

    fn gltf_reader_panics() -> usize {
        GLTF_PANICS.load(Ordering::Relaxed)
    }

    #[test]
    fn corrupt_gltf_files_never_panic_or_hang() {
        count_gltf_reader_panics();
        let Some(path) = mocap("Fox.glb") else { return };
        let bytes = std::fs::read(&path).unwrap();
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let json = 20..20 + json_len;
        let bin = 20 + json_len + 8..bytes.len();
        let digits: Vec<usize> = json
            .clone()
            .filter(|&i| bytes[i].is_ascii_digit())
            .collect();
        let dir = std::env::temp_dir().join(format!("gp-fuzz-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("fox.glb");
        let mut rng = SplitMix64::new(9);
        let (mut loaded, mut refused) = (0, 0);
        let cases = 10_000;
        for case in 0..cases {
            let mut b = bytes.clone();
            for _ in 0..1 + rng.next_u64() % 4 {
                if case % 2 == 0 {
                    // A digit of the JSON changed (indices, counts, offsets): same length, valid chunk sizes.
                    let i = digits[rng.next_u64() as usize % digits.len()];
                    b[i] = b'0' + (rng.next_u64() % 10) as u8;
                } else {
                    // Bytes of the binary chunk (keyframe times, values) changed.
                    let i = bin.start + rng.next_u64() as usize % (bin.end - bin.start);
                    b[i] = rng.next_u64() as u8;
                }
            }
            std::fs::write(&file, &b).unwrap();
            let started = std::time::Instant::now();
            let outcome = std::panic::catch_unwind(|| {
                let Ok(clip) = load_gltf_clip(&file, &ClipSelector::parse("Walk"), 60.0) else {
                    return false;
                };
                assert!(clip.frames.len() <= 60 * 600 + 1);
                for f in &clip.frames {
                    for (t, r) in f.translations.iter().zip(&f.rotations) {
                        assert!(t.iter().all(|v| v.is_finite()), "non-finite translation");
                        assert!([r.w, r.x, r.y, r.z].iter().all(|v| v.is_finite()));
                    }
                }
                let _ =
                    puppetry_core::prepare_reference(clip, Default::default(), &Default::default());
                true
            });
            match outcome {
                Ok(true) => loaded += 1,
                Ok(false) => refused += 1,
                Err(_) => panic!("case {case} panicked"),
            }
            assert!(
                started.elapsed().as_secs_f64() < 5.0,
                "case {case} took {:?}",
                started.elapsed()
            );
        }
        std::fs::remove_dir_all(&dir).ok();
        let caught = gltf_reader_panics();
        eprintln!(
            "{cases} corrupt glTF files: {loaded} imported, {refused} refused, {caught} reader panics caught"
        );
        assert!(loaded > 0 && refused > 0);
        // Every item the importer reads was checked first: the gltf crate was never left to panic.
        assert_eq!(caught, 0, "the glTF reader panicked on {caught} files");
    }
}

mod fuzz_profiles {
    //! Corrupt and hostile player profiles through the whole pipeline: read, blend their clips, drive, save
    //! again. No case may panic or put a non-finite number into a pose, and what loads saves again.
    use super::*;
    use glove_data::SplitMix64;
    use glove_data::bend_range::BendRange;
    use puppetry_core::Profile;
    use puppetry_core::blend::{BlendController, BlendRole};

    #[test]
    fn corrupt_profiles_never_panic_or_poison_a_pose() {
        let walk = puppetry_core::tools::author::biped_walk(30.0);
        let hop = puppetry_core::tools::author::biped_hop(30.0);
        let strip = |mut c: puppetry_core::Calibration| {
            for d in &mut c.coordinates {
                d.samples_inc.clear();
                d.samples_dec.clear();
            }
            c
        };
        let a = analyse_clip(&hop, &Default::default()).unwrap();
        let hop_rec = synthesize_mimic(
            &hop,
            &a,
            &MimicSettings {
                seconds: 8.0,
                wrist: true,
                ..Default::default()
            },
        )
        .unwrap();
        let profile = Profile::new(
            Some(BendRange {
                version: 1,
                min: [3, 4, 5, 6, 7],
                max: [50, 55, 60, 58, 56],
            }),
            vec![
                strip(
                    calibrate(&walk, &mimic(&walk, for_seconds(8.0)), &Default::default()).unwrap(),
                ),
                strip(calibrate(&hop, &hop_rec, &Default::default()).unwrap()),
            ],
        );
        let text = profile.to_ron().unwrap();
        let nums = puppetry_testdata::number_spans(&text);
        let hostile = ["NaN", "inf", "-1e300", "0", "-1", "999", "64", "2", "255"];
        let mut rng = SplitMix64::new(23);
        let samples: Vec<GloveSample> = (0..60)
            .map(|i| {
                let t = f64::from(i) / 30.0;
                let v = (0.5 + 0.6 * (t * 6.0).sin()) as f32;
                let mut s = GloveSample::from_bends(t, [0.5, v, 1.0 - v, 0.5, 0.5]);
                s.wrist = Some(glove_data::WristPose {
                    position: [0.0, 0.1 * (t * 4.0).sin() as f32, 0.35],
                    orientation: None,
                });
                s
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let (mut loaded, mut refused) = (0, 0);
        let cases = 3_000;
        for case in 0..cases {
            let mut t = text.clone();
            if case % 3 == 2 {
                let mut at = (rng.next_u64() % t.len() as u64) as usize;
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                t.truncate(at);
            } else {
                for _ in 0..(1 + case % 3) {
                    let (s, l) = nums[(rng.next_u64() % nums.len() as u64) as usize];
                    let v = hostile[(rng.next_u64() % hostile.len() as u64) as usize];
                    if s + l <= t.len() && t.is_char_boundary(s) && t.is_char_boundary(s + l) {
                        t.replace_range(s..s + l, v);
                    }
                }
            }
            let path = dir.path().join(format!("case{case}.profile.ron"));
            let outcome = std::panic::catch_unwind(|| {
                let p = match Profile::parse(&t, "fuzz.profile.ron") {
                    Ok(p) => p,
                    Err(e) => {
                        assert!(e.to_string().contains("fuzz.profile.ron"), "{e}");
                        return false;
                    }
                };
                let roles = [BlendRole::Gait, BlendRole::Hop];
                let members = p
                    .calibrations
                    .iter()
                    .cloned()
                    .zip(roles)
                    .map(|(c, r)| (Controller::new(c), r))
                    .collect();
                let mut blend = BlendController::with_roles(members).expect("one skeleton");
                for s in &samples {
                    let mut s = *s;
                    if let Some(r) = &p.bend_range {
                        r.apply(&mut s);
                    }
                    let o = blend.update(&s);
                    assert!(o.speed.is_finite() && o.turn_rate.is_finite() && o.hop.is_finite());
                    for (r, tr) in o.pose.rotations.iter().zip(&o.pose.translations) {
                        assert!([r.w, r.x, r.y, r.z].iter().all(|v| v.is_finite()));
                        assert!(tr.iter().all(|v| v.is_finite()));
                    }
                }
                // What loads saves again and reads back (its clips and bend range the same).
                p.save(&path).expect("a loaded profile saves");
                let back = Profile::load(&path).expect("a saved profile loads");
                let names = |p: &Profile| -> Vec<String> {
                    p.calibrations.iter().map(|c| c.clip_name.clone()).collect()
                };
                assert!(names(&back) == names(&p) && back.bend_range == p.bend_range);
                true
            });
            match outcome {
                Ok(true) => loaded += 1,
                Ok(false) => refused += 1,
                Err(_) => panic!("case {case} panicked on:\n{t}"),
            }
        }
        eprintln!(
            "{cases} corrupt profiles: {loaded} loaded, blended finite poses and saved again, {refused} refused"
        );
        assert!(loaded > 0 && refused > 0);
    }
}
