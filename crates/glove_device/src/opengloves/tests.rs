use super::*;
use proptest::prelude::*;

fn decode(decoder: &mut Decoder, line: &str) -> Result<GloveSample, LineError> {
    decoder.decode(line.as_bytes(), 1.0)
}

#[test]
fn an_avr_alpha_line_decodes_to_bends_joystick_and_buttons() {
    let mut d = Decoder::new(AnalogRange::Detect);
    // As LucidGloves' AlphaEncoding writes it: curls, joystick, trigger, then the flags that are true.
    let s = decode(&mut d, "A0B1023C512D256E768F1023G0P0HJ\r").unwrap();
    assert_eq!(d.full_scale(), 1023);
    assert_eq!(d.encoding(), Some(Encoding::Alpha));
    assert_eq!(s.bends[0], 0.0);
    assert_eq!(s.bends[1], 1.0);
    assert!((s.bends[2] - 512.0 / 1023.0).abs() < 1e-6);
    assert_eq!(s.raw_bends[1], 63);
    assert_eq!(s.joystick, Some([1.0, -1.0]));
    assert_eq!(s.buttons.0, buttons::JOYSTICK_CLICK | buttons::A);
    assert!(s.wrist.is_none(), "the glove does not track the wrist");
    s.check().unwrap();
}

#[test]
fn an_esp32_board_is_detected_from_what_arrives() {
    let mut d = Decoder::new(AnalogRange::Detect);
    // Fingers open, joystick centred at half of 4095: the centre alone says ESP32.
    let s = decode(&mut d, "A10B20C30D40E50F2047G2048P0").unwrap();
    assert_eq!(d.full_scale(), 4095);
    let [x, y] = s.joystick.unwrap();
    assert!(x.abs() < 1e-3 && y.abs() < 1e-3, "{x} {y}");
    let s = decode(&mut d, "A4095B0C0D0E0").unwrap();
    assert_eq!(s.bends[0], 1.0);
    // It stays ESP32 once seen, also for small values.
    decode(&mut d, "A1B1C1D1E1").unwrap();
    assert_eq!(d.full_scale(), 4095);
    // A fixed range refuses a value over it rather than guessing.
    let mut fixed = Decoder::new(AnalogRange::Fixed(AnalogRange::AVR));
    let e = decode(&mut fixed, "A2000B0C0D0E0").unwrap_err();
    assert!(e.to_string().contains("over 1023"), "{e}");
    // Past 4095 (a 16-bit board), the next full scale of whole bits.
    let s = decode(&mut d, "A5000B0C0D0E0").unwrap();
    assert_eq!(d.full_scale(), 8191);
    assert!((s.bends[0] - 5000.0 / 8191.0).abs() < 1e-6);
}

#[test]
fn the_legacy_encoding_is_detected_and_decoded() {
    let mut d = Decoder::new(AnalogRange::Detect);
    let s = decode(&mut d, "0&1023&512&0&0&512&512&1&0&1&0&0&1\n").unwrap();
    assert_eq!(d.encoding(), Some(Encoding::Legacy));
    assert_eq!(s.bends[1], 1.0);
    assert_eq!(
        s.buttons.0,
        buttons::JOYSTICK_CLICK | buttons::A | buttons::PINCH
    );
    let e = decode(&mut d, "1&2&3").unwrap_err();
    assert_eq!(e, LineError::LegacyFields(3));
    let e = decode(&mut d, "0&1&2&3&4&5&6&x&0&0&0&0&0").unwrap_err();
    assert!(matches!(e, LineError::Unexpected('x', _)), "{e}");
    let e = decode(&mut d, "0&1&2&3&4&5&6&&0&0&0&0&0").unwrap_err();
    assert!(matches!(e, LineError::Unexpected(..)), "{e}");
}

#[test]
fn missing_keys_keep_the_last_value_and_unknown_keys_are_skipped() {
    let mut d = Decoder::new(AnalogRange::Detect);
    assert_eq!(decode(&mut d, "F512G512"), Err(LineError::NoCurls));
    assert_eq!(decode(&mut d, ""), Err(LineError::NoCurls));
    decode(&mut d, "A100B200C300D400E500").unwrap();
    let s = decode(&mut d, "B1000(AB)300(EAD)12Q7(ZA)").unwrap();
    assert_eq!(
        decode(&mut d, "Q1R2(AB)3"),
        Err(LineError::NoCurls),
        "only unknown keys: no sample"
    );
    assert!((s.bends[0] - 100.0 / 1023.0).abs() < 1e-6, "thumb kept");
    assert!((s.bends[1] - 1000.0 / 1023.0).abs() < 1e-6);
    assert_eq!(s.joystick, None, "no joystick yet");
    assert_eq!(parse_line(b"A1(AB)3Q7").unwrap().unknown_keys, 2);
    // A reconnect forgets the last values.
    d.reset();
    assert_eq!(decode(&mut d, "F512G512"), Err(LineError::NoCurls));
}

