//! Corrupt and hostile calibration files through the whole pipeline: load, drive the controller, report and
//! plot. No case may panic, run away, or put a non-finite number into a pose.
use super::*;
use glove_data::SplitMix64;
use puppetry_core::Calibration;

#[test]
fn corrupt_calibration_files_never_panic_or_poison_a_pose() {
    let walk = puppetry_core::tools::author::biped_walk(30.0);
    let mut cal = calibrate(&walk, &mimic(&walk, for_seconds(8.0)), &Default::default()).unwrap();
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
    // Half the cases drive every coordinate per bend with the turns carried (the offsets kept between frames).
    let carried = text
        .replace("carry_turns:false", "carry_turns:true")
        .replace("carry_turns: false", "carry_turns: true")
        .replace("mapping:Phase", "mapping:PerBend")
        .replace("mapping: Phase", "mapping: PerBend");
    assert!(
        carried != text
            && Calibration::from_ron(&carried, "carried.ron")
                .unwrap()
                .settings
                .carry_turns
    );
    let carried_nums = puppetry_testdata::number_spans(&carried);
    for case in 0..cases {
        let mut t = if case % 8 < 4 {
            text.clone()
        } else {
            carried.clone()
        };
        let nums = if case % 8 < 4 { &nums } else { &carried_nums };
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
