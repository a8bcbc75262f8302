//! Warp events: the recording's tips and pits matched to the clip's, and the piecewise-linear map they make
//! from recording time to unwrapped clip time (which removes the user's reaction lag).

use crate::signal::{Extremum, circular_index, clamped_index, tips_and_pits, wrap};

/// A tip or pit of the recording matched to one of the clip's.
#[derive(Clone, Copy, Debug)]
pub(super) struct WarpEvent {
    /// Recording time, seconds.
    pub(super) time: f64,
    /// Unwrapped clip time it is matched to, seconds.
    pub(super) clip_time: f64,
    /// Whether the segment from this event to the next advances the clip by a plausible half cycle.
    pub(super) valid: bool,
    /// Whether the finger rises over that segment (the event is a pit).
    pub(super) rising: bool,
}

/// A piecewise-linear map from recording time to unwrapped clip time, between matched tips and pits.
#[derive(Clone, Debug)]
pub(crate) struct Warp {
    pub(super) events: Vec<WarpEvent>,
    /// How far the turns' own clip times scatter about the pace fitted through them ([`Warp::smoothed`]),
    /// RMS, seconds of clip time: the uncertainty of the time the user followed (0 for a warp not fitted).
    pub(super) timing_spread: f64,
}

impl Warp {
    pub(super) fn segment(&self, t: f64) -> Option<usize> {
        if self.events.len() < 2
            || t < self.events[0].time
            || t > self.events[self.events.len() - 1].time
        {
            return None;
        }
        let k = self
            .events
            .partition_point(|e| e.time <= t)
            .saturating_sub(1)
            .min(self.events.len() - 2);
        Some(k)
    }

    /// Unwrapped clip time at recording time `t`, and whether the finger is rising there.
    pub(crate) fn clip_time_at(&self, t: f64) -> Option<(f64, bool)> {
        let k = self.segment(t)?;
        let (a, b) = (self.events[k], self.events[k + 1]);
        if !a.valid {
            return None;
        }
        let u = (t - a.time) / (b.time - a.time).max(1e-9);
        Some((a.clip_time + (b.clip_time - a.clip_time) * u, a.rising))
    }

    /// The warp with each event's clip time re-estimated from the events around it: a local linear fit of
    /// clip time against recording time over the events within `half_window` seconds either side that a run
    /// of valid segments joins to it (tricube weights), evaluated at the event. A turn of the finger is a noisy
    /// moment (a flat tip, one bend step of noise and 6-bit quantization move it by a tenth of a second on a
    /// run), while the player's pace changes slowly; the fit keeps the pace and drops the event's own noise.
    /// Where too few events are joined, an event keeps its clip time; where the fit would make a valid segment
    /// go back in clip time, the warp is kept as it was.
    pub(super) fn smoothed(&self, half_window: f64) -> Warp {
        let ev = &self.events;
        let mut out = self.clone();
        if half_window <= 0.0 || !half_window.is_finite() {
            return out;
        }
        let (mut scatter, mut fitted) = (0.0, 0usize);
        for (i, e) in out.events.iter_mut().enumerate() {
            let mut lo = i;
            while lo > 0 && ev[lo - 1].valid && ev[i].time - ev[lo - 1].time <= half_window {
                lo -= 1;
            }
            let mut hi = i;
            while hi + 1 < ev.len() && ev[hi].valid && ev[hi + 1].time - ev[i].time <= half_window {
                hi += 1;
            }
            if hi - lo < 2 {
                continue;
            }
            // Weighted sums for the line c = a + b x, x the time from this event.
            let (mut sw, mut sx, mut sc, mut sxx, mut sxc) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for other in &ev[lo..=hi] {
                let x = other.time - ev[i].time;
                let r = (x / half_window).abs().min(1.0);
                let w = (1.0 - r * r * r).powi(3).max(1e-6);
                sw += w;
                sx += w * x;
                sc += w * other.clip_time;
                sxx += w * x * x;
                sxc += w * x * other.clip_time;
            }
            let det = sw * sxx - sx * sx;
            if det > 1e-12 * sw * sw {
                let slope = (sw * sxc - sx * sc) / det;
                e.clip_time = (sc - slope * sx) / sw;
                scatter += (e.clip_time - ev[i].clip_time).powi(2);
                fitted += 1;
            }
        }
        out.timing_spread = if fitted > 0 {
            (scatter / fitted as f64).sqrt()
        } else {
            0.0
        };
        let goes_back = out
            .events
            .windows(2)
            .any(|p| p[0].valid && p[1].clip_time <= p[0].clip_time);
        if goes_back {
            // The turns still scatter as measured, whatever the fit could not be used for.
            Warp {
                timing_spread: out.timing_spread,
                ..self.clone()
            }
        } else {
            out
        }
    }

