//! A simulated participant in a trial ([`crate::participant`] has its traits): what it perceives, late, and
//! what it does about it, with the glove (the wrist turns, the fingers' tempo) or the keyboard (keys pressed
//! and released with their timing).
//!
//! Each frame the participant sees the heading error to where it is going, its speed and turn rate, and how
//! fast the way allows (the steering law: the narrowest width a little ahead, divided by its constant);
//! it acts on what it saw a reaction time ago, less the part of its own delay it predicts. At each turn of
//! the route it may lapse: go the wrong way where there is room to (and turn back when it sees the wall), or
//! stop to look where there is not.

use crate::bots::{BotNav, steer, want_hop};
use crate::evaluation::Condition;
use crate::game::{
    CharacterMotion, PlayerCharacter, Trial, TrialPhase, heading_vector, wrap_radians,
};
use crate::hop::HopProgress;
use crate::keyboard::KeyState;
use crate::layout::Layout;
use crate::level::{GameKind, Level};
use crate::participant::ParticipantTrial;
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;
use glove_device::random::SplitMix64;
use glove_input::BotGloveSource;
use std::collections::VecDeque;

/// What the participant saw at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Percept {
    time: f32,
    /// Heading error to where it is going, radians.
    err: f32,
    speed: f32,
    /// Turn rate, radians per second.
    turn_rate: f32,
    /// The speed the way allows, m/s.
    allowed: f32,
}

/// A lapse of route memory at a turn.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Lapse {
    /// Going the wrong way, to here, until this time at the latest.
    Detour(Vec2, f32),
    /// Stopped to look, until this time.
    Look(f32),
}

/// A key and its timing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Key {
    down: bool,
    since: f32,
    /// A change decided, and when the finger makes it.
    due: Option<f32>,
}

impl Key {
    /// Press or release towards `want`, after `delay`, never releasing before `min_press`.
    fn update(&mut self, want: bool, now: f32, delay: f32, min_press: f32) -> bool {
        match self.due {
            Some(at) if now >= at => {
                self.down = !self.down;
                self.since = now;
                self.due = None;
            }
            Some(_) => {}
            None if want != self.down => {
                let earliest = if self.down {
                    self.since + min_press
                } else {
                    now
                };
                self.due = Some((now + delay).max(earliest));
            }
            None => {}
        }
        self.down
    }
}

/// A simulated participant playing one trial (on the player's character).
#[derive(Component, Clone, Debug)]
pub struct ParticipantMind {
    trial: ParticipantTrial,
    condition: Condition,
    rng: SplitMix64,
    layout: Layout,
    seen: VecDeque<Percept>,
    clock: f32,
    last_heading: Option<f32>,
    /// Wrist noise, degrees (an Ornstein-Uhlenbeck process).
    noise_deg: f32,
    lapse: Option<Lapse>,
    /// The route's waypoint whose turn was last judged.
    judged: usize,
    left: Key,
    right: Key,
    tempo: f64,
    /// Where it was when it last checked its progress, and when.
    checked: (Vec2, f32),
    /// Lapses so far (wrong ways and stops), for tests and the docs.
    pub lapses: u32,
    /// Times it found itself stuck and backed out.
    pub unstuck: u32,
}

/// The participant's wrist and fingers for a frame (glove).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GloveAct {
    /// Wrist yaw from its rest, degrees (positive turns left).
    pub yaw_offset_deg: f32,
    /// Finger tempo relative to the clip.
    pub tempo: f64,
    /// The route is done (stop; aim and fire in the zigzag).
    pub done: bool,
    /// Aimed well enough to fire.
    pub aimed: bool,
}

impl ParticipantMind {
    /// A participant starting a trial of `level` in `condition`.
    pub fn new(trial: ParticipantTrial, condition: Condition, level: &Level) -> ParticipantMind {
        ParticipantMind {
            rng: SplitMix64::new(trial.seed ^ 0x51a7_e0f1_u64),
            trial,
            condition,
            layout: Layout::of(level),
            seen: VecDeque::new(),
            clock: 0.0,
            last_heading: None,
            noise_deg: 0.0,
            lapse: None,
            judged: 0,
            left: Key::default(),
            right: Key::default(),
            tempo: 1.0,
            checked: (Vec2::splat(f32::MAX), 0.0),
            lapses: 0,
            unstuck: 0,
        }
    }

    fn normal(&mut self) -> f32 {
        self.rng.normal() as f32
    }

