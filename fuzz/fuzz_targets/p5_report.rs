//! Any bytes as a P5 input report: an error or a report whose bends are 6-bit values.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(r) = glove_device::p5::decode_input_report(data) {
        assert!(r.bends.iter().all(|b| *b <= 63));
        assert!(r.conflicting_slots as usize <= glove_device::p5::LED_SLOTS);
    }
});
