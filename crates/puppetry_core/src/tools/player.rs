//! A realistic player, written apart from the mimic synthesizer ([`crate::tools::mimic`]) so that the method is not
//! judged only by the generator it was tuned on.
//!
//! What a real player with a P5 does, as modelled here:
//! - **Sensor.** The bend is a nonlinear function of the limb's position: a power (1.2 to 1.5, per finger) of
//!   how far back the leg is between its forward and backward extremes. The finger extends (bend falls) as its
//!   leg swings forward. Each finger has its own range of raw values (a hand does not bend its index and middle
//!   fingers alike).
//! - **Swing.** The swing varies slowly from step to step (by up to ±10% of the range, around its middle).
//! - **Timing.** The player follows the screen 80 to 200 ms late, and the tempo wobbles slowly by up to ±4%:
//!   the phase drifts away and comes back. The clip time the player follows at each instant is recorded
//!   ([`PlayerTake::followed`]), so fidelity can be judged against the pose the player was actually following.
//! - **Signal.** Noise of about one bend step, then 6-bit quantization, as the P5 reports.
//! - **Step timing** (off by default, [`PlayerSettings::step_jitter`]): a player who does not keep time, each
//!   step a little early or late about the slow drift.
//! - **A hop** is mimicked with the wrist: its height follows the pelvis's, with the same lag and wobble.

use crate::analysis::ClipAnalysis;
use crate::skeleton::Clip;
use glam::DVec3;
use glove_data::SplitMix64;
use glove_data::{Finger, GloveSample, Orientation, Recording, WristPose};
use std::f64::consts::TAU;

/// One player, and one take of theirs.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerSettings {
    /// Length, seconds.
    pub seconds: f64,
    /// Glove sample rate, Hz.
    pub rate_hz: f64,
    /// Tempo relative to the clip on screen (1.5: the player moves 1.5 times faster).
    pub tempo: f64,
    /// Lag behind the screen, seconds (a real player: 0.08 to 0.2).
    pub lag: f64,
    /// Peak tempo wobble, as a fraction (0.04: ±4%).
    pub wobble: f64,
    /// Bend noise, in bend steps of 1/63.
    pub noise_steps: f64,
    /// Sensor exponents of the index and middle fingers.
    pub exponents: [f64; 2],
    /// Raw bend ranges (0..63) of the index and middle fingers.
    pub ranges: [(f64, f64); 2],
    /// Peak variation of the swing from step to step, as a fraction of the range (0.1: the swing is 90% to
    /// 110% of the range, slowly varying): a player does not reach the same tip and pit every step.
    pub swing_wobble: f64,
    /// Step-to-step timing error, as a fraction of the clip period (a standard deviation; 0 by default): where
    /// the player is in the cycle wanders about the slow drift, to a new offset every quarter second, joined
    /// smoothly. A player who does not keep time; the fidelity ablation measures it.
    pub step_jitter: f64,
    /// The step timing error of the takes after the first ([`Self::another_take`]), when it differs from the
    /// first's: a player who calibrates calmly and plays in a hurry. `None`: as the first.
    pub step_jitter_in_play: Option<f64>,
    /// Mimic with the wrist (a hop) instead of two fingers.
    pub wrist: bool,
    /// Random seed: noise and the wobble's phases.
    pub seed: u64,
}

impl Default for PlayerSettings {
    fn default() -> Self {
        PlayerSettings {
            seconds: 20.0,
            rate_hz: 60.0,
            tempo: 1.0,
            lag: 0.14,
            wobble: 0.04,
            noise_steps: 1.0,
            exponents: [1.3, 1.45],
            ranges: [(9.0, 52.0), (15.0, 44.0)],
            swing_wobble: 0.1,
            step_jitter: 0.0,
            step_jitter_in_play: None,
            wrist: false,
            seed: 1,
        }
    }
}

impl PlayerSettings {
    /// Another take of the same player: new noise and wobble, `extra_lag` seconds later (and the step timing
    /// of play, [`Self::step_jitter_in_play`]).
    pub fn another_take(&self, seed: u64, extra_lag: f64) -> PlayerSettings {
        PlayerSettings {
            seed,
            lag: self.lag + extra_lag,
            step_jitter: self.step_jitter_in_play.unwrap_or(self.step_jitter),
            ..self.clone()
        }
    }
}

/// A take: the glove recording, and the clip time the player was following at each sample.
#[derive(Clone, Debug)]
pub struct PlayerTake {
    /// The recording.
    pub recording: Recording,
    /// Clip time (seconds, unwrapped) the player's hand was following at each sample.
    pub followed: Vec<f64>,
}

/// The two limbs a player follows: per side (left, right), the low effector that swings furthest forward and
/// back. `None` when a side has none.
pub fn followed_limbs(analysis: &ClipAnalysis) -> Option<(usize, usize)> {
    let e = &analysis.effectors;
    let mean = |i: usize, f: fn(&DVec3) -> f64| {
        e[i].relative.iter().map(f).sum::<f64>() / e[i].relative.len().max(1) as f64
    };
    let heights: Vec<f64> = (0..e.len()).map(|i| mean(i, |p| p.y)).collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), h| (a.min(*h), b.max(*h)));
    let swing = |i: usize| {
        let (a, b) = e[i]
            .relative
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.z), b.max(p.z)));
        b - a
    };
    let pick = |left: bool| {
        (0..e.len())
            .filter(|&i| heights[i] <= lo + 0.5 * (hi - lo))
            .filter(|&i| (mean(i, |p| p.x) > 0.0) == left)
            .max_by(|&a, &b| swing(a).total_cmp(&swing(b)))
    };
    Some((pick(true)?, pick(false)?))
}

