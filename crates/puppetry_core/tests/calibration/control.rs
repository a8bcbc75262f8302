//! The control stage from a calibration: faster fingers give a shorter cycle and the extrapolation is bounded,
//! stopped fingers settle into rest, a wristless glove steers with its joystick, controllers sharing a
//! compiled calibration stay independent, minutes of play stay exact, walk and run blend by cadence.
use super::*;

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
    // end slope) beyond what the mapping reaches inside the range, and never past the joint limits. A
    // coordinate mapped by phase follows the clip's curve scaled about its mean by the swing, at most by 1 and
    // twice the extrapolation (a swing 15% beyond each end of the range).
    let d = &cal.drivers[0];
    let range = d.hi - d.lo;
    let mut ctl = Controller::new(cal.clone());
    let by_phase = cal
        .coordinates
        .iter()
        .filter(|m| m.mapping == puppetry_core::calibration::model::Mapping::Phase)
        .count();
    assert!(by_phase > 0, "the walk maps some coordinates by phase");
    let bounds: Vec<Option<(f64, f64)>> = cal
        .coordinates
        .iter()
        .map(|mapping| {
            if mapping.mapping == puppetry_core::calibration::model::Mapping::Phase {
                let most = 1.0 + 2.0 * cal.settings.extrapolation;
                let (lo, hi) = mapping
                    .cycle
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
                let r = mapping.rest;
                return Some((
                    (r + most * (lo - r)).max(mapping.limits.0),
                    (r + most * (hi - r)).min(mapping.limits.1),
                ));
            }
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

/// A hop calibrated from wrist mimicry with every coordinate per bend (each goes through the wrist's turns).
fn hop_calibrated_per_bend(hop: &Clip) -> puppetry_core::Calibration {
    use puppetry_core::calibration::model::Mapping;
    let a = analyse_clip(hop, &Default::default()).unwrap();
    let rec = synthesize_mimic(
        hop,
        &a,
        &MimicSettings {
            seconds: 12.0,
            wrist: true,
            ..Default::default()
        },
    )
    .unwrap();
    let options = CalibrationOptions {
        choose_carry: false,
        ..Default::default()
    };
    let mut cal = calibrate(hop, &rec, &options).unwrap();
    assert_eq!(cal.drivers[0].signal, DriverSignal::WristHeight);
    for d in &mut cal.coordinates {
        if d.mapping == Mapping::Phase {
            d.mapping = Mapping::PerBend;
        }
    }
    cal
}

/// `cal` ([`hop_calibrated_per_bend`]) driven by a wrist that swings between `from` and `to` (fractions of its
/// calibrated range) at the calibrated period, with the turns carried or not: each frame after the first
/// period, how far the wrist is through its swing (0 at its pit, 1 at its tip) and the coordinates.
fn swinging(
    cal: &puppetry_core::Calibration,
    carry: bool,
    (from, to): (f64, f64),
) -> Vec<(f64, Vec<f64>)> {
    let mut cal = cal.clone();
    cal.settings.carry_turns = carry;
    let (lo, hi, period) = (cal.drivers[0].lo, cal.drivers[0].hi, cal.drivers[0].period);
    let mut ctl = Controller::new(cal);
    let rate = 120.0;
    let mut frames = Vec::new();
    for i in 0..(8.0 * rate) as usize {
        let t = i as f64 / rate;
        let u = 0.5 - 0.5 * (std::f64::consts::TAU * t / period).cos();
        let x = lo + (hi - lo) * (from + (to - from) * u);
        let mut s = GloveSample::from_bends(t, [0.5; 5]);
        s.wrist = Some(glove_data::WristPose {
            position: [0.0, x as f32, 0.0],
            orientation: None,
        });
        let out = ctl.update(&s);
        if t > period {
            frames.push((u, out.coordinates.clone()));
        }
    }
    frames
}

/// The largest change of any coordinate from one frame to the next.
fn largest_step(frames: &[(f64, Vec<f64>)]) -> f64 {
    frames
        .windows(2)
        .flat_map(|w| w[0].1.iter().zip(&w[1].1).map(|(a, b)| (b - a).abs()))
        .fold(0.0, f64::max)
}

/// The largest difference of any coordinate between two runs, over the frames whose swing `at` accepts.
fn largest_apart(a: &[(f64, Vec<f64>)], b: &[(f64, Vec<f64>)], at: impl Fn(f64) -> bool) -> f64 {
    a.iter()
        .zip(b)
        .filter(|((u, _), _)| at(*u))
        .flat_map(|((_, a), (_, b))| a.iter().zip(b).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

/// RobotExpressive's jump, every coordinate mapped per bend, with a wrist that swings short of its calibrated
/// range: where it turns within the soft turn the carry keeps the limb on from the turn and fades out by the
/// far end; where it turns in mid-range (a forced turn) the limb goes on from where it was, where the paper's
/// mapping jumps to the other half's curve; a full swing has nothing to carry.
#[test]
fn a_turn_short_of_the_end_carries_the_limb_on_from_where_it_was() {
    let Some(path) = mocap("RobotExpressive.glb") else {
        return;
    };
    let hop = load_gltf_clip(path, &ClipSelector::parse("Jump"), 60.0).unwrap();
    let cal = hop_calibrated_per_bend(&hop);
    let run = |swing| (swinging(&cal, true, swing), swinging(&cal, false, swing));
    // A full swing: the mappings meet at the ends, nothing to carry.
    let (full_on, full_off) = run((0.0, 1.0));
    let apart = largest_apart(&full_on, &full_off, |_| true);
    assert!(apart < 0.01, "a full swing carries {apart} rad");
    let own_step = largest_step(&full_off);

    // Turning 10% short of the pit, within the soft turn: the carry changes the limb after the pit and is gone
    // by the tip.
    let (on, off) = run((0.1, 1.0));
    let after_pit = largest_apart(&on, &off, |u| u < 0.3);
    let at_tip = largest_apart(&on, &off, |u| u > 0.999);
    assert!(
        after_pit > 0.05 && at_tip < 0.1 * after_pit,
        "carried {after_pit} rad after the pit, {at_tip} at the tip"
    );
    assert!(largest_step(&on) < 1.2 * own_step);

    // A quarter of the range short: a forced turn, late in mid-range. The paper's mapping jumps there.
    let (on, off) = run((0.25, 1.0));
    let (step_on, step_off) = (largest_step(&on), largest_step(&off));
    assert!(
        step_on < 1.2 * own_step && step_off > 2.0 * own_step,
        "largest step {step_on} rad carried, {step_off} not, {own_step} on a full swing"
    );
}
