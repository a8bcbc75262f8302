//! Hop over obstacles: bars that rise from the ground as the character comes near and blocks that bounce, each
//! counted as cleared when the character is past it without touching it. The bots' hopping is
//! [`crate::bots`]; the hop itself (the feet following the hand) is the character's motion in [`crate::game`].

use crate::game::{
    ActiveLevel, CAPSULE_RADIUS, Obstacle, ObstacleKind, Player, Trial, TrialPhase, heading_vector,
};
use bevy::prelude::*;

/// A rising bar's state.
#[derive(Component, Debug, Default)]
pub struct RisingBar {
    /// Index into the level's bars.
    pub index: usize,
    /// Seconds it has been rising.
    pub rising_for: f32,
}

/// Height of a bouncer's centre at trial time `t`.
pub fn bouncer_height(b: &crate::level::Bouncer, t: f32) -> f32 {
    let phase = std::f32::consts::PI * t / b.period;
    b.lift * phase.sin().abs() + 0.5 * b.size
}

/// Height of a bar's centre after rising for `rising_for` seconds (it starts fully underground).
pub fn bar_height(b: &crate::level::Bar, rising_for: f32) -> f32 {
    let f = (rising_for / b.rise_time).clamp(0.0, 1.0);
    let hidden = -0.5 * b.height - 0.15;
    hidden + f * (0.5 * b.height - hidden)
}

/// Obstacles other than the bars (which have their own query) and the player.
type OtherObstacles = (Without<Player>, Without<RisingBar>);

/// Raise each bar once the character is within its rise distance, and bounce the bouncers on the trial's
/// clock.
pub(crate) fn move_hop_obstacles(
    time: Res<Time>,
    level: Res<ActiveLevel>,
    trial: Res<Trial>,
    player: Query<&Transform, (With<Player>, Without<Obstacle>)>,
    mut bars: Query<(&mut RisingBar, &mut Transform), Without<Player>>,
    mut obstacles: Query<(&Obstacle, &mut Transform), OtherObstacles>,
) {
    let running = trial.phase == TrialPhase::Running;
    let Ok(p) = player.single() else { return };
    for (mut bar, mut tf) in &mut bars {
        let b = &level.0.bars[bar.index];
        let d = Vec2::new(
            p.translation.x - b.position.0,
            p.translation.z - b.position.1,
        )
        .length();
        if running && (bar.rising_for > 0.0 || d <= b.rise_distance) {
            bar.rising_for += time.delta_secs();
        }
        tf.translation.y = bar_height(b, bar.rising_for);
    }
    for (o, mut tf) in &mut obstacles {
        if let ObstacleKind::Bouncer(i) = o.0 {
            tf.translation.y = bouncer_height(&level.0.bouncers[i], trial.time);
        }
    }
}

/// Hop obstacles count as passed once the character is past them along the track's direction.
pub(crate) fn pass_obstacles(
    level: Res<ActiveLevel>,
    mut trial: ResMut<Trial>,
    player: Query<&Transform, With<Player>>,
) {
    let Ok(tf) = player.single() else { return };
    let level = &level.0;
    let track = heading_vector(level.start.heading.to_radians());
    for (p, passed) in level.hop_obstacles().zip(trial.passed.iter_mut()) {
        let ahead = (Vec3::new(tf.translation.x - p.0, 0.0, tf.translation.z - p.1)).dot(track);
        if ahead > CAPSULE_RADIUS + 0.3 {
            *passed = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_rise_from_underground_and_bouncers_stay_on_or_above_the_ground() {
        let bar = crate::level::Bar {
            position: (0.0, 0.0),
            width: 3.0,
            height: 0.4,
            rise_distance: 5.0,
            rise_time: 0.5,
        };
        assert!(
            bar_height(&bar, 0.0) + 0.2 < -0.1,
            "hidden bar top below the ground"
        );
        assert!((bar_height(&bar, 10.0) - 0.2).abs() < 1e-6);
        let b = crate::level::Bouncer {
            position: (0.0, 0.0),
            size: 0.4,
            lift: 0.2,
            period: 1.0,
        };
        for i in 0..100 {
            let h = bouncer_height(&b, i as f32 * 0.037);
            assert!((0.2..=0.4 + 1e-6).contains(&h), "{h}");
        }
    }
}
