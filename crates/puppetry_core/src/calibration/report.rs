//! The calibration report, in plain words.

use super::model::{Calibration, Category, CoordinateMapping, Mapping};
use crate::coordinates::Coordinate;

impl Calibration {
    /// The calibration report, in plain words.
    pub fn report(&self) -> String {
        use std::fmt::Write as _;
        let sk = &self.skeleton;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Calibration of clip {:?} ({} joints)",
            self.clip_name,
            sk.len()
        );
        if !self.reference.is_empty() {
            let _ = writeln!(s, "  reference: {}", self.reference);
        }
        let _ = writeln!(
            s,
            "  clip gait cycle {:.3} s{}; stride {:.2} units ({}); your lag behind the screen {:.2} s",
            self.clip_period,
            if self.clip_loops {
                ", loops"
            } else {
                ", does not loop cleanly"
            },
            self.stride_length,
            if self.stride_measured {
                "measured"
            } else {
                "estimated from the feet"
            },
            self.user_lag
        );
        for d in &self.drivers {
            let _ = writeln!(
                s,
                "  driver {}: period {:.3} s, range {:.2}..{:.2}",
                d.signal.describe(),
                d.period,
                d.lo,
                d.hi
            );
            if let Some(line) = d.cycle.as_ref().and_then(player_variation) {
                let _ = writeln!(s, "    {line}");
            }
        }
        self.report_limbs(&mut s);
        self.report_coordinates(&mut s);
        self.report_quality(&mut s);
        for w in &self.warnings {
            let _ = writeln!(s, "Warning: {w}");
        }
        s
    }

    /// Which finger drives which limb, with the match and the phase shift.
    fn report_limbs(&self, s: &mut String) {
        use std::fmt::Write as _;
        let _ = writeln!(s, "Which finger drives which limb:");
        for e in &self.effectors {
            let _ = writeln!(
                s,
                "  {:<18} <- {:<22} match {:+.2}{}",
                e.name,
                self.drivers[e.driver].signal.describe(),
                e.score,
                if e.delay > 0.0 {
                    format!(", phase shift {:.3} s", e.delay)
                } else {
                    String::new()
                }
            );
        }
    }

    /// The coordinates by category, and each driven joint's coordinates with their drivers.
    fn report_coordinates(&self, s: &mut String) {
        use std::fmt::Write as _;
        let sk = &self.skeleton;
        let count = |c: Category| self.coordinates.iter().filter(|d| d.category == c).count();
        let following = self
            .coordinates
            .iter()
            .filter(|d| d.follows_mean_cycle())
            .count();
        let _ = writeln!(
            s,
            "Coordinates: {} full cycle, {} half cycle, {} exceptional ({})",
            count(Category::Full),
            count(Category::Half),
            count(Category::Exceptional),
            if following > 0 {
                format!(
                    "{following} follow the clip's mean cycle by phase, the others held at rest"
                )
            } else {
                "held at rest".to_string()
            }
        );
        let mut by_joint: Vec<(usize, Vec<String>)> = Vec::new();
        for d in self.coordinates.iter().filter(|d| d.is_driven()) {
            let ch = d.delayed_driver.map(|c| &self.delayed_drivers[c]);
            let label = format!(
                "{}{}{} {}",
                d.kind.name(sk).rsplit('.').next().unwrap_or(""),
                match d.category {
                    Category::Half => " (half)",
                    Category::Exceptional => " (mean cycle)",
                    Category::Full => "",
                },
                if d.mapping == Mapping::Phase {
                    " by phase"
                } else {
                    ""
                },
                ch.map_or(String::new(), |c| self.drivers[c.driver].signal.describe())
            );
            match by_joint.iter_mut().find(|(j, _)| *j == d.kind.joint()) {
                Some((_, v)) => v.push(label),
                None => by_joint.push((d.kind.joint(), vec![label])),
            }
        }
        for (j, labels) in by_joint {
            let _ = writeln!(s, "  {:<18} {}", sk.joints[j].name, labels.join("; "));
        }
        self.report_mappings(s);
    }

    /// How many coordinates follow the clip by phase, and the held-out errors that chose it.
    fn report_mappings(&self, s: &mut String) {
        for line in [self.mapping_choice(), self.exceptional_choice()]
            .into_iter()
            .flatten()
        {
            s.push_str(&line);
            s.push('\n');
        }
    }

    /// The exceptional rotations' choice in one line: how many follow the clip's mean cycle by phase rather
    /// than rest, and the held-out errors that chose it; `None` when none was measured.
    pub fn exceptional_choice(&self) -> Option<String> {
        let measured = self.held_out_rotations(true).count();
        if measured == 0 {
            return None;
        }
        let following = self
            .held_out_rotations(true)
            .filter(|(d, _)| by_phase(d))
            .count();
        let rms = |pick: fn(&CoordinateMapping, (f64, f64)) -> f64| {
            rms(self.held_out_rotations(true).map(|(d, h)| pick(d, h))).unwrap_or(0.0)
        };
        Some(format!(
            "exceptional rotations (not of the fingers' period), chosen the same way: {following} of {measured} \
             follow the clip's mean cycle by phase, the others rest (held out: at rest {:.2} deg, by phase {:.2} \
             deg, as chosen {:.2} deg)",
            rms(|_, h| h.0),
            rms(|_, h| h.1),
            rms(as_chosen),
        ))
    }

    /// The mapping choice in one line: how many driven rotations follow the clip by phase, the held-out
    /// errors that chose it, the width of the fingers' soft turn and whether the limb is carried through it
    /// (each chosen on the same cycles unless given);
    /// `None` when no choice was measured (an older file, or a recording too short).
    pub fn mapping_choice(&self) -> Option<String> {
        let Some(chosen) = self.held_out_degrees() else {
            // Tables fitted but no choice measured: each half of the recording was too short for them.
            return self.drivers.iter().any(|d| d.cycle.is_some()).then(|| {
                "mapping: every driven coordinate per bend; the recording is too short to choose the phase \
                 mapping (each half needs two whole finger cycles of its own: record longer)"
                    .to_string()
            });
        };
        let measured = self.held_out_rotations(false).count();
        let phase = self
            .held_out_rotations(false)
            .filter(|(d, _)| by_phase(d))
            .count();
        let rms =
            |pick: fn((f64, f64)) -> f64| rms(self.held_out_rotations(false).map(|(_, h)| pick(h)));
        Some(format!(
            "mapping, chosen on cycles each fit never saw: {phase} of {measured} driven rotations follow the clip \
             by phase, the others per bend (held out: per bend {:.2} deg, by phase {:.2} deg, as chosen \
             {chosen:.2} deg); each finger's turn blended over {:.0}% of its range{}",
            rms(|h| h.0).unwrap_or(0.0),
            rms(|h| h.1).unwrap_or(0.0),
            100.0 * self.settings.hysteresis,
            if self.settings.carry_turns {
                ", the limb carried on from where a finger turns"
            } else {
                ""
            },
        ))
    }

    /// The RMS error of the driven rotations on cycles each fit never saw, each by the mapping chosen for it
    /// (the evidence of the choice, [`crate::calibration::CoordinateMapping::held_out`]), degrees; `None` when
    /// no choice was measured.
    pub fn held_out_degrees(&self) -> Option<f64> {
        rms(self.held_out_rotations(false).map(|(d, h)| as_chosen(d, h)))
    }

    /// The rotations whose choice was measured, with their held-out errors (per bend or at rest, by phase): of
    /// the finger's period (or half of it), or the `exceptional` ones.
    fn held_out_rotations(
        &self,
        exceptional: bool,
    ) -> impl Iterator<Item = (&CoordinateMapping, (f64, f64))> {
        self.coordinates
            .iter()
            .filter(move |d| choice_measured(d, exceptional))
            .filter_map(|d| d.held_out.map(|h| (d, h)))
    }

    /// The quality on the calibration recording.
    fn report_quality(&self, s: &mut String) {
        use std::fmt::Write as _;
        if self.quality.per_coordinate.is_empty() {
            let _ = writeln!(
                s,
                "Quality on the calibration recording: not measured (no driven joint could be compared with the clip)"
            );
        } else {
            let _ = writeln!(
                s,
                "Quality on the calibration recording: RMS {:.2} deg over {} driven coordinates{}; root speed error {:.1}%",
                self.quality.rms_degrees,
                self.quality.per_coordinate.len(),
                self.quality
                    .worst
                    .as_ref()
                    .map_or(String::new(), |(n, e)| format!(" (worst {n}: {e:.1} deg)")),
                100.0 * self.quality.speed_error
            );
        }
    }
}

