//! The bots: a simulated glove player (its mimicry of each clip, its profile, and how it steers the
//! [`glove_input::BotGloveSource`] with its wrist and hand) and the keyboard bot, both following the level's
//! `bot_path`. For tests, benchmarks, demos and rehearsing an evaluation session.

use crate::game::ActiveLevel;
use crate::game::{
    CharacterMotion, PlayerCharacter, Trial, TrialPhase, heading_vector, wrap_radians,
};
use crate::hop::HopProgress;
use crate::keyboard::KeyState;
use crate::level::{GameKind, Level};
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;
use glove_device::{Buttons, Orientation, WristPose};
use glove_input::BotGloveSource;

/// The bots' progress along the level's `bot_path`.
#[derive(Component, Debug, Default, Clone, Copy)]
pub struct BotNav {
    /// Index of the waypoint it heads for.
    pub next: usize,
    /// Seconds left of the current hop.
    pub hop_left: f32,
    /// Index of the hop obstacle it last hopped for.
    pub hopped_for: Option<usize>,
    /// It has reached the end of its path (it stays there).
    pub arrived: bool,
    /// Where it was last frame (to notice it is stuck against something).
    pub last_position: Vec2,
}

/// Where the bot heads: the heading error to its waypoint (radians) and whether it is at the end of its path.
pub fn steer(level: &Level, nav: &mut BotNav, position: Vec2, heading: f32) -> (f32, bool) {
    let path = &level.bot_path;
    let p = |i: usize| Vec2::new(path[i].0, path[i].1);
    while nav.next + 1 < path.len() && position.distance(p(nav.next)) < 0.9 {
        nav.next += 1;
    }
    let last = nav.next + 1 == path.len();
    let target = p(nav.next);
    let radius = match (level.game, level.fire_zone) {
        (GameKind::Zigzag, Some(zone)) => 0.5 * zone.radius,
        _ => 0.35,
    };
    nav.arrived |= last && position.distance(target) < radius;
    let done = nav.arrived;
    let aim = if done && level.game == GameKind::Zigzag {
        level
            .target
            .map_or(target, |t| Vec2::new(t.position.0, t.position.1))
    } else {
        target
    };
    let d = aim - position;
    let desired = d.x.atan2(d.y);
    (wrap_radians(desired - heading), done)
}

/// Whether a bot should have its hand (or the hop key) up: the next hop obstacle ahead is within `lead`.
pub(crate) fn want_hop(
    level: &Level,
    progress: &HopProgress,
    nav: &mut BotNav,
    position: Vec2,
    lead: f32,
    hold: f32,
    dt: f32,
) -> bool {
    if level.game != GameKind::Hop {
        return false;
    }
    let track = heading_vector(level.start.heading.to_radians());
    let track = Vec2::new(track.x, track.z);
    let next = level
        .hop_obstacles()
        .enumerate()
        .filter(|(i, _)| !progress.passed.get(*i).copied().unwrap_or(true))
        .map(|(i, p)| (i, (Vec2::new(p.0, p.1) - position).dot(track)))
        .filter(|(_, d)| *d > -0.5)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    // A hop that did not get it over (it is still ahead after landing) is tried again.
    if nav.hop_left < -0.5 {
        nav.hopped_for = None;
    }
    // Stuck against it (it came too close without hopping): hop now, as a player would.
    let stuck = position.distance(nav.last_position) < 0.002;
    nav.last_position = position;
    if let Some((i, d)) = next
        && (d <= lead || (stuck && d < 0.8))
        && nav.hopped_for != Some(i)
    {
        nav.hopped_for = Some(i);
        nav.hop_left = hold;
    }
    nav.hop_left -= dt;
    nav.hop_left > 0.0
}

/// The keys the keyboard bot holds this frame: it follows the level's `bot_path` at walking speed, hops at
/// each hop obstacle, and in the zigzag stops in the fire zone, aims and fires.
pub fn keyboard_bot_keys(
    level: &Level,
    progress: &HopProgress,
    nav: &mut BotNav,
    position: Vec2,
    motion: &CharacterMotion,
    dt: f32,
) -> KeyState {
    let (err, done) = steer(level, nav, position, motion.heading);
    let hop = want_hop(level, progress, nav, position, 0.65, 0.6, dt);
    let aimed = err.abs() < 2f32.to_radians();
    KeyState {
        faster: !done && err.abs() < 0.5 && motion.speed < 1.8,
        slower: done || err.abs() > 0.9,
        // Fine turns (a tap of the key is 1.5 degrees) when aiming.
        left: err > if done { 0.02 } else { 0.06 },
        right: err < if done { -0.02 } else { -0.06 },
        hop,
        fire: done && aimed && motion.speed < 0.05,
    }
}