    /// Recording time at unwrapped clip time `c`.
    pub(super) fn inverse(&self, c: f64) -> Option<f64> {
        if self.events.len() < 2 {
            return None;
        }
        let k = self
            .events
            .partition_point(|e| e.clip_time <= c)
            .checked_sub(1)?;
        if k >= self.events.len() - 1 {
            return None;
        }
        let (a, b) = (self.events[k], self.events[k + 1]);
        if !a.valid {
            return None;
        }
        let u = (c - a.clip_time) / (b.clip_time - a.clip_time).max(1e-9);
        Some(a.time + (b.time - a.time) * u)
    }
}

/// Events (clip time, kind) of a clip signal; for looping clips, computed across the loop seam.
pub(super) fn clip_extrema(signal: &[f64], dt: f64, loops: bool) -> Vec<(f64, Extremum)> {
    let n = signal.len();
    if !loops {
        return tips_and_pits(signal)
            .into_iter()
            .map(|(i, e)| (i as f64 * dt, e))
            .collect();
    }
    let doubled: Vec<f64> = signal
        .iter()
        .chain(signal.iter())
        .chain(signal.iter())
        .copied()
        .collect();
    tips_and_pits(&doubled)
        .into_iter()
        .filter(|(i, _)| *i >= n && *i < 2 * n)
        .map(|(i, e)| ((i - n) as f64 * dt, e))
        .collect()
}

