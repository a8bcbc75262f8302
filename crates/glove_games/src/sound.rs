//! The games' sounds: footsteps when the character's feet touch down, a bump at each counted collision, a
//! chime at the goal or a hit, and beeps counting down to a recording or a keyboard trial.
//!
//! Two halves. [`SoundCue`]s are found in every build (headless too, where tests check them): [`SoundCuePlugin`]
//! writes one when a foot comes down, the collision count rises, a trial ends well, or a countdown passes a
//! second. The sounds themselves are the project's own, synthesized at start-up ([`synthesize`], plain
//! samples, tested without an audio device); with the `audio` feature (ALSA headers on Linux) `SoundPlugin`
//! plays each cue through Bevy's audio.

use crate::character::CharacterModel;
use crate::controls::Countdown;
use crate::game::{GameSystems, PlayerCharacter, Trial, TrialFinished, TrialPhase};
use crate::setup::PlayerSetup;
use bevy::prelude::*;
use puppetry::StageStep;
use puppetry::prelude::*;

/// Samples per second of the synthesized sounds.
pub const SAMPLE_RATE: u32 = 44_100;

/// Something the player should hear.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub enum SoundCue {
    /// A foot touched the ground; `speed` is the character's, m/s (faster steps sound harder).
    Footstep {
        /// The character's speed, m/s.
        speed: f32,
    },
    /// A collision was counted.
    Bump,
    /// The goal was reached or the target hit.
    Chime,
    /// A second of a countdown; `last` is the start itself (recording begins, the trial runs).
    Beep {
        /// The countdown's end.
        last: bool,
    },
}

/// The mono samples of a cue's sound, at [`SAMPLE_RATE`], within -1..1.
pub fn synthesize(cue: SoundCue) -> Vec<f32> {
    let n = |seconds: f32| (seconds * SAMPLE_RATE as f32) as usize;
    let t = |i: usize| i as f32 / SAMPLE_RATE as f32;
    let tau = std::f32::consts::TAU;
    let mut noise = glove_device::random::SplitMix64::new(7);
    match cue {
        SoundCue::Footstep { speed } => {
            // A soft thud and a scuff: low sine and noise, both dying in 60 ms; louder when running.
            let gain = (0.25 + 0.12 * speed).clamp(0.2, 0.6);
            let mut low = 0.0f32;
            (0..n(0.07))
                .map(|i| {
                    let env = (-t(i) / 0.018).exp();
                    let white = noise.uniform() as f32 * 2.0 - 1.0;
                    low += 0.25 * (white - low);
                    gain * env * (0.6 * (tau * 110.0 * t(i)).sin() + 0.5 * low)
                })
                .collect()
        }
        SoundCue::Bump => (0..n(0.18))
            .map(|i| {
                let env = (-t(i) / 0.05).exp();
                let pitch = 70.0 + 50.0 * (-t(i) / 0.03).exp();
                0.7 * env * (tau * pitch * t(i)).sin()
            })
            .collect(),
        SoundCue::Chime => (0..n(1.2))
            .map(|i| {
                let x = t(i);
                let attack = (x / 0.005).min(1.0);
                let partial = |f: f32, d: f32| (tau * f * x).sin() * (-x / d).exp();
                0.35 * attack
                    * (partial(880.0, 0.5)
                        + 0.6 * partial(1318.5, 0.35)
                        + 0.3 * partial(1760.0, 0.2))
            })
            .collect(),
        SoundCue::Beep { last } => {
            let (f, d) = if last { (1320.0, 0.25) } else { (880.0, 0.09) };
            (0..n(d))
                .map(|i| {
                    // 5 ms fades so the beep does not click.
                    let edge = (t(i) / 0.005).min((d - t(i)) / 0.005).clamp(0.0, 1.0);
                    0.4 * edge * (tau * f * t(i)).sin()
                })
                .collect()
        }
    }
}

/// Finds the [`SoundCue`]s (every build; `SoundPlugin`, with the `audio` feature, plays them).
pub struct SoundCuePlugin;

impl Plugin for SoundCuePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<SoundCue>().add_systems(
            Update,
            (footstep_cues, trial_cues, countdown_cues)
                .chain()
                .after(GameSystems::Score),
        );
    }
}

/// A character's feet, and whether each is down.
#[derive(Component, Debug, Default)]
pub struct Feet {
    joints: Vec<(Entity, bool)>,
    /// The lowest each foot has been, metres (its contact height).
    lowest: Vec<f32>,
}

/// How far above its lowest a foot is still down, and how far it must rise to be up again, metres.
const DOWN: f32 = 0.025;
const UP: f32 = 0.06;