/// Start the glove bot for a trial: its source loops its mimicry of the walk (from [`bot_profile`]).
pub(crate) fn bot_glove_source(setup: &PlayerSetup) -> Option<BotGloveSource> {
    match (&setup.mode, &setup.mimicry, setup.walk_calibration()) {
        (ControlMode::GloveBot(_) | ControlMode::ParticipantGlove(_), Some(rec), Some(cal)) => {
            Some(BotGloveSource::new((**rec).clone(), cal.clip_period))
        }
        _ => None,
    }
}

/// Steer the glove bot for this frame (before the glove backend makes its sample): its fingers go round at
/// its tempo while the trial runs, its wrist turns towards the next waypoint and rises for a hop, and in the
/// zigzag it presses button A when aimed.
pub(crate) fn steer_glove_bot(
    time: Res<Time>,
    setup: Option<Res<PlayerSetup>>,
    bot: Option<ResMut<BotGloveSource>>,
    level: Option<Res<crate::game::ActiveLevel>>,
    trial: Option<Res<Trial>>,
    progress: Option<Res<HopProgress>>,
    mut characters: Query<(&Transform, &CharacterMotion, &mut BotNav), With<PlayerCharacter>>,
) {
    let (Some(setup), Some(mut bot), Some(level), Some(trial)) = (setup, bot, level, trial) else {
        return;
    };
    // Without the hop's plugin there is nothing to hop over.
    let no_hops = HopProgress::default();
    let progress = progress.as_deref().unwrap_or(&no_hops);
    let ControlMode::GloveBot(settings) = &setup.mode else {
        return;
    };
    let Ok((tf, motion, mut nav)) = characters.single_mut() else {
        bot.steer.tempo = 0.0;
        return;
    };
    let dt = time.delta_secs_f64();
    let (wrist_height, wrist_yaw, deadzone) =
        setup.walk_calibration().map_or((0.0, 0.0, 5.0), |c| {
            (c.wrist_height, c.wrist_yaw, c.settings.yaw_deadzone as f32)
        });
    let pos = Vec2::new(tf.translation.x, tf.translation.z);
    let (err, done) = steer(&level.0, &mut nav, pos, motion.heading);
    let hop = want_hop(
        &level.0,
        progress,
        &mut nav,
        pos,
        settings.hop_lead,
        settings.hop_hold,
        dt as f32,
    );
    let running = trial.phase == TrialPhase::Running;
    // Turn the wrist towards the waypoint, as far as a wrist turns comfortably; when aiming, past the
    // controller's dead zone so that small errors still turn.
    let e = err.to_degrees();
    let yaw_off = if done {
        (e.signum() * (deadzone + 3.0 * e.abs())).clamp(-45.0, 45.0)
    } else {
        (2.0 * e).clamp(-45.0, 45.0)
    };
    let aimed = err.abs() < 2f32.to_radians();
    bot.steer.tempo = if running && !done {
        settings.tempo
    } else {
        0.0
    };
    let fire = done && aimed && motion.speed < 0.05 && level.0.game == GameKind::Zigzag;
    hold_hand(&mut bot, (wrist_height, wrist_yaw), yaw_off, hop, fire);
}

/// A simulated glove's hand for this frame: the wrist at its calibrated height and yaw (`wrist`), turned by
/// `yaw_offset_deg`, 0.08 m higher for a hop, and button A held to `fire` (the glove bot's and the simulated
/// participant's).
pub(crate) fn hold_hand(
    bot: &mut BotGloveSource,
    (wrist_height, wrist_yaw): (f64, f64),
    yaw_offset_deg: f32,
    hop: bool,
    fire: bool,
) {
    bot.steer.wrist = Some(WristPose {
        position: [
            0.0,
            (wrist_height + if hop { 0.08 } else { 0.0 }) as f32,
            glove_device::synthetic::SYNTHETIC_WRIST_DEPTH,
        ],
        orientation: Some(Orientation {
            yaw: (wrist_yaw + f64::from(yaw_offset_deg)) as f32,
            pitch: 0.0,
            roll: 0.0,
        }),
    });
    bot.steer.buttons = if fire {
        Buttons(Buttons::A)
    } else {
        Buttons::default()
    };
}

/// The keyboard bot presses its keys for this frame ([`keyboard_bot_keys`]).
pub(crate) fn press_bot_keys(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    level: Res<ActiveLevel>,
    progress: Option<Res<HopProgress>>,
    mut characters: Query<
        (&Transform, &CharacterMotion, &mut BotNav, &mut KeyState),
        With<PlayerCharacter>,
    >,
) {
    if !matches!(setup.mode, ControlMode::KeyboardBot) {
        return;
    }
    let no_hops = HopProgress::default();
    let progress = progress.as_deref().unwrap_or(&no_hops);
    let dt = time.delta_secs();
    for (tf, motion, mut nav, mut keys) in &mut characters {
        let pos = Vec2::new(tf.translation.x, tf.translation.z);
        *keys = keyboard_bot_keys(&level.0, progress, &mut nav, pos, motion, dt);
    }
}
