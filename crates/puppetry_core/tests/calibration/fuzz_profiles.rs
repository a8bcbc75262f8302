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
            strip(calibrate(&walk, &mimic(&walk, for_seconds(8.0)), &Default::default()).unwrap()),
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