pub(super) fn build_warp(
    x: &[f64],
    times: &[f64],
    clip_events: &[(f64, Extremum)],
    duration: f64,
    period: f64,
    lag: f64,
    loops: bool,
) -> Warp {
    let events = tips_and_pits(x);
    let mut out: Vec<WarpEvent> = Vec::new();
    let mut prev_m: Option<f64> = None;
    let mut u = 0.0;
    for (i, kind) in events {
        let t = times[i];
        let shown = wrap(t - lag, duration);
        let best = clip_events
            .iter()
            .filter(|(_, k)| *k == kind)
            .map(|(c, _)| {
                let d = if loops {
                    let d = wrap(c - shown, duration);
                    d.min(duration - d)
                } else {
                    (c - shown).abs()
                };
                (*c, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((m, _)) = best else { continue };
        let mut valid = true;
        if let Some(p) = prev_m {
            let step = if loops { wrap(m - p, duration) } else { m - p };
            // A half cycle should advance the clip by about half a period.
            if !(step > 0.15 * period && step < 0.85 * period) {
                valid = false;
                u += if loops { step } else { wrap(m - p, duration) };
                if let Some(last) = out.last_mut() {
                    last.valid = false;
                }
            } else {
                u += step;
            }
        } else {
            u = m;
        }
        let rising = kind == Extremum::Pit;
        out.push(WarpEvent {
            time: t,
            clip_time: u,
            valid,
            rising,
        });
        prev_m = Some(m);
    }
    Warp {
        events: out,
        timing_spread: 0.0,
    }
}

/// A clip curve's value at an unwrapped clip time (the clip's frames `dt` apart; a looping clip wraps across its
/// seam, another one wraps the time into the clip and holds its last frame).
pub(super) fn clip_value(curve: &[f64], clip_time_unwrapped: f64, dt: f64, loops: bool) -> f64 {
    ClipPoint::new(clip_time_unwrapped, curve.len(), dt, loops).value(curve)
}

/// Where an unwrapped clip time falls between the frames of a clip of `frames` frames: the two frames and the
/// weight of the second. Found once per clip time, and read off every curve of the clip (each of its
/// coordinates) at the cost of one interpolation.
#[derive(Clone, Copy, Debug)]
pub(super) struct ClipPoint {
    a: usize,
    b: usize,
    w: f64,
}

impl ClipPoint {
    pub(super) fn new(clip_time_unwrapped: f64, frames: usize, dt: f64, loops: bool) -> Self {
        if frames == 0 {
            return ClipPoint { a: 0, b: 0, w: 0.0 };
        }
        let (a, b, w) = if loops {
            circular_index(clip_time_unwrapped / dt, frames)
        } else {
            clamped_index(wrap(clip_time_unwrapped, frames as f64 * dt) / dt, frames)
        };
        ClipPoint { a, b, w }
    }

    /// The curve's value here (0 for an empty curve); the curve has the clip's frame count.
    #[inline]
    pub(super) fn value(&self, curve: &[f64]) -> f64 {
        match (curve.get(self.a), curve.get(self.b)) {
            (Some(x), Some(y)) => x + (y - x) * self.w,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod clip_point_tests {
    use super::*;
    use crate::signal::{sample_circular, sample_linear};

    #[test]
    fn a_clip_point_reads_as_the_samplers_do() {
        let curve: Vec<f64> = (0..37)
            .map(|i| (i as f64 * 0.37).sin() + 0.01 * i as f64)
            .collect();
        let dt = 1.0 / 30.0;
        let mut c = -7.3;
        while c < 9.1 {
            let d = curve.len() as f64 * dt;
            let looped = sample_circular(&curve, c / dt);
            let held = sample_linear(&curve, c.rem_euclid(d) / dt);
            assert!(
                (clip_value(&curve, c, dt, true) - looped).abs() < 1e-9,
                "at {c}"
            );
            assert!(
                (clip_value(&curve, c, dt, false) - held).abs() < 1e-9,
                "at {c}"
            );
            c += 0.0137;
        }
        assert_eq!(clip_value(&[], 1.0, dt, true), 0.0);
    }
}

#[cfg(test)]
mod smoothing_tests {
    use super::*;

    /// Events every half period of 0.5 s, tips and pits alternating, at clip times `clip(t)`.
    fn warp_of(times: &[f64], clip: impl Fn(usize, f64) -> f64) -> Warp {
        Warp {
            events: times
                .iter()
                .enumerate()
                .map(|(i, &t)| WarpEvent {
                    time: t,
                    clip_time: clip(i, t),
                    valid: true,
                    rising: i % 2 == 1,
                })
                .collect(),
            timing_spread: 0.0,
        }
    }

    #[test]
    fn a_turn_read_late_or_early_is_brought_back_to_the_pace() {
        let times: Vec<f64> = (0..40).map(|i| i as f64 * 0.5).collect();
        // The player's pace drifts slowly (3% over 10 s); each turn is read up to 0.1 s off.
        let pace = |t: f64| 0.9 * t + 0.15 * (t / 10.0).sin();
        let noise = |i: usize| 0.1 * ((i as f64 * 2.39).sin());
        let warp = warp_of(&times, |i, t| pace(t) + noise(i));
        let smooth = warp.smoothed(1.0);
        let rms = |w: &Warp| {
            let s: f64 = w.events[2..38]
                .iter()
                .map(|e| (e.clip_time - pace(e.time)).powi(2))
                .sum();
            (s / 36.0).sqrt()
        };
        assert!(rms(&warp) > 0.06, "the test's noise: {}", rms(&warp));
        assert!(
            rms(&smooth) < 0.6 * rms(&warp),
            "{} against {}",
            rms(&smooth),
            rms(&warp)
        );
        // The turns' scatter about the fitted pace is measured: near the noise's size (what the fit keeps of
        // it is not counted), the uncertainty the quality allows for.
        assert!(
            (0.5 * rms(&warp)..1.2 * rms(&warp)).contains(&smooth.timing_spread),
            "{} against {}",
            smooth.timing_spread,
            rms(&warp)
        );
        assert_eq!(warp.timing_spread, 0.0, "a warp not fitted has none");
        // A steady pace without noise is kept exactly, edges included, and scatters by nothing.
        let steady = warp_of(&times, |_, t| 0.3 + 1.1 * t).smoothed(1.0);
        for e in &steady.events {
            assert!((e.clip_time - (0.3 + 1.1 * e.time)).abs() < 1e-9);
        }
        assert!(steady.timing_spread < 1e-9, "{}", steady.timing_spread);
    }

    #[test]
    fn a_broken_run_or_a_backward_fit_keeps_the_events() {
        let times: Vec<f64> = (0..12).map(|i| i as f64 * 0.5).collect();
        let mut warp = warp_of(&times, |i, t| t + 0.05 * (i % 2) as f64);
        // Segments 4-5 and 5-6 are invalid: events 5 is joined to no other.
        warp.events[4].valid = false;
        warp.events[5].valid = false;
        let smooth = warp.smoothed(1.0);
        assert_eq!(smooth.events[5].clip_time, warp.events[5].clip_time);
        assert_ne!(smooth.events[2].clip_time, warp.events[2].clip_time);
        // A fit that would turn the clip back (a reading far off the pace) leaves the warp as it was.
        let jumpy = warp_of(&times, |i, t| if i == 6 { t + 3.0 } else { t });
        let kept = jumpy.smoothed(1.0);
        for (a, b) in kept.events.iter().zip(&jumpy.events) {
            assert_eq!(a.clip_time, b.clip_time);
        }
        assert_eq!(
            warp.smoothed(0.0).events[2].clip_time,
            warp.events[2].clip_time
        );
        assert_eq!(
            warp.smoothed(f64::NAN).events[2].clip_time,
            warp.events[2].clip_time
        );
    }
}
