//! Stand-in gloves that need no hardware: a synthetic glove that generates finger walking or hop motion with
//! a scripted tempo (for demos, bots and tests), and a virtual glove driven by keyboard and mouse.

use crate::sample::{
    Buttons, FINGER_COUNT, Finger, GloveSample, Orientation, WristPose, quantize_bend,
};
use serde::{Deserialize, Serialize};

pub use glove_data::random::SplitMix64;
pub use glove_data::script::{Script, ScriptParseError};
use std::f64::consts::TAU;

/// What a synthetic glove mimics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SyntheticMotion {
    /// Index and middle fingers alternate like two legs walking.
    FingerWalk,
    /// The wrist bounces up and down (a hop); the fingers stay still.
    Hop,
}

/// Settings of a [`SyntheticGlove`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SyntheticSettings {
    /// What it mimics.
    pub motion: SyntheticMotion,
    /// Cycles per second over time (a gait cycle: each finger swings once). 0 stops.
    pub cadence: Script,
    /// Peak-to-peak bend of the walking fingers, 0..=1.
    pub amplitude: f64,
    /// Mean bend of the walking fingers, 0..=1.
    pub center: f64,
    /// Standard deviation of bend noise, normalized units.
    pub noise: f64,
    /// Quantize bends to 6 bits as the P5 does.
    pub quantize: bool,
    /// Peak hop height of the wrist, metres (for [`SyntheticMotion::Hop`]).
    pub hop_height: f64,
    /// Wrist yaw over time, degrees.
    pub yaw: Script,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Random seed.
    pub seed: u64,
}

impl SyntheticSettings {
    /// The default finger walk at a constant `hz` cycles per second.
    pub fn walking_at(hz: f64) -> Self {
        SyntheticSettings {
            cadence: Script::constant(hz),
            ..Default::default()
        }
    }
}

impl Default for SyntheticSettings {
    fn default() -> Self {
        SyntheticSettings {
            motion: SyntheticMotion::FingerWalk,
            cadence: Script::constant(1.0),
            amplitude: 0.6,
            center: 0.45,
            noise: 0.01,
            quantize: true,
            hop_height: 0.08,
            yaw: Script::constant(0.0),
            rate_hz: 60.0,
            seed: 1,
        }
    }
}

/// Wrist height of the synthetic glove at rest, metres.
pub const SYNTHETIC_WRIST_HEIGHT: f32 = 0.0;
/// Distance of the synthetic glove from the tracker, metres.
pub const SYNTHETIC_WRIST_DEPTH: f32 = 0.35;

/// Generates the samples of a hand mimicking a walk or a hop at a scripted tempo.
///
/// The index finger leads: at phase 0 it is fully extended (its leg swung forward) and the middle finger fully
/// bent; half a cycle later they have swapped.
#[derive(Clone, Debug)]
pub struct SyntheticGlove {
    settings: SyntheticSettings,
    rng: SplitMix64,
    time: f64,
    phase: f64,
}