    /// A lapse at a new turn of the route, with the probability practice leaves.
    fn judge_turn(&mut self, level: &Level, nav: &BotNav, position: Vec2, heading: f32) {
        if nav.next == self.judged || nav.next == 0 || nav.next + 1 >= level.bot_path.len() {
            self.judged = nav.next;
            return;
        }
        self.judged = nav.next;
        if self.rng.uniform() as f32 >= self.trial.lapse_probability() {
            return;
        }
        self.lapses += 1;
        let next = Vec2::new(level.bot_path[nav.next].0, level.bot_path[nav.next].1);
        let right_way = (next - position).normalize_or_zero();
        let h = heading_vector(heading);
        let h = Vec2::new(h.x, h.z);
        // The wrong way: the right way mirrored about where it is facing.
        let wrong = (2.0 * right_way.dot(h) * h - right_way).normalize_or_zero();
        let room = self.layout.free_distance(position, wrong, 4.0) - 0.9;
        self.lapse = if wrong.angle_to(right_way).abs() > 0.5 && room > 0.6 {
            Some(Lapse::Detour(
                position + wrong * room.min(3.0),
                self.clock + 4.0,
            ))
        } else {
            Some(Lapse::Look(
                self.clock + 0.8 + 0.7 * self.rng.uniform() as f32,
            ))
        };
    }

    /// See this frame; returns what was seen a reaction time ago (none yet at the very start), and whether
    /// the route is done now.
    fn perceive(
        &mut self,
        level: &Level,
        nav: &mut BotNav,
        position: Vec2,
        motion: &CharacterMotion,
        dt: f32,
    ) -> (Option<Percept>, bool) {
        self.clock += dt;
        let turn_rate = self
            .last_heading
            .map_or(0.0, |h| wrap_radians(motion.heading - h) / dt.max(1e-6));
        self.last_heading = Some(motion.heading);
        let (mut err, done) = steer(level, nav, position, motion.heading);
        self.judge_turn(level, nav, position, motion.heading);
        // A person follows the route, not a straight line through a wall: with the next waypoint out of
        // sight it goes back to the last one, from where the next is in sight.
        if let Some(back) = self.out_of_sight(level, nav, position) {
            let d = back - position;
            err = wrap_radians(d.x.atan2(d.y) - motion.heading);
        }
        let towards = level
            .bot_path
            .get(nav.next)
            .map_or(position, |p| Vec2::new(p.0, p.1));
        self.notice_stuck(position, done, towards);
        let mut slow = 1.0;
        match self.lapse {
            Some(Lapse::Detour(to, until)) => {
                if position.distance(to) < 0.5 || self.clock > until {
                    self.lapse = None;
                } else {
                    let d = to - position;
                    err = wrap_radians(d.x.atan2(d.y) - motion.heading);
                    slow = 0.8;
                }
            }
            Some(Lapse::Look(until)) => {
                if self.clock > until {
                    self.lapse = None;
                } else {
                    slow = 0.25;
                }
            }
            None => {}
        }
        let allowed = self.allowed_speed(position, motion.heading + err) * slow;
        // Slow down to turn: a person does not take a corner at full speed.
        let slowing = self.trial.turn_slowing(self.condition);
        let allowed =
            allowed * (1.0 - slowing * err.abs() / std::f32::consts::FRAC_PI_2).clamp(0.3, 1.0);
        self.seen.push_back(Percept {
            time: self.clock,
            err,
            speed: motion.speed,
            turn_rate,
            allowed,
        });
        let seen_at = self.clock - self.trial.who.reaction_time;
        while self.seen.len() > 1 && self.seen[1].time <= seen_at {
            self.seen.pop_front();
        }
        let percept = self.seen.front().copied().filter(|p| p.time <= seen_at);
        (percept, done)
    }

    /// The last waypoint, when the next one is hidden behind a wall or box.
    fn out_of_sight(&self, level: &Level, nav: &BotNav, position: Vec2) -> Option<Vec2> {
        let point = |i: usize| Vec2::new(level.bot_path[i].0, level.bot_path[i].1);
        if nav.next == 0 || nav.next >= level.bot_path.len() || self.lapse.is_some() {
            return None;
        }
        let to = point(nav.next) - position;
        let blocked = self
            .layout
            .free_distance(position, to.normalize_or_zero(), to.length())
            < to.length() - 0.3;
        blocked.then(|| point(nav.next - 1))
    }

