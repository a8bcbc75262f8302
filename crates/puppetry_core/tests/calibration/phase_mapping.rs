//! The phase mapping through the whole pipeline: chosen per coordinate by the error on cycles the fit never
//! saw and recorded in the file, files written before it load and drive per bend as they always did, and a
//! bigger swing of the fingers still makes a bigger step; coordinates off the fingers' period follow the clip's
//! mean cycle where that was measured closer than rest.
use super::*;
use puppetry_core::Calibration;
use puppetry_core::calibration::Mapping;

/// The calibration as a build before the phase mapping wrote it: compact RON without the fields it added
/// (each coordinate's `mapping`, `cycle` and `held_out`, each driver's `cycle`).
fn as_before_the_phase_mapping(cal: &Calibration) -> String {
    let mut text = ron::to_string(cal).unwrap();
    for field in ["mapping:", "held_out:", "cycle:"] {
        while let Some(at) = text.find(field) {
            // The field's value ends at the comma that closes it at its own depth.
            let mut depth = 0i32;
            let mut end = at + field.len();
            for (i, ch) in text[end..].char_indices() {
                match ch {
                    '(' | '[' => depth += 1,
                    ')' | ']' if depth > 0 => depth -= 1,
                    ',' | ')' | ']' if depth == 0 => {
                        end += i;
                        break;
                    }
                    _ => {}
                }
            }
            let end = if text[end..].starts_with(',') {
                end + 1
            } else {
                end
            };
            text.replace_range(at..end, "");
        }
    }
    text
}

