//! The mimic synthesizer: the glove recording a user would make when mimicking a clip, for tests and demos.
//!
//! The index finger follows the left leg and the middle finger the right leg (for a quadruped: the hind legs),
//! each with a user-like distortion: gain and offset, a nonlinear bend curve, reaction lag, cycle-to-cycle
//! tempo wobble, noise and 6-bit quantization. A finger extends (bend falls) as its leg swings forward.
//! A hop clip is mimicked with the wrist moving up and down instead.

use crate::analysis::ClipAnalysis;
use crate::skeleton::Clip;
use glove_data::{Finger, GloveSample, Orientation, Recording, WristPose};
use glove_data::{Script, SplitMix64};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// How the synthetic user mimics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MimicSettings {
    /// Length of the recording, seconds.
    pub seconds: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Playback tempo relative to the clip over time (1 follows the clip on screen; 1.5 is 1.5 times faster).
    pub tempo: Script,
    /// Reaction lag behind the clip on screen, seconds.
    pub lag: f64,
    /// Peak-to-peak bend swing, 0..1.
    pub gain: f64,
    /// Mean bend, 0..1.
    pub center: f64,
    /// Exponent of the bend curve (1 is linear).
    pub curve: f64,
    /// Tempo wobble: standard deviation of the timing drift, as a fraction of the period.
    pub jitter: f64,
    /// Bend noise standard deviation (0..1 units).
    pub noise: f64,
    /// Quantize to 6 bits.
    pub quantize: bool,
    /// Mimic with the wrist (a hop) instead of two fingers.
    pub wrist: bool,
    /// Wrist yaw, degrees, over time.
    pub yaw: Script,
    /// Random seed.
    pub seed: u64,
}

impl Default for MimicSettings {
    fn default() -> Self {
        MimicSettings {
            seconds: 20.0,
            rate_hz: 60.0,
            tempo: Script::constant(1.0),
            lag: 0.12,
            gain: 0.55,
            center: 0.45,
            curve: 1.25,
            jitter: 0.02,
            noise: 0.008,
            quantize: true,
            wrist: false,
            yaw: Script::constant(0.0),
            seed: 1,
        }
    }
}

/// The finger swing ([`MimicSettings::gain`]) a player gives one gait of a character whose longest gait
/// stride is `longest`: a player mimics a longer stride (a run beside a walk) with a wider swing, so the run's
/// gain is 0.8 and a gait of a fraction `f` of its stride gets `0.8 * sqrt(f)` (a walk of half the run's
/// stride about the default 0.55). Without this, a simulated player would mimic a walk and a run of the same
/// cadence (RobotExpressive's are both 0.96 s) identically, and a blend of the two could not tell them apart.
pub fn gain_for_stride(stride: f64, longest: f64) -> f64 {
    if !(stride > 0.0 && longest >= stride) {
        return MimicSettings::default().gain;
    }
    0.8 * (stride / longest).sqrt()
}

/// The effectors a mimicking user follows with the index and middle fingers: the left and right legs (the
/// lowest effectors on each side with the largest forward swing). `None` when one side has no effector.
pub fn mimicked_limbs(analysis: &ClipAnalysis) -> Option<(usize, usize)> {
    let n = analysis.effectors.len();
    let mean_height: Vec<f64> = analysis
        .effectors
        .iter()
        .map(|e| e.relative.iter().map(|p| p.y).sum::<f64>() / e.relative.len() as f64)
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| mean_height[a].total_cmp(&mean_height[b]));
    let low: Vec<usize> = order.into_iter().take((n / 2).max(2)).collect();
    let side = |i: usize| {
        analysis.effectors[i]
            .relative
            .iter()
            .map(|p| p.x)
            .sum::<f64>()
    };
    let swing = |i: usize| {
        let z: Vec<f64> = analysis.effectors[i].relative.iter().map(|p| p.z).collect();
        z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min)
    };
    let forward =
        |i: usize| -> Vec<f64> { analysis.effectors[i].relative.iter().map(|p| p.z).collect() };
    // The left/right pair that moves most in anti-phase (two legs of one girdle); among near ties, the pair
    // that swings most.
    let mut best: Option<(f64, usize, usize)> = None;
    for &l in low.iter().filter(|&&i| side(i) > 0.0) {
        for &r in low.iter().filter(|&&i| side(i) <= 0.0) {
            let c = crate::signal::correlation(&forward(l), &forward(r)).unwrap_or(0.0);
            let key = -c + 0.05 * (swing(l) + swing(r)) / (swing(l).max(swing(r)).max(1e-12));
            if best.is_none_or(|b| key > b.0) {
                best = Some((key, l, r));
            }
        }
    }
    best.map(|(_, l, r)| (l, r))
}

