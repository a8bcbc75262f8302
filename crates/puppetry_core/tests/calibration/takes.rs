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
