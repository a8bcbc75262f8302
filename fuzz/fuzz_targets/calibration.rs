//! Any bytes as a calibration file: an error, or a calibration that drives the controller to finite poses.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(cal) = puppetry_core::Calibration::from_ron(&text, "fuzz.ron") else {
        return;
    };
    let _ = cal.report();
    let mut ctl = puppetry_core::Controller::new(cal);
    for i in 0..30 {
        let v = (0.5 + 0.5 * (f64::from(i) * 0.7).sin()) as f32;
        let s = glove_device::GloveSample::from_bends(f64::from(i) / 30.0, [0.5, v, 1.0 - v, 0.5, 0.5]);
        let o = ctl.update(&s);
        assert!(o.dofs.iter().all(|v| v.is_finite()));
    }
});