/// The joints of a skeleton that are feet: the two effectors lowest in the clip's mean pose.
fn foot_names(clip: &puppetry_core::Clip) -> Vec<String> {
    let body = puppetry_core::body::Body::find(clip);
    let global = clip.global_positions();
    let n = global.len().max(1) as f64;
    let mut effectors: Vec<(usize, f64)> = body
        .effectors
        .iter()
        .map(|&e| (e, global.iter().map(|f| f[e].y).sum::<f64>() / n))
        .collect();
    effectors.sort_by(|a, b| a.1.total_cmp(&b.1));
    effectors
        .iter()
        .take(2)
        .map(|(e, _)| clip.skeleton.joints[*e].name.clone())
        .collect()
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn footstep_cues(
    mut commands: Commands,
    setup: Res<PlayerSetup>,
    trial: Res<Trial>,
    characters: Query<&crate::game::CharacterMotion, With<PlayerCharacter>>,
    mut models: Query<(Entity, Option<&mut Feet>), With<CharacterModel>>,
    children: Query<&Children>,
    names: Query<&Name>,
    globals: Query<&GlobalTransform>,
    mut cues: MessageWriter<SoundCue>,
    mut names_cache: Local<Option<(String, Vec<String>)>>,
) {
    let speed = characters.iter().next().map_or(0.0, |m| m.speed);
    for (model, feet) in &mut models {
        let Some(mut feet) = feet else {
            // Find the feet once the model's joints are there (a glTF scene spawns a few frames late).
            if names_cache
                .as_ref()
                .is_none_or(|(c, _)| *c != setup.clip.name)
            {
                *names_cache = Some((setup.clip.name.clone(), foot_names(&setup.clip)));
            }
            let wanted: &[String] = names_cache.as_ref().map_or(&[], |(_, n)| n.as_slice());
            let found: Vec<Entity> = children
                .iter_descendants(model)
                .filter(|e| {
                    names
                        .get(*e)
                        .is_ok_and(|n| wanted.iter().any(|w| w == n.as_str()))
                })
                .take(2)
                .collect();
            if found.len() == wanted.len() && !found.is_empty() {
                commands.entity(model).insert(Feet {
                    lowest: vec![f32::MAX; found.len()],
                    joints: found.into_iter().map(|e| (e, true)).collect(),
                });
            }
            continue;
        };
        let feet = &mut *feet;
        for ((joint, down), lowest) in feet.joints.iter_mut().zip(feet.lowest.iter_mut()) {
            let Ok(tf) = globals.get(*joint) else {
                continue;
            };
            let y = tf.translation().y;
            *lowest = lowest.min(y);
            if !*down && y < *lowest + DOWN {
                *down = true;
                if trial.phase == TrialPhase::Running && speed > 0.1 {
                    cues.write(SoundCue::Footstep { speed });
                }
            } else if *down && y > *lowest + UP {
                *down = false;
            }
        }
    }
}

fn trial_cues(
    trial: Res<Trial>,
    mut finished: MessageReader<TrialFinished>,
    mut cues: MessageWriter<SoundCue>,
    mut counted: Local<u32>,
) {
    if trial.collisions > *counted {
        cues.write(SoundCue::Bump);
    }
    *counted = trial.collisions;
    for f in finished.read() {
        if f.0.reached_goal && f.0.hit != Some(false) {
            cues.write(SoundCue::Chime);
        }
    }
}

/// Beep each second of a calibration countdown or a keyboard trial's countdown, and higher at the start.
fn countdown_cues(
    setup: Res<PlayerSetup>,
    trial: Res<Trial>,
    countdown: Res<Countdown>,
    puppets: Query<&PuppetMode>,
    mut cues: MessageWriter<SoundCue>,
    mut last: Local<Option<i32>>,
) {
    // Seconds left, rounded up, of whichever countdown runs; 0 when it has just ended.
    let left = puppets
        .iter()
        .find_map(|m| match m {
            PuppetMode::Calibrating(s) => match s.step {
                StageStep::Countdown(l) => Some(l.max(0.0).ceil() as i32),
                StageStep::Recording(_) => Some(0),
                _ => None,
            },
            _ => None,
        })
        .or_else(|| {
            (!setup.mode.uses_glove() && setup.countdown > 0.0).then(|| match trial.phase {
                TrialPhase::Waiting => (setup.countdown - countdown.0).max(0.0).ceil() as i32,
                _ => 0,
            })
        });
    if let (Some(now), Some(before)) = (left, *last)
        && now < before
        && now <= 3
    {
        cues.write(SoundCue::Beep { last: now == 0 });
    }
    *last = left;
}

/// Plays the [`SoundCue`]s through Bevy's audio (feature `audio`): each cue's sound is synthesized once at
/// start-up into an asset, and each cue spawns a one-shot player of it.
#[cfg(feature = "audio")]
pub struct SoundPlugin;

#[cfg(feature = "audio")]
mod playback {
    use super::{SAMPLE_RATE, SoundCue, synthesize};
    use bevy::audio::{AddAudioSource, Decodable, Source};
    use bevy::prelude::*;
    use std::num::NonZero;
    use std::sync::Arc;

    /// A synthesized sound.
    #[derive(Asset, TypePath, Clone)]
    pub struct Tone(Arc<[f32]>);

    /// Plays a [`Tone`] once.
    pub struct ToneDecoder {
        samples: Arc<[f32]>,
        at: usize,
    }

    impl Iterator for ToneDecoder {
        type Item = f32;
        fn next(&mut self) -> Option<f32> {
            let s = self.samples.get(self.at).copied();
            self.at += 1;
            s
        }
    }

    impl Source for ToneDecoder {
        fn current_span_len(&self) -> Option<usize> {
            Some(self.samples.len().saturating_sub(self.at))
        }
        fn channels(&self) -> NonZero<u16> {
            NonZero::new(1).expect("one channel")
        }
        fn sample_rate(&self) -> NonZero<u32> {
            NonZero::new(SAMPLE_RATE).expect("a rate")
        }
        fn total_duration(&self) -> Option<std::time::Duration> {
            Some(std::time::Duration::from_secs_f64(
                self.samples.len() as f64 / f64::from(SAMPLE_RATE),
            ))
        }
    }

    impl Decodable for Tone {
        type Decoder = ToneDecoder;
        fn decoder(&self) -> ToneDecoder {
            ToneDecoder {
                samples: self.0.clone(),
                at: 0,
            }
        }
    }

    /// The sounds, made at start-up.
    #[derive(Resource)]
    struct Sounds {
        step_soft: Handle<Tone>,
        step_hard: Handle<Tone>,
        bump: Handle<Tone>,
        chime: Handle<Tone>,
        beep: Handle<Tone>,
        go: Handle<Tone>,
    }

    impl Plugin for super::SoundPlugin {
        fn build(&self, app: &mut App) {
            app.add_audio_source::<Tone>()
                .add_systems(Startup, make_sounds)
                .add_systems(PostUpdate, play_cues);
        }
    }

    fn make_sounds(mut commands: Commands, mut tones: ResMut<Assets<Tone>>) {
        let mut add = |cue| tones.add(Tone(synthesize(cue).into()));
        commands.insert_resource(Sounds {
            step_soft: add(SoundCue::Footstep { speed: 1.0 }),
            step_hard: add(SoundCue::Footstep { speed: 3.0 }),
            bump: add(SoundCue::Bump),
            chime: add(SoundCue::Chime),
            beep: add(SoundCue::Beep { last: false }),
            go: add(SoundCue::Beep { last: true }),
        });
    }

    fn play_cues(
        mut commands: Commands,
        sounds: Option<Res<Sounds>>,
        mut cues: MessageReader<SoundCue>,
    ) {
        let Some(sounds) = sounds else { return };
        for cue in cues.read() {
            let handle = match cue {
                SoundCue::Footstep { speed } if *speed > 2.0 => &sounds.step_hard,
                SoundCue::Footstep { .. } => &sounds.step_soft,
                SoundCue::Bump => &sounds.bump,
                SoundCue::Chime => &sounds.chime,
                SoundCue::Beep { last: false } => &sounds.beep,
                SoundCue::Beep { last: true } => &sounds.go,
            };
            commands.spawn((
                AudioPlayer::<Tone>(handle.clone()),
                PlaybackSettings::DESPAWN,
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sound_is_short_finite_and_within_range() {
        for cue in [
            SoundCue::Footstep { speed: 1.0 },
            SoundCue::Footstep { speed: 4.0 },
            SoundCue::Bump,
            SoundCue::Chime,
            SoundCue::Beep { last: false },
            SoundCue::Beep { last: true },
        ] {
            let s = synthesize(cue);
            let seconds = s.len() as f32 / SAMPLE_RATE as f32;
            assert!((0.05..1.5).contains(&seconds), "{cue:?}: {seconds} s");
            let peak = s.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            assert!(s.iter().all(|x| x.is_finite()), "{cue:?}");
            assert!(peak > 0.05 && peak <= 1.0, "{cue:?}: peak {peak}");
            // It fades out: the last millisecond is quiet.
            let tail = &s[s.len() - (SAMPLE_RATE as usize / 1000)..];
            let tail_peak = tail.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            assert!(
                tail_peak < 0.25 * peak,
                "{cue:?}: ends with a click ({tail_peak})"
            );
        }
        let soft = synthesize(SoundCue::Footstep { speed: 0.5 });
        let hard = synthesize(SoundCue::Footstep { speed: 3.0 });
        let energy = |s: &[f32]| s.iter().map(|x| x * x).sum::<f32>();
        assert!(energy(&hard) > energy(&soft), "running steps sound harder");
    }
}
