//! What each trait of the realistic player costs: leg RMS on another take for a player with none of them, then
//! each added alone, then all (the default player). `cargo run --release -p puppetry_core --example
//! fidelity_ablation -- CLIP.bvh` (default: the CMU walk take).
#![allow(missing_docs)]
use puppetry_core::tools::eval::{PlayerKind, evaluate_player};
use puppetry_core::tools::player::PlayerSettings;
use puppetry_core::{PrepareOptions, load_bvh, prepare_reference};

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .or_else(|| puppetry_testdata::mocap("02_01.bvh"));
    let Some(path) = path else { return };
    let options = PrepareOptions {
        detect_up: true,
        drop_first_frame: None,
        max_loop_cycles: None,
    };
    let r = prepare_reference(
        load_bvh(&path, Default::default()).unwrap(),
        options,
        &Default::default(),
    )
    .unwrap();
    let ideal = PlayerSettings {
        lag: 0.14,
        wobble: 0.0,
        noise_steps: 0.0,
        exponents: [1.0, 1.0],
        ranges: [(9.0, 52.0), (9.0, 52.0)],
        swing_wobble: 0.0,
        ..Default::default()
    };
    let real = PlayerSettings::default();
    let variants: Vec<(&str, PlayerSettings)> = vec![
        (
            "none (linear, equal ranges, no noise, steady)",
            ideal.clone(),
        ),
        (
            "noise of one step",
            PlayerSettings {
                noise_steps: real.noise_steps,
                ..ideal.clone()
            },
        ),
        (
            "tempo wobble 4%",
            PlayerSettings {
                wobble: real.wobble,
                ..ideal.clone()
            },
        ),
        (
            "swing varies 10%",
            PlayerSettings {
                swing_wobble: real.swing_wobble,
                ..ideal.clone()
            },
        ),
        (
            "nonlinear sensor",
            PlayerSettings {
                exponents: real.exponents,
                ..ideal.clone()
            },
        ),
        (
            "unequal ranges",
            PlayerSettings {
                ranges: real.ranges,
                ..ideal.clone()
            },
        ),
        ("all (the realistic player)", real.clone()),
        (
            "all, and step timing off by 3% (not keeping time)",
            PlayerSettings {
                step_jitter: 0.03,
                ..real.clone()
            },
        ),
        (
            "all, and step timing off by 6%",
            PlayerSettings {
                step_jitter: 0.06,
                ..real.clone()
            },
        ),
        (
            "all, calibrated keeping time, playing 6% off",
            PlayerSettings {
                step_jitter_in_play: Some(0.06),
                ..real
            },
        ),
    ];
    if std::env::var_os("ABLATION_HYSTERESIS").is_some() {
        for h in [0.01, 0.03, 0.06, 0.1] {
            let mut o = puppetry_core::CalibrationOptions::default();
            o.control.hysteresis = h;
            let f = evaluate_player(&r, PlayerKind::Realistic, &o, false, &variants[0].1).unwrap();
            println!("ideal player, hysteresis {h}: {:.2} deg", f.leg_rms);
        }
        return;
    }
    for filter in [true, false] {
        for (label, p) in &variants {
            let f =
                evaluate_player(&r, PlayerKind::Realistic, &Default::default(), filter, p).unwrap();
            println!(
                "{:<48} {:>5.2} deg{}",
                label,
                f.leg_rms,
                if filter { "" } else { " (raw samples)" }
            );
        }
    }
}
