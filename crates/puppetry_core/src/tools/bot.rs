//! A simulated player's calibration of a character: its mimicry of each clip (fingers for a gait, the hand
//! for a hop) and the profile calibrated from it. The games' glove bot and the demos' bot play these.

use crate::Profile;
use crate::blend::BlendRole;
use crate::skeleton::Clip;
use glove_data::Recording;
use std::sync::Arc;

/// A simulated player's mimicry of each of a character's clips, in order: a gait with the fingers (with
/// several gaits, a longer stride with a wider swing, [`crate::tools::mimic::gain_for_stride`], as a player
/// mimics a run beside a walk; a lone gait with `base`'s swing), a hop with the hand bouncing. Clip `i` is
/// mimicked with `base` and the seed `seed_of(i)`.
///
/// # Errors
/// When a clip cannot be analysed or mimicked.
pub fn mimic_clips(
    clips: &[(Arc<Clip>, BlendRole)],
    base: &crate::tools::mimic::MimicSettings,
    seed_of: impl Fn(usize) -> u64,
) -> Result<Vec<Recording>, String> {
    let analyses = clips
        .iter()
        .map(|(c, _)| {
            crate::analysis::analyse_clip(c, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let gait_strides: Vec<f64> = clips
        .iter()
        .zip(&analyses)
        .filter(|((_, role), _)| *role == BlendRole::Gait)
        .map(|(_, a)| a.stride_length)
        .collect();
    let longest = gait_strides.iter().cloned().fold(0.0, f64::max);
    clips
        .iter()
        .zip(&analyses)
        .enumerate()
        .map(|(i, ((clip, role), analysis))| {
            let hop = *role == BlendRole::Hop;
            let gain = if hop || gait_strides.len() < 2 {
                base.gain
            } else {
                crate::tools::mimic::gain_for_stride(analysis.stride_length, longest)
            };
            let settings = crate::tools::mimic::MimicSettings {
                wrist: hop,
                gain,
                seed: seed_of(i),
                ..base.clone()
            };
            crate::tools::mimic::synthesize_mimic(clip, analysis, &settings)
        })
        .collect()
}

/// The glove bot's profile: every clip of a character (the walk first, then the clips blended with it)
/// calibrated from its own 16 s mimicry
/// ([`mimic_clips`]; the walk's with seed `seed`, the others with the seeds after it), and the walk's
/// mimicry, which the bot plays.
///
/// # Errors
/// When a clip cannot be mimicked or calibrated.
pub fn bot_profile(
    all: &[(Arc<Clip>, BlendRole)],
    seed: u64,
) -> Result<(Profile, Recording), String> {
    let base = crate::tools::mimic::MimicSettings {
        seconds: 16.0,
        ..Default::default()
    };
    let mimicry = mimic_clips(all, &base, |i| seed + i as u64)?;
    let calibrations = all
        .iter()
        .zip(&mimicry)
        .map(|((clip, _), rec)| {
            crate::calibrate(clip, rec, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let walk = mimicry.into_iter().next().ok_or("no clip to mimic")?;
    Ok((Profile::new(None, calibrations), walk))
}