#[test]
fn bad_lines_are_refused_with_what_is_wrong() {
    let mut d = Decoder::new(AnalogRange::Detect);
    decode(&mut d, "A1B1C1D1E1").unwrap();
    let before = d.clone();
    for (line, want) in [
        ("A1B2A3", "key A appears twice"),
        ("A1HH", "key H appears twice"),
        ("A1H5", "flag H takes no value"),
        ("AB1", "key A has no value"),
        ("A99999999999999999999", "over 65535"),
        ("A1 b2", "unexpected 'b'"),
        ("A1-2", "unexpected '-'"),
        ("A1(ab)2", "unexpected '('"),
        ("A1(ABCDEFGH)2", "unexpected '('"),
        ("A1(AB", "unexpected '('"),
        ("A1\u{7f}", "0x7f"),
    ] {
        let e = decode(&mut d, line).unwrap_err().to_string();
        assert!(e.contains(want), "{line:?}: {e}");
    }
    assert_eq!(
        d.decode(&[b'A', b'1', 0xff], 0.0),
        Err(LineError::NotText(0xff))
    );
    assert_eq!(
        d.decode(&[b'A'; MAX_LINE_BYTES + 1], 0.0),
        Err(LineError::TooLong)
    );
    assert_eq!(d.full_scale(), before.full_scale(), "state unchanged");
}

#[test]
fn lines_assemble_from_any_pieces_and_an_overlong_one_is_skipped() {
    let mut a = LineAssembler::new();
    let mut got: Vec<Result<String, ()>> = Vec::new();
    let feed = |a: &mut LineAssembler, got: &mut Vec<_>, bytes: &[u8]| {
        a.push(bytes, |e| {
            got.push(match e {
                Assembled::Line(l) => Ok(String::from_utf8_lossy(l).into_owned()),
                Assembled::TooLong => Err(()),
            });
        });
    };
    feed(&mut a, &mut got, b"A1B2");
    feed(&mut a, &mut got, b"C3\nA4");
    feed(&mut a, &mut got, b"\n\nA5\nA6");
    // A megabyte without a newline: one report, no growth, and the next line is whole again.
    for _ in 0..1024 {
        feed(&mut a, &mut got, &[b'7'; 1024]);
    }
    assert!(a.buf.capacity() <= 2 * MAX_LINE_BYTES);
    feed(&mut a, &mut got, b"\nA8\n");
    assert_eq!(
        got,
        [
            Ok("A1B2C3".into()),
            Ok("A4".into()),
            Ok(String::new()),
            Ok("A5".into()),
            Err(()),
            Ok("A8".into()),
        ]
    );
    got.clear();
    feed(&mut a, &mut got, b"A9B");
    a.clear();
    feed(&mut a, &mut got, b"C1\n");
    assert_eq!(got, [Ok("C1".into())], "a half line is dropped on clear");
}

#[test]
fn force_feedback_lines_round_trip() {
    let line = encode_force_feedback([0.0, 0.5, 1.0, 2.0, f32::NAN]);
    assert_eq!(line, "A0B500C1000D1000E0\n");
    assert_eq!(
        parse_force_feedback(line.as_bytes()).unwrap(),
        [0, 500, 1000, 1000, 0]
    );
    assert!(parse_force_feedback(b"A0B1C2D3").is_err());
    assert!(parse_force_feedback(b"A0B1C2D3E1001").is_err());
}

fn sample_strategy() -> impl Strategy<Value = GloveSample> {
    (
        proptest::array::uniform5(0.0f32..=1.0),
        proptest::array::uniform2(-1.0f32..=1.0),
        any::<u8>(),
    )
        .prop_map(|(bends, joystick, buttons)| {
            let mut s = GloveSample::from_bends(0.5, bends);
            s.joystick = Some(joystick);
            s.buttons = Buttons(buttons);
            s
        })
}

proptest! {
    #[test]
    fn what_the_emulator_encodes_decodes_back(sample in sample_strategy(), esp32 in any::<bool>(),
                                              legacy in any::<bool>()) {
        let full = if esp32 { AnalogRange::ESP32 } else { AnalogRange::AVR };
        let line = if legacy { encode_legacy(&sample, full) } else { encode_alpha(&sample, full) };
        let mut d = Decoder::new(AnalogRange::Fixed(full));
        let back = d.decode(line.trim_end().as_bytes(), 0.5).unwrap();
        let step = 1.0 / f32::from(full);
        for (a, b) in sample.bends.iter().zip(back.bends) {
            prop_assert!((a - b).abs() <= step, "{a} {b}");
        }
        let (j, k) = (sample.joystick.unwrap(), back.joystick.unwrap());
        for (a, b) in j.iter().zip(k) {
            prop_assert!((a - b).abs() <= 2.0 * step, "{a} {b}");
        }
        let kept = if legacy { sample.buttons.0 & !(buttons::MENU | buttons::CALIBRATE) } else { sample.buttons.0 };
        prop_assert_eq!(back.buttons.0, kept);
        prop_assert!(back.check().is_ok());
    }

    #[test]
    fn any_bytes_give_a_valid_sample_or_an_error(lines in proptest::collection::vec(
        proptest::collection::vec(prop_oneof![
            Just(b'A'), Just(b'E'), Just(b'F'), Just(b'H'), Just(b'('), Just(b')'), Just(b'&'),
            Just(b'\n'), Just(b'9'), Just(b'0'), Just(b' '), any::<u8>()], 0..80), 1..20)) {
        let mut assembler = LineAssembler::new();
        let mut decoder = Decoder::new(AnalogRange::Detect);
        for bytes in &lines {
            assembler.push(bytes, |e| {
                if let Assembled::Line(line) = e
                    && let Ok(s) = decoder.decode(line, 2.0)
                {
                    assert!(s.check().is_ok(), "{s:?}");
                }
            });
        }
    }
}
