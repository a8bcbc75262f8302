//! Any bytes as a serial glove's stream, in the pieces a port may hand them out: each line an error or a sample
//! within the project's ranges, and a sample the recording format keeps and reads back.
#![no_main]
use glove_device::opengloves::{AnalogRange, Assembled, Decoder, LineAssembler};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (split, bytes) = data.split_first().map_or((1, data), |(s, rest)| (*s, rest));
    let range = if split % 2 == 0 {
        AnalogRange::Detect
    } else {
        AnalogRange::Fixed(1023)
    };
    let mut decoder = Decoder::new(range);
    let mut assembler = LineAssembler::new();
    let mut time = 0.0;
    for piece in bytes.chunks(usize::from(split).max(1)) {
        assembler.push(piece, |line| {
            if let Assembled::Line(line) = line {
                time += 0.003;
                if let Ok(sample) = decoder.decode(line, time) {
                    sample.check().expect("a decoded sample is in range");
                    let written = glove_device::recording::as_written(&sample);
                    assert_eq!(written.joystick.is_some(), sample.joystick.is_some());
                }
            }
        });
    }
});