/// The clip times of a limb's furthest-forward and furthest-back positions within its first cycle.
fn limb_extremes(analysis: &ClipAnalysis, e: usize, dt_clip: f64) -> (f64, f64) {
    let z = &analysis.effectors[e].relative;
    let window = ((analysis.period / dt_clip).round() as usize).clamp(1, z.len());
    let fwd = (0..window)
        .max_by(|&a, &b| z[a].z.total_cmp(&z[b].z))
        .unwrap_or(0);
    let back = (0..window)
        .min_by(|&a, &b| z[a].z.total_cmp(&z[b].z))
        .unwrap_or(0);
    (fwd as f64 * dt_clip, back as f64 * dt_clip)
}

/// A finger following its limb at clip time `c`: -1 at the forward extreme, +1 at the back extreme, a
/// half-cosine between them.
fn follow_phase((t_fwd, t_back): (f64, f64), c: f64, period: f64) -> f64 {
    let rise = (t_back - t_fwd).rem_euclid(period).max(1e-6);
    let since = (c - t_fwd).rem_euclid(period);
    if since < rise {
        -(std::f64::consts::PI * since / rise).cos()
    } else {
        (std::f64::consts::PI * (since - rise) / (period - rise).max(1e-6)).cos()
    }
}

/// Synthesize a mimicking recording of `clip`.
///
/// # Errors
/// A message when the clip has no left/right legs to follow.
pub fn synthesize_mimic(
    clip: &Clip,
    analysis: &ClipAnalysis,
    s: &MimicSettings,
) -> Result<Recording, String> {
    let (left, right) =
        mimicked_limbs(analysis).ok_or("the clip has no left and right legs to mimic")?;
    let n = clip.frames.len();
    let dt_clip = clip.frame_time;
    let duration = clip.duration();
    // Each finger follows its limb's phase: fully extended when the limb is furthest forward, fully bent when
    // it is furthest back, moving monotonically (half-cosine) between the two, as a hand does.
    let period = analysis.period;
    let extremes = |e: usize| limb_extremes(analysis, e, dt_clip);
    let follow = |ext: (f64, f64), c: f64| follow_phase(ext, c, period);
    let (el, er) = (extremes(left), extremes(right));
    let root_y: Vec<f64> = analysis.height.clone();
    let (ylo, yhi) = (
        root_y.iter().cloned().fold(f64::MAX, f64::min),
        root_y.iter().cloned().fold(f64::MIN, f64::max),
    );
    let mut rng = SplitMix64::new(s.seed);
    // Timing wobble: a few slow sinusoids with random phases, scaled to `jitter` periods.
    let wobble: Vec<(f64, f64)> = (0..3)
        .map(|k| {
            (
                0.07 + 0.05 * k as f64 + 0.03 * rng.uniform(),
                TAU * rng.uniform(),
            )
        })
        .collect();
    let count = (s.seconds * s.rate_hz).round() as usize;
    let mut samples = Vec::with_capacity(count);
    let mut user_time = 0.0;
    for i in 0..count {
        let t = i as f64 / s.rate_hz;
        if i > 0 {
            let dt = 1.0 / s.rate_hz;
            user_time += 0.5 * (s.tempo.value_at(t - dt) + s.tempo.value_at(t)) * dt;
        }
        let drift: f64 = wobble
            .iter()
            .map(|(f, ph)| (TAU * f * t + ph).sin())
            .sum::<f64>()
            / 3f64.sqrt();
        let clip_time = (user_time - s.lag + s.jitter * period * drift).rem_euclid(duration);
        let f = clip_time / dt_clip;
        let at = |x: &[f64]| {
            if analysis.loops {
                crate::signal::sample_circular(x, f)
            } else {
                crate::signal::sample_linear(x, f.min((n - 1) as f64))
            }
        };
        let bend_of = |v: f64, rng: &mut SplitMix64| {
            let b = (s.center + 0.5 * s.gain * v).clamp(0.0, 1.0).powf(s.curve);
            let b = (b + s.noise * rng.normal()).clamp(0.0, 1.0);
            if s.quantize {
                (b * 63.0).round() / 63.0
            } else {
                b
            }
        };
        let mut bends = [0.5, 0.8, 0.8, 0.8, 0.8];
        let mut y = 0.0;
        if s.wrist {
            let h = (at(&root_y) - ylo) / (yhi - ylo).max(1e-12);
            y = 0.08 * h + 0.002 * rng.normal();
            bends[Finger::Index.index()] = bend_of(0.0, &mut rng);
            bends[Finger::Middle.index()] = bend_of(0.0, &mut rng);
        } else {
            bends[Finger::Index.index()] = bend_of(follow(el, clip_time), &mut rng);
            bends[Finger::Middle.index()] = bend_of(follow(er, clip_time), &mut rng);
        }
        let mut sample = GloveSample::from_bends(t, bends.map(|b| b as f32));
        sample.wrist = Some(WristPose {
            position: [0.0, y as f32, 0.35],
            orientation: Some(Orientation {
                yaw: s.yaw.value_at(t) as f32,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        samples.push(sample);
    }
    Ok(Recording { samples })
}