/// Whether `d` is a rotation whose mapping choice was measured ([`CoordinateMapping::held_out`]): of the
/// finger's period (or half of it), or an `exceptional` one.
pub(super) fn choice_measured(d: &CoordinateMapping, exceptional: bool) -> bool {
    matches!(d.kind, Coordinate::Rotation { .. })
        && (d.category == Category::Exceptional) == exceptional
        && d.held_out.is_some()
}

/// Whether the controller moves `d` by phase: a driven coordinate so mapped, or an exceptional one following
/// its mean cycle.
fn by_phase(d: &CoordinateMapping) -> bool {
    d.mapping == Mapping::Phase && d.is_driven()
}

/// A coordinate's held-out error (per bend or at rest, by phase) by the mapping chosen for it.
fn as_chosen(d: &CoordinateMapping, (other, phase): (f64, f64)) -> f64 {
    if by_phase(d) { phase } else { other }
}

/// The root mean square of some errors; `None` for none.
pub(super) fn rms(errors: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = errors.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// How the player's swing and timing varied on the calibration recording, and what the phase mapping's clock
/// makes of it, in words; `None` for a cycle that did not measure them (files written before).
fn player_variation(c: &super::model::DriverCycle) -> Option<String> {
    if c.swing <= 0.0 && c.timing_spread <= 0.0 {
        return None;
    }
    let noise = crate::controller::reading_noise(c.timing_spread);
    let leans = if noise >= 1.0 {
        "the phase clock leans on your cadence"
    } else if noise <= 0.5 {
        "the phase clock leans on your bend"
    } else {
        "the phase clock weighs your cadence and your bend alike"
    };
    Some(format!(
        "your swing strayed by {:.0}% (within that, the clip's own step) and your cycles by {:.1}% from one to the next: {leans}",
        100.0 * c.swing_spread,
        100.0 * c.timing_spread
    ))
}
