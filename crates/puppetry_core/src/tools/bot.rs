//! A simulated player's calibration of a character: its mimicry of each clip (fingers for a gait, the hand
//! for a hop) and the profile calibrated from it. The games' glove bot and the demos' bot play these.

use crate::Profile;
use crate::blend::BlendRole;
use crate::skeleton::Clip;
use glove_data::Recording;
use std::sync::Arc;

/// Each clip's analysis, how many of the clips are gaits, and the longest gait's stride (a simulated player
/// mimics a shorter stride beside it with a narrower swing).
fn analysed(
    clips: &[(Arc<Clip>, BlendRole)],
) -> Result<(Vec<crate::analysis::ClipAnalysis>, usize, f64), String> {
    let analyses = clips
        .iter()
        .map(|(c, _)| {
            crate::analysis::analyse_clip(c, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let strides: Vec<f64> = clips
        .iter()
        .zip(&analyses)
        .filter(|((_, role), _)| *role == BlendRole::Gait)
        .map(|(_, a)| a.stride_length)
        .collect();
    let longest = strides.iter().copied().fold(0.0, f64::max);
    Ok((analyses, strides.len(), longest))
}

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
    let (analyses, gaits, longest) = analysed(clips)?;
    clips
        .iter()
        .zip(&analyses)
        .enumerate()
        .map(|(i, ((clip, role), analysis))| {
            let hop = *role == BlendRole::Hop;
            let gain = if hop || gaits < 2 {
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

/// A realistic player's profile ([`crate::tools::player`], not the mimic synthesizer): every clip calibrated
/// from the player's take of it (a gait with two fingers, a hop with the wrist; with several gaits a shorter
/// stride is mimicked with a narrower swing about the same middle, [`crate::tools::mimic::gain_for_stride`]
/// relative to the longest), and another take of the walk (its own seed, `extra_lag` later), which is what the
/// player then plays: the profile is never judged on the take it was fitted to.
///
/// # Errors
/// When a clip cannot be analysed, played or calibrated.
pub fn player_profile(
    all: &[(Arc<Clip>, BlendRole)],
    player: &crate::tools::player::PlayerSettings,
    play_seed: u64,
    extra_lag: f64,
) -> Result<(Profile, Recording), String> {
    let (analyses, gaits, longest) = analysed(all)?;
    let settings_for = |i: usize, seed: u64| {
        let (role, analysis) = (all[i].1, &analyses[i]);
        let mut s = crate::tools::player::PlayerSettings {
            wrist: role == BlendRole::Hop,
            seed,
            ..player.clone()
        };
        if role == BlendRole::Gait && gaits > 1 {
            let scale = crate::tools::mimic::gain_for_stride(analysis.stride_length, longest)
                / crate::tools::mimic::gain_for_stride(longest, longest);
            for r in &mut s.ranges {
                let (mid, half) = ((r.0 + r.1) / 2.0, (r.1 - r.0) / 2.0 * scale);
                *r = (mid - half, mid + half);
            }
        }
        s
    };
    let calibrations = all
        .iter()
        .zip(&analyses)
        .enumerate()
        .map(|(i, ((clip, _), analysis))| {
            let take = crate::tools::player::play(
                clip,
                analysis,
                &settings_for(i, player.seed + i as u64),
            )?;
            crate::calibrate(clip, &take.recording, &Default::default()).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (walk, _) = all.first().ok_or("no clip to play")?;
    let mut again = settings_for(0, play_seed);
    again.lag += extra_lag;
    let take = crate::tools::player::play(walk, &analyses[0], &again)?;
    Ok((Profile::new(None, calibrations), take.recording))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_realistic_players_profile_calibrates_and_plays_another_take() {
        let clip = crate::tools::author::biped_walk(60.0);
        let all = vec![(Arc::new(clip), BlendRole::Gait)];
        let player = crate::tools::player::PlayerSettings {
            seconds: 12.0,
            ..Default::default()
        };
        let (profile, take) = player_profile(&all, &player, 99, 0.03).unwrap();
        assert_eq!(profile.calibrations.len(), 1);
        assert!(take.duration() > 10.0);
        let (again, take2) = player_profile(&all, &player, 99, 0.03).unwrap();
        assert_eq!(take, take2, "deterministic for its seeds");
        assert_eq!(
            profile.calibrations[0].clip_period,
            again.calibrations[0].clip_period
        );
        let (_, other) = player_profile(&all, &player, 100, 0.03).unwrap();
        assert_ne!(take, other, "another seed is another take");
    }
}