    /// Stuck against something for 1.5 s (it moved less than 10 cm): head for where it can see furthest,
    /// as a person backs out of a corner, then take up the route again.
    fn notice_stuck(&mut self, position: Vec2, done: bool, towards: Vec2) {
        if self.clock - self.checked.1 < 1.5 {
            return;
        }
        let stuck = position.distance(self.checked.0) < 0.1;
        self.checked = (position, self.clock);
        if !stuck || done || matches!(self.lapse, Some(Lapse::Look(_))) {
            return;
        }
        // Where it can see far, rather towards where it was going.
        let goal = (towards - position).normalize_or_zero();
        let (dir, free, _) = (0..16)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 16.0;
                let d = Vec2::new(a.sin(), a.cos());
                let free = self.layout.free_distance(position, d, 4.0);
                (d, free, free.min(2.5) + 0.5 * d.dot(goal))
            })
            .fold((Vec2::Y, 0.0, f32::MIN), |best, c| {
                if c.2 > best.2 { c } else { best }
            });
        self.unstuck += 1;
        self.lapse = Some(Lapse::Detour(
            position + dir * (free - 0.6).clamp(0.3, 2.0),
            self.clock + 2.5,
        ));
    }

    /// The steering law: the narrowest width from here to 1.5 m ahead (towards `direction`) over tau.
    fn allowed_speed(&self, position: Vec2, direction: f32) -> f32 {
        let d = heading_vector(direction);
        let d = Vec2::new(d.x, d.z);
        let width = [0.0, 0.75, 1.5]
            .iter()
            .map(|ahead| self.layout.width(position + d * *ahead, d, 3.0))
            .fold(6.0f32, f32::min);
        width / self.trial.tau(self.condition)
    }

    /// The heading error it acts on: what it saw, less the part of its delay it predicts.
    fn predicted(&self, p: &Percept) -> f32 {
        let who = &self.trial.who;
        p.err - who.anticipation * p.turn_rate * who.reaction_time
    }

    /// The glove participant's wrist and tempo this frame.
    pub fn glove(
        &mut self,
        level: &Level,
        nav: &mut BotNav,
        position: Vec2,
        motion: &CharacterMotion,
        dt: f32,
    ) -> GloveAct {
        let (percept, done) = self.perceive(level, nav, position, motion, dt);
        let Some(p) = percept else {
            return GloveAct {
                yaw_offset_deg: 0.0,
                tempo: 1.0,
                done,
                aimed: false,
            };
        };
        let who = self.trial.who.clone();
        let command = who.steer_gain * self.predicted(&p).to_degrees();
        // Ornstein-Uhlenbeck noise (0.4 s), its size growing with the command (signal-dependent noise).
        let sigma = (who.steer_noise_deg + 0.1 * command.abs()) * self.trial.noise_scale();
        let theta = 0.4;
        self.noise_deg +=
            -self.noise_deg / theta * dt + sigma * (2.0 * dt / theta).sqrt() * self.normal();
        // The fingers speed up or slow down towards the speed the way allows.
        self.tempo = (self.tempo + 0.6 * f64::from(p.allowed - p.speed) * f64::from(dt))
            .clamp(0.45, f64::from(who.max_tempo));
        GloveAct {
            yaw_offset_deg: (command + self.noise_deg).clamp(-45.0, 45.0),
            tempo: if done { 0.0 } else { self.tempo },
            done,
            aimed: p.err.abs() < 2f32.to_radians(),
        }
    }

    /// The keyboard participant's keys this frame.
    pub fn keys(
        &mut self,
        level: &Level,
        nav: &mut BotNav,
        position: Vec2,
        motion: &CharacterMotion,
        dt: f32,
    ) -> KeyState {
        let (percept, done) = self.perceive(level, nav, position, motion, dt);
        let Some(p) = percept else {
            return KeyState::default();
        };
        let who = self.trial.who.clone();
        let scale = self.trial.noise_scale();
        let threshold = (who.key_threshold_deg * scale).to_radians();
        let e = self.predicted(&p);
        // Pressed past the threshold, held until the error is nearly gone.
        let want_left = e > threshold || (self.left.down && e > 0.3 * threshold);
        let want_right = e < -threshold || (self.right.down && e < -0.3 * threshold);
        let jitter = |mind: &mut ParticipantMind| (who.key_jitter * scale * mind.normal()).abs();
        let (dl, dr) = (jitter(self), jitter(self));
        let now = self.clock;
        let left = self.left.update(want_left, now, dl, who.min_press);
        let right = self.right.update(want_right, now, dr, who.min_press);
        KeyState {
            faster: !done && p.speed < p.allowed - 0.1,
            slower: done || p.speed > p.allowed + 0.2,
            left,
            right,
            hop: false,
            fire: done && p.err.abs() < 2f32.to_radians() && p.speed < 0.05,
        }
    }

    /// Metres before a hop obstacle at which it acts, given the lead it aims for: late by the part of its
    /// reaction it does not predict.
    pub fn hop_lead(&self, lead: f32, speed: f32) -> f32 {
        let who = &self.trial.who;
        lead - speed * who.reaction_time * (1.0 - who.anticipation)
    }
}