/// What the player follows, per finger, 0 (leg furthest forward) .. 1 (furthest back); for a hop, one signal:
/// the body's height, 0 (lowest) .. 1 (highest).
fn followed_signals(
    clip: &Clip,
    analysis: &ClipAnalysis,
    wrist: bool,
) -> Result<Vec<Vec<f64>>, String> {
    if wrist {
        let h = &analysis.height;
        let (lo, hi) = h
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        return Ok(vec![
            h.iter().map(|v| (v - lo) / (hi - lo).max(1e-12)).collect(),
        ]);
    }
    let (l, r) = followed_limbs(analysis).ok_or_else(|| {
        format!(
            "clip {:?}: no left and right legs to follow with two fingers",
            clip.name
        )
    })?;
    Ok([l, r]
        .iter()
        .map(|&e| {
            let z: Vec<f64> = analysis.effectors[e].relative.iter().map(|p| p.z).collect();
            let (lo, hi) = z
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
            z.iter().map(|v| (hi - v) / (hi - lo).max(1e-12)).collect()
        })
        .collect())
}

/// Seconds between the step timing's offsets ([`PlayerSettings::step_jitter`]).
const JITTER_STEP: f64 = 0.25;

/// Play a clip: the take a realistic player makes following `clip` looping on screen.
///
/// # Errors
/// When the clip has no left and right legs to follow.
pub fn play(
    clip: &Clip,
    analysis: &ClipAnalysis,
    s: &PlayerSettings,
) -> Result<PlayerTake, String> {
    let dt_clip = clip.frame_time;
    let duration = clip.duration();
    let n = clip.frames.len();
    let at = |x: &[f64], c: f64| {
        let f = c.rem_euclid(duration) / dt_clip;
        if analysis.loops {
            crate::signal::sample_circular(x, f)
        } else {
            crate::signal::sample_linear(x, f.min((n - 1) as f64))
        }
    };
    let signals = followed_signals(clip, analysis, s.wrist)?;
    let mut rng = SplitMix64::new(s.seed ^ 0x5eed_9a7e);
    // The wobble: two slow sinusoids of tempo (periods of 7 to 16 s), random phases. Their integral, the phase
    // drift, stays bounded: the player drifts away from the screen's tempo and comes back.
    let waves: Vec<(f64, f64, f64)> = (0..2)
        .map(|k| {
            let f = 1.0 / (7.0 + 4.5 * k as f64 + 4.0 * rng.uniform());
            (f, TAU * rng.uniform(), if k == 0 { 0.7 } else { 0.3 })
        })
        .collect();
    let drift = |t: f64| -> f64 {
        // Integral of wobble * sum(w sin(2 pi f t + ph)).
        waves
            .iter()
            .map(|(f, ph, w)| s.wobble * w * ((ph).cos() - (TAU * f * t + ph).cos()) / (TAU * f))
            .sum()
    };
    // The swing's variation: a slow sinusoid per finger (periods of 4 to 7 s), random phases.
    let swings: Vec<(f64, f64)> = (0..2)
        .map(|_| (1.0 / (4.0 + 3.0 * rng.uniform()), TAU * rng.uniform()))
        .collect();
    let count = (s.seconds * s.rate_hz).round() as usize;
    // The step timing's offsets, from a generator of their own (the other traits' draws stay as they were).
    let mut steps = SplitMix64::new(s.seed ^ 0x57e9_1177);
    let knots: Vec<f64> = (0..(s.seconds / JITTER_STEP).ceil() as usize + 2)
        .map(|_| s.step_jitter * analysis.period * steps.normal())
        .collect();
    let jitter = |t: f64| -> f64 {
        let f = (t / JITTER_STEP).max(0.0);
        let i = (f.floor() as usize).min(knots.len() - 2);
        let w = 0.5 - 0.5 * (std::f64::consts::PI * (f - i as f64).min(1.0)).cos();
        knots[i] + (knots[i + 1] - knots[i]) * w
    };
    let mut samples = Vec::with_capacity(count);
    let mut followed = Vec::with_capacity(count);
    let step = 1.0 / 63.0;
    for i in 0..count {
        let t = i as f64 / s.rate_hz;
        let c = s.tempo * (t + drift(t)) - s.lag + jitter(t);
        followed.push(c);
        let mut bends = [0.3f32, 0.7, 0.7, 0.7, 0.7];
        let mut wrist_y = 0.0;
        if s.wrist {
            wrist_y = 0.07 * at(&signals[0], c) + 0.0015 * rng.normal();
        } else {
            for (k, finger) in [Finger::Index, Finger::Middle].into_iter().enumerate() {
                let back = at(&signals[k], c).clamp(0.0, 1.0);
                let (lo, hi) = s.ranges[k];
                let (f, ph) = swings[k];
                let swing = 1.0 + s.swing_wobble * (TAU * f * t + ph).sin();
                let shaped = 0.5 + (back.powf(s.exponents[k]) - 0.5) * swing;
                let raw = lo + (hi - lo) * shaped;
                let noisy = raw / 63.0 + s.noise_steps * step * rng.normal();
                bends[finger.index()] = ((noisy.clamp(0.0, 1.0) * 63.0).round() / 63.0) as f32;
            }
        }
        let mut sample = GloveSample::from_bends(t, bends);
        sample.wrist = Some(WristPose {
            position: [0.0, wrist_y as f32, 0.3],
            orientation: Some(Orientation {
                yaw: 0.0,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        samples.push(sample);
    }
    Ok(PlayerTake {
        recording: Recording { samples },
        followed,
    })
}
