//! Fidelity for the realistic player on another take than the one calibrated on (docs/fidelity.md). The
//! bounds are today's figures with a margin: they catch regressions; the targets are in the docs.
use super::*;
use puppetry_core::tools::eval::{PlayerKind, evaluate};
use puppetry_core::{PrepareOptions, Reference, prepare_reference};

/// The CMU walk prepared as a user's take is (its loop of at most `max_loop_cycles` cycles); `None` where
/// the shared data is missing outside CI.
fn cmu_walk(max_loop_cycles: Option<usize>) -> Option<Reference> {
    let p = mocap("02_01.bvh")?;
    let options = PrepareOptions {
        detect_up: true,
        drop_first_frame: None,
        max_loop_cycles,
    };
    Some(
        prepare_reference(
            load_bvh(p, Default::default()).unwrap(),
            options,
            &Default::default(),
        )
        .unwrap(),
    )
}

#[test]
fn the_realistic_player_drives_the_cmu_take_on_another_take() {
    let Some(r) = cmu_walk(None) else { return };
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
    // The loop holds two strides that differ: that much of the leg RMS is the clip's own.
    let floor = f.cycle_floor.expect("a clip period");
    assert!(floor > 1.0 && floor < f.leg_rms, "{}", f.summary(false));
}

#[test]
fn a_loop_of_one_stride_has_no_floor_of_its_own() {
    // The same take cut to a loop of one cycle: the mean cycle is the cycle, and the floor is only the
    // tables' interpolation and the capture's frame-to-frame jitter they are smoothed of (0.47 deg; 0.18 before
    // the smoothing). A curve that turned wrong, as a rotation vector flipping at half a turn did, would show
    // here by degrees.
    let Some(r) = cmu_walk(Some(1)) else { return };
    let f = evaluate(&r, PlayerKind::Ideal, &Default::default(), true).unwrap();
    let floor = f.cycle_floor.expect("a clip period");
    assert!(floor < 0.6, "{}", f.summary(false));
}