/// The simulated participant's glove: its wrist turns and its fingers' tempo, from [`ParticipantMind::glove`].
pub(crate) fn steer_participant_glove(
    time: Res<Time>,
    setup: Option<Res<PlayerSetup>>,
    bot: Option<ResMut<BotGloveSource>>,
    level: Option<Res<crate::game::ActiveLevel>>,
    trial: Option<Res<Trial>>,
    progress: Option<Res<HopProgress>>,
    mut characters: Query<
        (
            &Transform,
            &CharacterMotion,
            &mut BotNav,
            &mut ParticipantMind,
        ),
        With<PlayerCharacter>,
    >,
) {
    let (Some(setup), Some(mut bot), Some(level), Some(trial)) = (setup, bot, level, trial) else {
        return;
    };
    if !matches!(setup.mode, ControlMode::ParticipantGlove(_)) {
        return;
    }
    let Ok((tf, motion, mut nav, mut mind)) = characters.single_mut() else {
        bot.steer.tempo = 0.0;
        return;
    };
    let (wrist_height, wrist_yaw) = setup
        .walk_calibration()
        .map_or((0.0, 0.0), |c| (c.wrist_height, c.wrist_yaw));
    let dt = time.delta_secs();
    let pos = Vec2::new(tf.translation.x, tf.translation.z);
    let running = trial.phase == TrialPhase::Running;
    let act = if running {
        mind.glove(&level.0, &mut nav, pos, motion, dt)
    } else {
        GloveAct {
            yaw_offset_deg: 0.0,
            tempo: 0.0,
            done: false,
            aimed: false,
        }
    };
    let no_hops = HopProgress::default();
    let lead = mind.hop_lead(0.65, motion.speed);
    let hop = want_hop(
        &level.0,
        progress.as_deref().unwrap_or(&no_hops),
        &mut nav,
        pos,
        lead,
        0.6,
        dt,
    );
    bot.steer.tempo = act.tempo;
    let fire = act.done && act.aimed && motion.speed < 0.05 && level.0.game == GameKind::Zigzag;
    crate::bots::hold_hand(
        &mut bot,
        (wrist_height, wrist_yaw),
        act.yaw_offset_deg,
        hop,
        fire,
    );
}

/// The simulated participant's keys, from [`ParticipantMind::keys`].
pub(crate) fn press_participant_keys(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    level: Res<crate::game::ActiveLevel>,
    trial: Res<Trial>,
    progress: Option<Res<HopProgress>>,
    mut characters: Query<
        (
            &Transform,
            &CharacterMotion,
            &mut BotNav,
            &mut KeyState,
            &mut ParticipantMind,
        ),
        With<PlayerCharacter>,
    >,
) {
    if !matches!(setup.mode, ControlMode::ParticipantKeyboard(_)) {
        return;
    }
    let no_hops = HopProgress::default();
    let progress = progress.as_deref().unwrap_or(&no_hops);
    let dt = time.delta_secs();
    for (tf, motion, mut nav, mut keys, mut mind) in &mut characters {
        if trial.phase != TrialPhase::Running {
            *keys = KeyState::default();
            continue;
        }
        let pos = Vec2::new(tf.translation.x, tf.translation.z);
        let mut k = mind.keys(&level.0, &mut nav, pos, motion, dt);
        let lead = mind.hop_lead(0.65, motion.speed);
        k.hop = want_hop(&level.0, progress, &mut nav, pos, lead, 0.6, dt);
        *keys = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_is_held_at_least_its_shortest_press_and_changes_late() {
        let mut k = Key::default();
        assert!(
            !k.update(true, 0.0, 0.03, 0.1),
            "not pressed before its delay"
        );
        assert!(k.update(true, 0.05, 0.03, 0.1));
        // Released at once in intent, but held to its shortest press (0.05 + 0.1).
        assert!(k.update(false, 0.06, 0.0, 0.1));
        assert!(k.update(false, 0.1, 0.0, 0.1));
        assert!(!k.update(false, 0.16, 0.0, 0.1));
    }

    #[test]
    fn it_acts_on_what_it_saw_a_reaction_time_ago() {
        let level =
            crate::level::Level::load(crate::level::assets_dir().join("levels/maze.ron")).unwrap();
        let trial = ParticipantTrial::first_run(1000);
        let rt = trial.who.reaction_time;
        let mut mind = ParticipantMind::new(trial, Condition::Keyboard, &level);
        let mut nav = BotNav::default();
        let motion = CharacterMotion::default();
        let start = Vec2::new(level.start.position.0, level.start.position.1);
        let dt = 1.0 / 60.0;
        let mut frames = 0;
        while mind
            .perceive(&level, &mut nav, start, &motion, dt)
            .0
            .is_none()
        {
            frames += 1;
        }
        assert!(
            (frames as f32 - rt / dt).abs() <= 1.0,
            "{frames} frames for a reaction of {rt} s"
        );
        // At the start of the maze the first corridor is 2.2 m wide: the speed the way allows is its width
        // over the participant's constant.
        let allowed = mind.allowed_speed(start, 0.0);
        let tau = mind.trial.tau(Condition::Keyboard);
        assert!((allowed - 2.2 / tau).abs() < 1e-3, "{allowed} {tau}");
    }
}
