//! Values scripted over time (a tempo, a turn), as keyframes: `"0:1.5,10:3"`.

use crate::options::{show, spaced};
use serde::{Deserialize, Serialize};

/// A piecewise-linear value over time: keyframes `(time_s, value)`, held constant before the first and after
/// the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Script {
    /// Keyframes in increasing time.
    pub keys: Vec<(f64, f64)>,
}

/// Why a script could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "bad script {text:?}: {problem}; write keyframes as TIME:VALUE separated by commas, e.g. \"0:1.5,10:3\""
)]
pub struct ScriptParseError {
    /// The text given.
    pub text: String,
    /// What was wrong.
    pub problem: String,
}

impl Script {
    /// A constant value.
    pub fn constant(value: f64) -> Self {
        Script {
            keys: vec![(0.0, value)],
        }
    }

    /// Parse `"0:1.5,10:3"` (time:value pairs in increasing time).
    ///
    /// # Errors
    /// A malformed pair, a non-finite number or times out of order.
    pub fn parse(text: &str) -> Result<Self, ScriptParseError> {
        let err = |problem: String| ScriptParseError {
            text: text.to_owned(),
            problem,
        };
        let mut keys = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (t, v) = part
                .split_once(':')
                .ok_or_else(|| err(format!("{part:?} has no ':'")))?;
            let t: f64 = t
                .trim()
                .parse()
                .map_err(|_| err(format!("{t:?} is not a time")))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| err(format!("{v:?} is not a number")))?;
            if !t.is_finite() || !v.is_finite() {
                return Err(err("numbers must be finite".into()));
            }
            if let Some(&(prev, _)) = keys.last()
                && t <= prev
            {
                return Err(err(format!("time {t} does not come after {prev}")));
            }
            keys.push((t, v));
        }
        if keys.is_empty() {
            return Err(err("no keyframes".into()));
        }
        Ok(Script { keys })
    }

    /// Parse as [`Script::parse`], with every time in `0..=`[`crate::options::MAX_SECONDS`] and every value in
    /// `min..=max` (`unit` names the values in the message): what a command-line option takes.
    ///
    /// # Errors
    /// As [`Script::parse`], and a time or value out of its range.
    pub fn parse_within(
        text: &str,
        min: f64,
        max: f64,
        unit: &str,
    ) -> Result<Self, ScriptParseError> {
        let script = Script::parse(text)?;
        let max_t = crate::options::MAX_SECONDS;
        for &(t, v) in &script.keys {
            let problem = if !(0.0..=max_t).contains(&t) {
                format!("time {} is outside 0..={max_t} s", show(t))
            } else if !(min..=max).contains(&v) {
                format!(
                    "value {} is outside {}..={}{}",
                    show(v),
                    show(min),
                    show(max),
                    spaced(unit)
                )
            } else {
                continue;
            };
            return Err(ScriptParseError {
                text: text.to_owned(),
                problem,
            });
        }
        Ok(script)
    }

    /// The value at `time`.
    pub fn value_at(&self, time: f64) -> f64 {
        let Some(&(t0, v0)) = self.keys.first() else {
            return 0.0;
        };
        if time <= t0 {
            return v0;
        }
        for w in self.keys.windows(2) {
            let ((ta, va), (tb, vb)) = (w[0], w[1]);
            if time <= tb {
                return va + (vb - va) * (time - ta) / (tb - ta);
            }
        }
        self.keys.last().map_or(0.0, |k| k.1)
    }
}