#[test]
fn the_choice_is_recorded_and_files_from_before_it_drive_per_bend_as_they_did() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(16.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let phase = cal
        .coordinates
        .iter()
        .filter(|d| d.mapping == Mapping::Phase)
        .count();
    let driven = cal
        .coordinates
        .iter()
        .filter(|d| d.category != Category::Exceptional)
        .count();
    // The synthesizer's mimicry follows the clip so closely that most coordinates do better by phase.
    assert!(2 * phase > driven, "{phase} of {driven} by phase");
    // Each choice is the lower of the two errors measured on cycles the fit never saw.
    for d in &cal.coordinates {
        if let Some((per_bend, by_phase)) = d.held_out {
            assert!(per_bend.is_finite() && by_phase.is_finite());
            if d.mapping == Mapping::Phase {
                assert!(by_phase < per_bend, "{:?}", d.kind);
            } else {
                assert!(by_phase >= per_bend || d.cycle.is_empty(), "{:?}", d.kind);
            }
        }
    }
    assert!(cal.report().contains("follow the clip by phase"));
    // The quality on cycles each fit never saw, as chosen: no worse than either mapping alone, and a clean take
    // gets no warning about it.
    let rms = |pick: &dyn Fn((f64, f64)) -> f64| {
        let v: Vec<f64> = cal
            .coordinates
            .iter()
            .filter(|d| matches!(d.kind, Coordinate::Rotation { .. }))
            .filter(|d| d.category != Category::Exceptional)
            .filter_map(|d| d.held_out.map(pick))
            .collect();
        (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
    };
    let chosen = cal.held_out_degrees().unwrap();
    assert!(chosen <= rms(&|h| h.0) + 1e-12 && chosen <= rms(&|h| h.1) + 1e-12);
    assert!(
        !cal.warnings.iter().any(|w| w.contains("never saw")),
        "{:?}",
        cal.warnings
    );
    // Its plot draws what the phase mapping gives a steady finger, and says which mapping is used and why.
    let phased = cal
        .coordinates
        .iter()
        .find(|d| d.mapping == Mapping::Phase)
        .unwrap();
    let svg = puppetry_core::tools::plot::mapping_svg(&cal, phased).unwrap();
    assert!(svg.contains(", by phase</text>") && svg.contains("held out: per bend"));
    assert!(
        svg.contains("#2ca02c") && svg.contains("#9467bd"),
        "both halves drawn"
    );
    // Saved and read back: the same choice.
    let back = Calibration::from_ron(&cal.to_ron().unwrap(), "walk.ron").unwrap();
    assert_eq!(back, cal);

    // The file as a build before the phase mapping wrote it.
    let old_text = as_before_the_phase_mapping(&cal);
    assert!(!old_text.contains("mapping:") && !old_text.contains("held_out:"));
    let old = Calibration::from_ron(&old_text, "old.ron").unwrap();
    assert!(
        old.coordinates
            .iter()
            .all(|d| d.mapping == Mapping::PerBend && d.cycle.is_empty() && d.held_out.is_none())
    );
    assert!(old.drivers.iter().all(|d| d.cycle.is_none()));
    assert!(old.mapping_choice().is_none());
    // It drives exactly as the new calibration with every coordinate per bend: the paper's mapping is kept.
    let mut per_bend = cal.clone();
    for d in &mut per_bend.coordinates {
        d.mapping = Mapping::PerBend;
    }
    let (mut a, mut b, mut c) = (
        Controller::new(old),
        Controller::new(per_bend),
        Controller::new(cal),
    );
    let mut differs = 0;
    for s in &rec.samples {
        let (x, y, z) = (
            a.update(s).coordinates.clone(),
            b.update(s).coordinates.clone(),
            c.update(s).coordinates.clone(),
        );
        assert_eq!(x, y, "at {}", s.time);
        if x != z {
            differs += 1;
        }
    }
    assert!(
        differs > rec.samples.len() / 2,
        "the phase mapping moves the pose"
    );
}

#[test]
fn a_bigger_swing_makes_a_bigger_step_by_phase_too() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(16.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    // The swing the clock saw while the player mimicked the clip at its one size, and how far it strayed: a
    // steady synthesized player strays little, so a tenth more is more than its own variation.
    for d in cal.drivers.iter().filter_map(|d| d.cycle.as_ref()) {
        assert!(d.swing > 0.0, "{d:?}");
        assert!((0.0..0.06).contains(&d.swing_spread), "{}", d.swing_spread);
    }
    // The report says what was measured; a file from before the measure says nothing of it.
    assert!(
        cal.report().contains("your swing strayed by"),
        "{}",
        cal.report()
    );
    let mut old = cal.clone();
    for c in old.drivers.iter_mut().filter_map(|d| d.cycle.as_mut()) {
        (c.swing, c.swing_spread, c.timing_spread) = (0.0, 0.0, 0.0);
    }
    assert!(!old.report().contains("your swing strayed"));
    let play = mimic(
        &clip,
        MimicSettings {
            seconds: 12.0,
            seed: 21,
            ..Default::default()
        },
    );
    // The same playing with every bend's swing about its driver's middle grown by a tenth.
    let mid = |f: usize| {
        let d = cal
            .drivers
            .iter()
            .find(|d| d.signal == DriverSignal::Finger(Finger::ALL[f]));
        d.map(|d| 0.5 * (d.lo + d.hi))
    };
    let bigger: Vec<GloveSample> = play
        .samples
        .iter()
        .map(|s| {
            let mut s = *s;
            for f in 0..5 {
                if let Some(m) = mid(f) {
                    let v = f64::from(s.bends[f]);
                    s.bends[f] = (m + 1.1 * (v - m)).clamp(0.0, 1.0) as f32;
                }
            }
            s
        })
        .collect();
    let ranges = |samples: &[GloveSample]| -> Vec<f64> {
        let mut ctl = Controller::new(cal.clone());
        let mut lo = vec![f64::MAX; cal.coordinates.len()];
        let mut hi = vec![f64::MIN; cal.coordinates.len()];
        for s in samples {
            let out = ctl.update(s);
            if s.time < 4.0 {
                continue;
            }
            for (k, v) in out.coordinates.iter().enumerate() {
                lo[k] = lo[k].min(*v);
                hi[k] = hi[k].max(*v);
            }
        }
        lo.iter().zip(&hi).map(|(a, b)| b - a).collect()
    };
    let (normal, wide) = (ranges(&play.samples), ranges(&bigger));
    let phase: Vec<usize> = (0..cal.coordinates.len())
        .filter(|&k| {
            cal.coordinates[k].mapping == Mapping::Phase
                && matches!(cal.coordinates[k].kind, Coordinate::Rotation { .. })
                && normal[k] > 2f64.to_radians()
        })
        .collect();
    assert!(!phase.is_empty());
    let grown = phase
        .iter()
        .filter(|&&k| wide[k] > 1.04 * normal[k])
        .count();
    assert!(
        grown * 10 >= phase.len() * 8,
        "{grown} of {} coordinates by phase swing wider",
        phase.len()
    );
}

#[test]
fn a_recording_too_short_to_choose_keeps_the_papers_mapping_and_says_so() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(4.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    assert!(
        cal.coordinates
            .iter()
            .all(|d| d.mapping == Mapping::PerBend && d.held_out.is_none())
    );
    assert!(cal.held_out_degrees().is_none());
    let report = cal.report();
    assert!(
        report.contains("too short to choose the phase mapping"),
        "{report}"
    );
}

#[test]
fn an_exceptional_coordinate_follows_its_mean_cycle_only_where_that_beats_rest() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(16.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    let exceptional: Vec<usize> = (0..cal.coordinates.len())
        .filter(|&k| cal.coordinates[k].category == Category::Exceptional)
        .filter(|&k| cal.coordinates[k].held_out.is_some())
        .collect();
    // The loop of two strides has coordinates whose period is the loop's (its strides differ): each judged
    // against rest on cycles the fit never saw, and followed only where closer.
    assert!(!exceptional.is_empty());
    let mut following = Vec::new();
    for &k in &exceptional {
        let d = &cal.coordinates[k];
        let (at_rest, by_phase) = d.held_out.unwrap();
        assert!(at_rest.is_finite() && by_phase.is_finite());
        assert_eq!(d.follows_mean_cycle(), by_phase < at_rest, "{:?}", d.kind);
        assert!(d.is_driven() == d.follows_mean_cycle());
        if d.follows_mean_cycle() {
            following.push(k);
        }
    }
    assert!(!following.is_empty(), "the CMU walk's two-stride hip twist");
    assert!(
        cal.report()
            .contains("follow the clip's mean cycle by phase")
    );
    // Driven, a followed one moves with the walk; held (the paper, or the choice), one stays at rest exactly.
    let mut paper = cal.clone();
    for d in &mut paper.coordinates {
        d.mapping = Mapping::PerBend;
    }
    let (mut ours, mut theirs) = (Controller::new(cal.clone()), Controller::new(paper));
    let k = following[0];
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for s in &rec.samples {
        let y = ours.update(s).coordinates[k];
        (lo, hi) = (lo.min(y), hi.max(y));
        let out = theirs.update(s);
        for &j in &exceptional {
            assert_eq!(out.coordinates[j], cal.coordinates[j].rest, "at {}", s.time);
        }
    }
    assert!(
        hi - lo > 0.5f64.to_radians(),
        "{:?} moved {}",
        cal.coordinates[k].kind,
        hi - lo
    );
}