impl SyntheticGlove {
    /// A glove at time 0, phase 0.
    pub fn new(settings: SyntheticSettings) -> Self {
        let rng = SplitMix64::new(settings.seed);
        SyntheticGlove {
            settings,
            rng,
            time: 0.0,
            phase: 0.0,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &SyntheticSettings {
        &self.settings
    }

    /// Current time, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Current phase, cycles (fractional part is the position in the cycle).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Advance by one sample interval and return the new sample.
    pub fn next_sample(&mut self) -> GloveSample {
        let dt = 1.0 / self.settings.rate_hz.max(1.0);
        self.advance(dt)
    }

    /// Advance by `dt` seconds and return the sample at the new time.
    pub fn advance(&mut self, dt: f64) -> GloveSample {
        let dt = dt.max(0.0);
        // Trapezoidal integration of the cadence keeps ramps exact.
        let c0 = self.settings.cadence.value_at(self.time).max(0.0);
        let c1 = self.settings.cadence.value_at(self.time + dt).max(0.0);
        self.phase += 0.5 * (c0 + c1) * dt;
        self.time += dt;
        self.sample()
    }

    /// The sample at the current time and phase.
    pub fn sample(&mut self) -> GloveSample {
        let s = &self.settings;
        let angle = TAU * self.phase;
        let mut bends = [0.5f64, 0.8, 0.8, 0.8, 0.8];
        let mut y = f64::from(SYNTHETIC_WRIST_HEIGHT);
        match s.motion {
            SyntheticMotion::FingerWalk => {
                // Bend falls as the leg swings forward: index extended at phase 0.
                bends[Finger::Index.index()] = s.center - 0.5 * s.amplitude * angle.cos();
                bends[Finger::Middle.index()] = s.center + 0.5 * s.amplitude * angle.cos();
            }
            SyntheticMotion::Hop => {
                bends[Finger::Index.index()] = s.center;
                bends[Finger::Middle.index()] = s.center;
                y += s.hop_height * 0.5 * (1.0 - angle.cos());
            }
        }
        let noise = s.noise;
        let mut out = [0f32; FINGER_COUNT];
        for (o, b) in out.iter_mut().zip(bends) {
            let v = (b + noise * self.rng.normal()).clamp(0.0, 1.0);
            *o = if s.quantize {
                f32::from(quantize_bend(v as f32)) / 63.0
            } else {
                v as f32
            };
        }
        let mut sample = GloveSample::from_bends(self.time, out);
        sample.wrist = Some(WristPose {
            position: [0.0, y as f32, SYNTHETIC_WRIST_DEPTH],
            orientation: Some(Orientation {
                yaw: s.yaw.value_at(self.time) as f32,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        sample.leds_seen = 0b0011_1000;
        sample
    }

    /// `seconds` of samples at the configured rate, starting after the current time.
    pub fn take_seconds(&mut self, seconds: f64) -> Vec<GloveSample> {
        let n = (seconds * self.settings.rate_hz).round().max(0.0) as usize;
        (0..n).map(|_| self.next_sample()).collect()
    }
}

/// The keys and mouse motion of one frame, for a [`VirtualGlove`]. Engine-neutral: the Bevy plugin fills it
/// from `ButtonInput<KeyCode>` and mouse motion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VirtualGloveInput {
    /// The "index finger" key is held (default J): bends the index finger.
    pub index: bool,
    /// The "middle finger" key is held (default K): bends the middle finger.
    pub middle: bool,
    /// The "hop" key is held (default Space): raises the wrist.
    pub hop: bool,
    /// The "button" key is held (default F): glove button A.
    pub button: bool,
    /// Horizontal mouse motion this frame, pixels (right positive).
    pub mouse_dx: f32,
}

/// Settings of a [`VirtualGlove`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct VirtualGloveSettings {
    /// Bend of a finger whose key is up.
    pub relaxed: f32,
    /// Bend of a finger whose key is held.
    pub pressed: f32,
    /// Time constant of a finger moving toward its target, seconds.
    pub finger_time_constant: f32,
    /// Wrist height while the hop key is held, metres.
    pub hop_height: f32,
    /// Yaw per pixel of mouse motion, degrees (mouse right turns right, i.e. negative yaw).
    pub yaw_per_pixel: f32,
}

impl Default for VirtualGloveSettings {
    fn default() -> Self {
        VirtualGloveSettings {
            relaxed: 0.2,
            pressed: 0.85,
            finger_time_constant: 0.08,
            hop_height: 0.08,
            yaw_per_pixel: 0.15,
        }
    }
}

/// A glove made of keys: alternate the index and middle keys to walk the two fingers, move the mouse sideways
/// to turn the wrist, hold the hop key to raise the hand, and a key for button A.
#[derive(Clone, Debug)]
pub struct VirtualGlove {
    settings: VirtualGloveSettings,
    time: f64,
    bends: [f32; FINGER_COUNT],
    height: f32,
    yaw: f32,
}

impl VirtualGlove {
    /// A glove at rest.
    pub fn new(settings: VirtualGloveSettings) -> Self {
        let mut bends = [0.5, 0.8, 0.8, 0.8, 0.8];
        bends[Finger::Index.index()] = settings.relaxed;
        bends[Finger::Middle.index()] = settings.relaxed;
        VirtualGlove {
            settings,
            time: 0.0,
            bends,
            height: SYNTHETIC_WRIST_HEIGHT,
            yaw: 0.0,
        }
    }

    /// Advance by `dt` seconds with this frame's input; returns the new sample.
    pub fn update(&mut self, dt: f64, input: VirtualGloveInput) -> GloveSample {
        let s = self.settings;
        let dt = dt.max(0.0);
        self.time += dt;
        let k = 1.0 - (-(dt as f32) / s.finger_time_constant.max(1e-3)).exp();
        let target = |held: bool| if held { s.pressed } else { s.relaxed };
        for (finger, held) in [(Finger::Index, input.index), (Finger::Middle, input.middle)] {
            let b = &mut self.bends[finger.index()];
            *b += (target(held) - *b) * k;
        }
        let h_target = if input.hop {
            s.hop_height
        } else {
            SYNTHETIC_WRIST_HEIGHT
        };
        self.height += (h_target - self.height) * k;
        if input.mouse_dx.is_finite() {
            self.yaw =
                crate::angle::wrap_degrees(f64::from(self.yaw - input.mouse_dx * s.yaw_per_pixel))
                    as f32;
        }
        let mut sample = GloveSample::from_bends(self.time, self.bends);
        sample.wrist = Some(WristPose {
            position: [0.0, self.height, SYNTHETIC_WRIST_DEPTH],
            orientation: Some(Orientation {
                yaw: self.yaw,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        if input.button {
            sample.buttons = Buttons(Buttons::A);
        }
        sample
    }
}

impl Default for VirtualGlove {
    fn default() -> Self {
        VirtualGlove::new(VirtualGloveSettings::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_and_interpolate() {
        let s = Script::parse("0:1.5, 10:3").unwrap();
        assert_eq!(s.value_at(-1.0), 1.5);
        assert_eq!(s.value_at(5.0), 2.25);
        assert_eq!(s.value_at(20.0), 3.0);
        assert!(
            Script::parse("1:2,0:3")
                .unwrap_err()
                .to_string()
                .contains("does not come after")
        );
        assert!(Script::parse("abc").is_err());
        assert!(Script::parse("").is_err());
    }

    /// Count upward crossings of the middle value by the index finger.
    fn cycles(samples: &[GloveSample]) -> usize {
        let i = Finger::Index.index();
        samples
            .windows(2)
            .filter(|w| w[0].bends[i] < 0.45 && w[1].bends[i] >= 0.45)
            .count()
    }

    #[test]
    fn finger_walk_has_the_scripted_cadence() {
        let mut g = SyntheticGlove::new(SyntheticSettings {
            cadence: Script::constant(2.0),
            noise: 0.0,
            ..Default::default()
        });
        let s = g.take_seconds(10.0);
        assert_eq!(s.len(), 600);
        assert_eq!(cycles(&s), 20);
        // Index and middle alternate.
        let (i, m) = (Finger::Index.index(), Finger::Middle.index());
        let corr: f32 = s
            .iter()
            .map(|x| (x.bends[i] - 0.45) * (x.bends[m] - 0.45))
            .sum();
        assert!(corr < 0.0);
        assert!(s.iter().all(|x| x.raw_bends.iter().all(|b| *b <= 63)));
        assert!(
            s.iter()
                .all(|x| (x.bends[i] * 63.0 - f32::from(x.raw_bends[i])).abs() < 1e-4)
        );
    }

    #[test]
    fn tempo_ramps_and_seeds_repeat() {
        let settings = SyntheticSettings {
            cadence: Script::parse("0:1,10:3").unwrap(),
            ..Default::default()
        };
        let a = SyntheticGlove::new(settings.clone()).take_seconds(10.0);
        let b = SyntheticGlove::new(settings).take_seconds(10.0);
        assert_eq!(a, b);
        // Integral of the ramp: (1 + 3) / 2 * 10 = 20 cycles.
        let mut g = SyntheticGlove::new(SyntheticSettings {
            cadence: Script::parse("0:1,10:3").unwrap(),
            ..Default::default()
        });
        g.take_seconds(10.0);
        assert!((g.phase() - 20.0).abs() < 1e-6);
    }

    #[test]
    fn hop_moves_the_wrist() {
        let mut g = SyntheticGlove::new(SyntheticSettings {
            motion: SyntheticMotion::Hop,
            ..Default::default()
        });
        let ys: Vec<f32> = g
            .take_seconds(2.0)
            .iter()
            .map(|s| s.wrist.unwrap().position[1])
            .collect();
        let max = ys.iter().cloned().fold(f32::MIN, f32::max);
        assert!((max - 0.08).abs() < 0.002, "{max}");
    }

    #[test]
    fn virtual_glove_walks_turns_and_presses() {
        let mut v = VirtualGlove::default();
        let idle = v.update(0.5, VirtualGloveInput::default());
        let held = v.update(
            0.5,
            VirtualGloveInput {
                index: true,
                button: true,
                mouse_dx: 100.0,
                ..Default::default()
            },
        );
        assert!(held.bend(Finger::Index) > 0.8 && idle.bend(Finger::Index) < 0.25);
        assert!(held.bend(Finger::Middle) < 0.25);
        assert!(held.buttons.pressed(Buttons::A));
        assert!((held.wrist.unwrap().orientation.unwrap().yaw + 15.0).abs() < 1e-3);
        let hop = v.update(
            0.5,
            VirtualGloveInput {
                hop: true,
                ..Default::default()
            },
        );
        assert!(hop.wrist.unwrap().position[1] > 0.07);
    }
}
