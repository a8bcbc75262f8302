//! Feet that stay planted, through the whole pipeline: the walk's two feet and their contacts are found from
//! the clip, and with planting on a foot in full contact stays on its spot of the ground while the body
//! walks on (the controller's speed integrated), in the same frame.
use super::*;
use puppetry_core::glam::DVec3;

#[test]
fn the_walks_feet_are_found_and_a_planted_foot_stays_on_its_spot() {
    let Some(clip) = cmu_walk_loop() else { return };
    let rec = mimic(&clip, for_seconds(16.0));
    let cal = calibrate(&clip, &rec, &Default::default()).unwrap();
    assert_eq!(cal.feet.len(), 2, "two feet");
    let forward = DVec3::from(cal.heading.forward);
    for f in &cal.feet {
        let names = [f.hip, f.knee, f.ankle].map(|j| cal.skeleton.joints[j].name.as_str());
        assert!(
            names == ["LeftUpLeg", "LeftLeg", "LeftFoot"]
                || names == ["RightUpLeg", "RightLeg", "RightFoot"],
            "{names:?}"
        );
        // A walk's stance is about 60% of its cycle; the ground moves back under the body.
        let stance = f.contact.iter().filter(|w| **w > 0.0).count() as f64 / f.contact.len() as f64;
        assert!((0.4..0.75).contains(&stance), "stance {stance}");
        assert!(DVec3::from(f.ground).dot(forward) < -0.9, "{:?}", f.ground);
    }
    assert!(!cal.settings.plant_feet, "off unless asked for");
    let play = mimic(
        &clip,
        MimicSettings {
            seconds: 10.0,
            seed: 8,
            ..Default::default()
        },
    );
    let mut ctl = Controller::new(cal.clone());
    ctl.set_foot_planting(true);
    let mut free = Controller::new(cal.clone());
    let size = puppetry_core::analysis::analyse_clip(&clip, &Default::default())
        .unwrap()
        .body
        .size;
    let (mut travelled, mut last) = (0.0, None::<f64>);
    // Each foot's end on the ground (the travel taken back out), frame to frame, while its weight is 1.
    let mut before: Vec<Option<(DVec3, DVec3)>> = vec![None; 2];
    let (mut still, mut still_free, mut frames) = (0usize, 0usize, 0usize);
    for s in &play.samples {
        let out = ctl.update(s).clone();
        let free_out = free.update(s).clone();
        let dt = last.map_or(0.0, |t| s.time - t);
        last = Some(s.time);
        travelled += out.speed * dt;
        assert_eq!(
            out.speed, free_out.speed,
            "planting does not change the travel"
        );
        let fk = |o: &puppetry_core::ControlOutput| {
            puppetry_core::skeleton::forward_kinematics(&cal.skeleton, &o.pose).0
        };
        let (pos, free_pos) = (fk(&out), fk(&free_out));
        for (k, f) in cal.feet.iter().enumerate() {
            let ground = DVec3::from(f.ground) * travelled;
            let on = |p: DVec3| DVec3::new(p.x - ground.x, 0.0, p.z - ground.z);
            let now = (on(pos[f.toe]), on(free_pos[f.toe]));
            if ctl.foot_contacts()[k] >= 1.0 && s.time > 3.0 {
                if let Some((a, b)) = before[k] {
                    frames += 1;
                    still += usize::from((now.0 - a).length() < 1e-6 * size);
                    still_free += usize::from((now.1 - b).length() < 1e-6 * size);
                }
                before[k] = Some(now);
            } else {
                before[k] = None;
            }
        }
    }
    assert!(frames > 200, "{frames} frames in full contact");
    // Held exactly where the leg can reach (most of the stance; a walk's leg straightens towards its
    // push-off, where the foot is dragged as little as the leg needs), where the mapping alone never holds it.
    assert!(
        still * 10 >= frames * 6,
        "{still} of {frames} frames held (unplanted: {still_free})"
    );
    assert!(
        still_free * 20 <= frames,
        "unplanted held in {still_free} of {frames}"
    );
}
