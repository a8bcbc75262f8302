//! Numbers from a command line, checked where they are parsed: every numeric option of the project's tools
//! (`glove`, `puppetry`, `glove-games`) goes through [`within`] (or [`whole_within`]), so that no option value
//! can make a command run forever, write `inf` or `NaN`, or allocate without bound.
//!
//! Each returns a parser that clap takes as a `value_parser`:
//!
//! ```
//! # use glove_data::options::within;
//! let seconds = within(0.001, 1e6, "s");
//! assert_eq!(seconds("2.5"), Ok(2.5));
//! assert!(seconds("NaN").unwrap_err().contains("between 0.001 and 1000000 s"));
//! assert!(seconds("inf").is_err() && seconds("0").is_err() && seconds("1e308").is_err());
//! ```

/// The longest run any command takes on a `--seconds` option: 1 000 000 s (about 11.6 days).
pub const MAX_SECONDS: f64 = 1e6;

/// A parser of a finite number in `min..=max` (`unit` names what it counts in the message, e.g. `"s"`,
/// `"Hz"`, `"degrees"`, or `""`).
pub fn within(
    min: f64,
    max: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |text| number_within(text, min, max, unit)
}

/// [`within`] for an `f32` option.
pub fn within_f32(
    min: f64,
    max: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f32, String> + Clone + Send + Sync + 'static {
    move |text| number_within(text, min, max, unit).map(|v| v as f32)
}

/// A parser of a whole number in `min..=max`.
pub fn whole_within(
    min: u64,
    max: u64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync + 'static {
    move |text| {
        let range = || format!("give a whole number from {min} to {max}{}", spaced(unit));
        let v: u64 = text
            .trim()
            .parse()
            .map_err(|_| format!("{text:?} is not a whole number; {}", range()))?;
        if (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(format!("{v} is out of range; {}", range()))
        }
    }
}

/// A parser of a switch given as `on` or `off` (any case), for an option whose default is chosen unless given.
///
/// # Errors
/// Anything else, with a message that says what to give.
pub fn on_off(text: &str) -> Result<bool, String> {
    match text.trim().to_ascii_lowercase().as_str() {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!(
            "{text:?} is neither on nor off; give `on` or `off`"
        )),
    }
}

/// Parse `text` as a finite number in `min..=max`; the message says the range and the unit.
///
/// # Errors
/// Text that is not a number, a non-finite number, or one out of the range.
pub fn number_within(text: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    let range = || {
        format!(
            "give a number between {} and {}{}",
            show(min),
            show(max),
            spaced(unit)
        )
    };
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number; {}", range()))?;
    if !v.is_finite() {
        return Err(format!("{text} is not a finite number; {}", range()));
    }
    if !(min..=max).contains(&v) {
        return Err(format!("{text} is out of range; {}", range()));
    }
    Ok(v)
}

/// A unit after a number: ` s`, or nothing for a unitless number.
pub(crate) fn spaced(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// A bound or value as a person reads it: `1000000`, `0.001`, `1e-9`, `1e39`.
pub fn show(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e12) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_hostile_number_is_refused_with_its_range() {
        let p = within(0.0, 5.0, "");
        for bad in [
            "NaN", "nan", "inf", "-inf", "1e309", "1e39", "-1", "5.0001", "", " ", "x", "0x10",
            "1,5",
        ] {
            let e = p(bad).unwrap_err();
            assert!(e.contains("between 0 and 5"), "{bad}: {e}");
        }
        assert_eq!(p(" 2.5 "), Ok(2.5));
        assert_eq!(p("5"), Ok(5.0));
        let hz = within(2.0, 1000.0, "Hz");
        assert!(hz("1").unwrap_err().contains("between 2 and 1000 Hz"));
        let f = within_f32(0.0, 1e3, "m");
        assert_eq!(f("1.5"), Ok(1.5f32));
        assert!(f("3e38").is_err());
    }

    /// 10 000 option values built from hostile pieces: each parser refuses or returns a finite value in range.
    #[test]
    fn fuzzed_option_values_are_refused_or_in_range() {
        let pieces = [
            "0",
            "1",
            "9",
            ".",
            "-",
            "+",
            "e",
            "E",
            "308",
            "309",
            "39",
            "NaN",
            "inf",
            "infinity",
            "x",
            " ",
            "_",
            "0x",
            "1e-400",
            "\u{0}",
            "٣",
            "18446744073709551616",
        ];
        let mut rng = crate::random::SplitMix64::new(11);
        let parsers = [
            within(0.001, MAX_SECONDS, "s"),
            within(0.0, 1.0, ""),
            within(-3600.0, 3600.0, "degrees"),
        ];
        let frames = whole_within(1, 100_000, "frames");
        let (mut ok, mut refused) = (0, 0);
        for _ in 0..10_000 {
            let n = 1 + (rng.next_u64() % 5) as usize;
            let text: String = (0..n)
                .map(|_| pieces[(rng.next_u64() % pieces.len() as u64) as usize])
                .collect();
            for (p, (lo, hi)) in
                parsers
                    .iter()
                    .zip([(0.001, MAX_SECONDS), (0.0, 1.0), (-3600.0, 3600.0)])
            {
                match p(&text) {
                    Ok(v) => {
                        assert!(v.is_finite() && (lo..=hi).contains(&v), "{text:?} gave {v}");
                        ok += 1;
                    }
                    Err(e) => {
                        assert!(e.contains("give a number between"), "{text:?}: {e}");
                        refused += 1;
                    }
                }
            }
            if let Ok(v) = frames(&text) {
                assert!((1..=100_000).contains(&v), "{text:?} gave {v}");
            }
        }
        assert!(
            ok > 1000 && refused > 1000,
            "{ok} accepted, {refused} refused"
        );
    }

    #[test]
    fn whole_numbers_have_their_range_too() {
        let frames = whole_within(1, 100_000, "frames");
        assert_eq!(frames("240"), Ok(240));
        for bad in ["0", "100001", "18446744073709551616", "-1", "1.5", "NaN"] {
            let e = frames(bad).unwrap_err();
            assert!(e.contains("from 1 to 100000 frames"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_switch_is_on_or_off_and_nothing_else() {
        assert_eq!(on_off("on"), Ok(true));
        assert_eq!(on_off(" OFF "), Ok(false));
        for bad in ["", "yes", "1", "true", "onn", "o\u{0}n"] {
            let e = on_off(bad).unwrap_err();
            assert!(e.contains("give `on` or `off`"), "{bad:?}: {e}");
        }
    }
}
