//! The device-neutral glove sample every source produces.

use serde::{Deserialize, Serialize};

/// Number of fingers a glove reports.
pub const FINGER_COUNT: usize = 5;

/// Largest raw bend value (the P5's 6-bit converter): 0 is a straight finger, 63 fully bent.
pub const RAW_BEND_MAX: u8 = 63;

/// A finger, in the order of the recording format's columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum Finger {
    /// The thumb.
    Thumb,
    /// The index finger.
    Index,
    /// The middle finger.
    Middle,
    /// The ring finger.
    Ring,
    /// The little finger.
    Pinky,
}

impl Finger {
    /// All fingers, in sample order.
    pub const ALL: [Finger; FINGER_COUNT] = [
        Finger::Thumb,
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Pinky,
    ];

    /// Position of this finger in [`GloveSample::raw_bends`] and [`GloveSample::bends`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name, as used in recording headers.
    pub const fn name(self) -> &'static str {
        match self {
            Finger::Thumb => "thumb",
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Pinky => "pinky",
        }
    }

    /// The finger with the given lower-case name.
    pub fn from_name(name: &str) -> Option<Finger> {
        Finger::ALL.into_iter().find(|f| f.name() == name)
    }
}

impl std::fmt::Display for Finger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which hand a glove is worn on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum Hand {
    /// Right hand (the P5's glove type 0).
    #[default]
    Right,
    /// Left hand (the P5's glove type 1).
    Left,
}

/// Glove buttons as a bit mask (P5: A = 1, B = 2, C = 4, D = 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct Buttons(pub u8);

impl Buttons {
    /// Button A.
    pub const A: u8 = 1;
    /// Button B.
    pub const B: u8 = 2;
    /// Button C.
    pub const C: u8 = 4;
    /// The fourth ("D") button.
    pub const D: u8 = 8;

    /// Whether every bit of `mask` is pressed.
    pub const fn pressed(self, mask: u8) -> bool {
        self.0 & mask == mask && mask != 0
    }

    /// Bits pressed in `self` but not in `previous`.
    pub const fn just_pressed(self, previous: Buttons) -> Buttons {
        Buttons(self.0 & !previous.0)
    }

    /// Bits pressed in `previous` but not in `self`.
    pub const fn just_released(self, previous: Buttons) -> Buttons {
        Buttons(previous.0 & !self.0)
    }
}

/// Wrist orientation in degrees: yaw about the vertical axis, pitch about the lateral axis, roll about the
/// forearm axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct Orientation {
    /// Rotation about the vertical axis, degrees, positive turns left (counter-clockwise seen from above).
    pub yaw: f32,
    /// Rotation about the lateral axis, degrees, positive raises the fingers.
    pub pitch: f32,
    /// Rotation about the forearm axis, degrees.
    pub roll: f32,
}

/// Wrist pose in the tracker's frame: metres, x right, y up, z toward the user.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct WristPose {
    /// Wrist position, metres.
    pub position: [f32; 3],
    /// Orientation when enough LEDs were seen to estimate it; `None` otherwise.
    pub orientation: Option<Orientation>,
}

/// One reading of a glove, whatever its source.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub struct GloveSample {
    /// Seconds on the source's clock (monotonic within one source).
    pub time: f64,
    /// Which hand.
    pub hand: Hand,
    /// Raw bends 0..=63 in [`Finger`] order; 0 straight, 63 fully bent.
    pub raw_bends: [u8; FINGER_COUNT],
    /// Bends normalized to 0..=1 (raw / 63, or through a per-user bend range such as `glove_device::BendRange`).
    pub bends: [f32; FINGER_COUNT],
    /// Wrist pose, `None` when the glove's wrist is not tracked (too few LEDs seen, or a source without one).
    pub wrist: Option<WristPose>,
    /// Buttons held.
    pub buttons: Buttons,
    /// Bit mask of the tracking LEDs (0..=7) seen in this report.
    pub leds_seen: u8,
    /// A thumb joystick's deflection `[x, y]`, each -1..=1 (x positive to the right, y positive forward), on
    /// gloves that have one (LucidGloves and other OpenGloves devices); `None` otherwise. A glove without a
    /// tracked wrist steers with it.
    #[serde(default)]
    pub joystick: Option<[f32; 2]>,
}

impl GloveSample {
    /// A sample at `time` with the given raw bends, normalized by `raw / 63`, and nothing else tracked.
    pub fn from_raw_bends(time: f64, raw_bends: [u8; FINGER_COUNT]) -> Self {
        let mut sample = GloveSample {
            time,
            raw_bends: raw_bends.map(|b| b.min(RAW_BEND_MAX)),
            ..Default::default()
        };
        sample.bends = sample
            .raw_bends
            .map(|b| f32::from(b) / f32::from(RAW_BEND_MAX));
        sample
    }

    /// A sample at `time` with normalized bends (clamped to 0..=1), raw bends quantized to 0..=63.
    pub fn from_bends(time: f64, bends: [f32; FINGER_COUNT]) -> Self {
        let bends = bends.map(|b| {
            if b.is_finite() {
                b.clamp(0.0, 1.0)
            } else {
                0.0
            }
        });
        GloveSample {
            time,
            raw_bends: bends.map(quantize_bend),
            bends,
            ..Default::default()
        }
    }

    /// The normalized bend of one finger.
    pub fn bend(&self, finger: Finger) -> f32 {
        self.bends[finger.index()]
    }

    /// Whether the wrist position is tracked.
    pub fn wrist_tracked(&self) -> bool {
        self.wrist.is_some()
    }

    /// The joystick's x deflection (-1 left .. 1 right), 0 without a joystick.
    pub fn joystick_x(&self) -> f32 {
        self.joystick.map_or(0.0, |j| j[0])
    }
}

/// Quantize a normalized bend (0..=1) to the 6-bit raw scale, as the P5 would report it.
pub fn quantize_bend(bend: f32) -> u8 {
    if !bend.is_finite() {
        return 0;
    }
    (bend.clamp(0.0, 1.0) * f32::from(RAW_BEND_MAX)).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buttons_edges() {
        let before = Buttons(Buttons::A | Buttons::C);
        let now = Buttons(Buttons::B | Buttons::C);
        assert_eq!(now.just_pressed(before), Buttons(Buttons::B));
        assert_eq!(now.just_released(before), Buttons(Buttons::A));
        assert!(now.pressed(Buttons::C));
        assert!(!now.pressed(Buttons::A));
        assert!(!now.pressed(0));
    }

    #[test]
    fn bends_quantize_and_clamp() {
        let s = GloveSample::from_bends(0.0, [0.0, 0.5, 1.0, 2.0, f32::NAN]);
        assert_eq!(s.raw_bends, [0, 32, 63, 63, 0]);
        assert_eq!(s.bends[3], 1.0);
        assert_eq!(s.bends[4], 0.0);
        let r = GloveSample::from_raw_bends(1.0, [0, 63, 70, 21, 42]);
        assert_eq!(r.raw_bends[2], 63);
        assert!((r.bend(Finger::Ring) - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn finger_names_round_trip() {
        for f in Finger::ALL {
            assert_eq!(Finger::from_name(f.name()), Some(f));
        }
        assert_eq!(Finger::from_name("toe"), None);
    }
}
