//! Simulated participants (`--input participant-bot`): players with the traits that human-performance
//! research measures, for rehearsing an evaluation session and estimating how many participants it needs
//! (`glove-games power`). The perfect bots ([`crate::bots`]) play every trial the same; a participant reacts
//! late, steers with noise and overshoot, slows where the way is narrow, forgets the route at first, learns
//! over trials and tires.
//!
//! Each trait is drawn per participant (uniformly in its range) from the participant's seed. The ranges and
//! their sources (docs/evaluation.md says the same, and which are assumptions):
//!
//! | trait | range | source |
//! |---|---|---|
//! | reaction time | 0.20-0.30 s | simple visual reaction about 0.2 s, a steering correction 0.25-0.3 s (Welford 1980; Card, Moran & Newell 1983: the Model Human Processor's perceive-decide-act cycle, about 240 ms) |
//! | anticipation | 0.5-0.8 of the delay | the human operator compensates part of its own delay by predicting (McRuer & Jex 1967, the crossover model); the fraction is an assumption |
//! | steering gain (glove) | 1.6-2.4 degrees of wrist per degree of heading error | as the glove bot (2), varied |
//! | steering noise (glove) | 2-5 degrees, Ornstein-Uhlenbeck with 0.4 s time constant, plus 10% of the command | signal-dependent motor noise (Harris & Wolpert 1998) |
//! | turn-key threshold | 3-8 degrees of heading error | assumption (the keyboard bot uses 3.4) |
//! | key press | at least 0.08-0.14 s, timing jitter 20-40 ms | a keystroke's hold and its variability (Card, Moran & Newell 1980, the Keystroke-Level Model) |
//! | steering-law constant | keyboard 0.85-1.1 s; glove 1.1-1.3 times the participant's keyboard value | speed through a path of width W is W / tau (Accot & Zhai 1997); the glove is new to every participant, the keyboard is not (the paper's participants were faster with the keyboard) |
//! | slowing for a turn (keyboard) | 0.2-0.5 of what the turn needs | assumption: with the keyboard, speed and turning are separate keys, and a player holds the speed key through a turn (a dual task); with the glove, the hand that turns also walks, so the fingers slow with the turn (1, as the turn needs) |
//! | fastest finger tempo (glove) | 1.1-1.5 times the clip's | assumption: how fast a person walks two fingers before the gait breaks down differs between people |
//! | route lapses | 15-35% of the route's turns on the first run, halved with each run of the level | assumption: wrong turns early, fewer with practice |
//! | learning | exponent 0.2-0.5, to 70% of the first run's value | the power law of practice (Newell & Rosenbloom 1981): noise and the steering-law constant fall as n^-alpha |
//! | fatigue | noise grows 1-3% per minute on task | assumption (a time-on-task decrement, Mackworth 1948) |
//! | fingers (glove) | [`puppetry_core::tools::player`]: lag 0.08-0.2 s, tempo wobble 2-5%, sensor exponents 1.2-1.5, swing wobble 5-12% | that module's realistic player |

use crate::evaluation::{Condition, PlannedTrial, Session};
use glove_device::random::SplitMix64;
use puppetry_core::tools::player::PlayerSettings;

/// One simulated participant's traits (see the module docs for their ranges and sources).
#[derive(Clone, Debug, PartialEq)]
pub struct Participant {
    /// The seed the traits were drawn from.
    pub seed: u64,
    /// Seconds between seeing and acting.
    pub reaction_time: f32,
    /// The fraction of the reaction time compensated by predicting the turn already under way.
    pub anticipation: f32,
    /// Degrees of wrist yaw per degree of heading error (glove).
    pub steer_gain: f32,
    /// Standard deviation of the wrist's steering noise, degrees (glove, first run).
    pub steer_noise_deg: f32,
    /// Heading error at which a turn key is pressed, degrees (keyboard).
    pub key_threshold_deg: f32,
    /// The shortest key press, seconds.
    pub min_press: f32,
    /// Standard deviation of key press and release timing, seconds.
    pub key_jitter: f32,
    /// Steering-law constant with the keyboard (speed = width / tau), seconds (first run).
    pub tau_keyboard: f32,
    /// Steering-law constant with the glove, seconds (first run).
    pub tau_glove: f32,
    /// The fastest finger tempo, relative to the clip (glove).
    pub max_tempo: f32,
    /// How much of the slowing a turn needs the keyboard player does (the glove player does all of it).
    pub key_turn_slowing: f32,
    /// Probability of a lapse at each turn of the route on the first run of the level.
    pub route_lapses: f32,
    /// Power-law-of-practice exponent.
    pub learning: f32,
    /// Noise growth per minute on task.
    pub fatigue: f32,
    /// The fingers' player (the glove condition).
    pub player: PlayerSettings,
}

fn between(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.uniform()
}

impl Participant {
    /// The participant drawn from `seed`.
    pub fn draw(seed: u64) -> Participant {
        let mut rng = SplitMix64::new(seed ^ 0x9a27_1c1f_0b5e_d00d);
        let mut r = |lo: f64, hi: f64| between(&mut rng, lo, hi);
        let tau_keyboard = r(0.85, 1.1);
        let player = PlayerSettings {
            seconds: 16.0,
            lag: r(0.08, 0.2),
            wobble: r(0.02, 0.05),
            exponents: [r(1.2, 1.5), r(1.2, 1.5)],
            ranges: [
                (r(5.0, 14.0), r(46.0, 58.0)),
                (r(10.0, 18.0), r(38.0, 50.0)),
            ],
            swing_wobble: r(0.05, 0.12),
            noise_steps: r(0.7, 1.3),
            seed: seed.wrapping_mul(31).wrapping_add(7),
            ..Default::default()
        };
        Participant {
            seed,
            reaction_time: r(0.2, 0.3) as f32,
            anticipation: r(0.5, 0.8) as f32,
            steer_gain: r(1.6, 2.4) as f32,
            steer_noise_deg: r(2.0, 5.0) as f32,
            key_threshold_deg: r(3.0, 8.0) as f32,
            min_press: r(0.08, 0.14) as f32,
            key_jitter: r(0.02, 0.04) as f32,
            tau_glove: (tau_keyboard * r(1.1, 1.3)) as f32,
            tau_keyboard: tau_keyboard as f32,
            key_turn_slowing: r(0.2, 0.5) as f32,
            max_tempo: r(1.1, 1.5) as f32,
            route_lapses: r(0.15, 0.35) as f32,
            learning: r(0.2, 0.5) as f32,
            fatigue: r(0.01, 0.03) as f32,
            player,
        }
    }
}

/// What a participant has done before a trial: it learns the route from every run of the level, the input
/// from its own runs, and tires with time on task.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Practice {
    /// Runs of this level before this one (practices included, both conditions).
    pub runs_of_level: u32,
    /// Runs with this trial's input before this one (its practice included).
    pub runs_with_input: u32,
    /// Minutes played before this trial (a practice at its length, a trial at the level's nominal minute).
    pub minutes_on_task: f32,
}

impl Practice {
    /// What the participant of `trial` has done before it in `session`'s plan.
    pub fn before(session: &Session, trial: &PlannedTrial) -> Practice {
        let mut p = Practice::default();
        for t in session
            .plan()
            .into_iter()
            .filter(|t| t.participant_index == trial.participant_index)
        {
            if t == *trial {
                break;
            }
            p.runs_of_level += 1;
            if t.condition == trial.condition {
                p.runs_with_input += 1;
            }
            p.minutes_on_task += if t.is_practice() {
                session.practice_seconds / 60.0
            } else {
                1.0
            };
        }
        p
    }
}

/// One trial of one participant: who, with what practice, and the trial's own seed (its noise).
#[derive(Clone, Debug, PartialEq)]
pub struct ParticipantTrial {
    /// The participant.
    pub who: Participant,
    /// What it has done before.
    pub practice: Practice,
    /// The trial's seed.
    pub seed: u64,
}

impl ParticipantTrial {
    /// A participant's trial in a session: the participant drawn from its first seed (the practice's,
    /// `1000 * (index + 1)`), the trial's noise from the trial's seed.
    pub fn in_session(session: &Session, trial: &PlannedTrial) -> ParticipantTrial {
        ParticipantTrial {
            who: Participant::draw(1000 * (trial.participant_index as u64 + 1)),
            practice: Practice::before(session, trial),
            seed: trial.seed(),
        }
    }

    /// A first run: the participant drawn from `seed`.
    pub fn first_run(seed: u64) -> ParticipantTrial {
        ParticipantTrial {
            who: Participant::draw(seed),
            practice: Practice::default(),
            seed,
        }
    }

    /// The power law of practice: 1 on the first run with the input, falling towards 0.7 as n^-alpha.
    pub fn skill(&self) -> f32 {
        let n = self.practice.runs_with_input as f32 + 1.0;
        0.7 + 0.3 * n.powf(-self.who.learning)
    }

    /// How much noisier than at rest: the fatigue of the minutes on task.
    pub fn fatigue(&self) -> f32 {
        1.0 + self.who.fatigue * self.practice.minutes_on_task
    }

    /// The steering-law constant for `condition` now, seconds.
    pub fn tau(&self, condition: Condition) -> f32 {
        let first = match condition {
            Condition::Glove => self.who.tau_glove,
            Condition::Keyboard => self.who.tau_keyboard,
        };
        first * self.skill()
    }

    /// How much of the slowing a turn needs the participant does with `condition`'s input.
    pub fn turn_slowing(&self, condition: Condition) -> f32 {
        match condition {
            Condition::Glove => 1.0,
            Condition::Keyboard => self.who.key_turn_slowing,
        }
    }

    /// The probability of a lapse at each turn of the route now.
    pub fn lapse_probability(&self) -> f32 {
        self.who.route_lapses * 0.5f32.powi(self.practice.runs_of_level.min(30) as i32)
    }

    /// The scale of steering noise and timing jitter now (practice lowers it, fatigue raises it).
    pub fn noise_scale(&self) -> f32 {
        self.skill() * self.fatigue()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session() -> Session {
        Session {
            participants: vec!["P1".into(), "P2".into()],
            trials: 3,
            practice_seconds: 60.0,
            ..crate::evaluation::example_session()
        }
    }

    #[test]
    fn traits_are_drawn_in_their_ranges_and_differ_between_participants() {
        let people: Vec<Participant> = (1..=50).map(|k| Participant::draw(1000 * k)).collect();
        for p in &people {
            assert!((0.2..=0.3).contains(&p.reaction_time));
            assert!((1.1 * p.tau_keyboard..=1.3 * p.tau_keyboard + 1e-6).contains(&p.tau_glove));
            assert!((0.08..=0.2).contains(&p.player.lag));
            assert!(
                p.player
                    .ranges
                    .iter()
                    .all(|r| r.0 < r.1 && r.0 >= 0.0 && r.1 <= 63.0)
            );
        }
        assert_eq!(
            Participant::draw(2000),
            people[1],
            "the same seed, the same person"
        );
        let rts: std::collections::HashSet<u32> =
            people.iter().map(|p| p.reaction_time.to_bits()).collect();
        assert_eq!(rts.len(), people.len());
    }

    #[test]
    fn practice_counts_what_came_before_and_learning_follows_it() {
        let s = session();
        let plan = s.plan();
        // P1: glove practice, 1, 2, 3, then keyboard practice, 1, 2, 3.
        let first = Practice::before(&s, &plan[0]);
        assert_eq!(first, Practice::default());
        let kb1 = Practice::before(&s, &plan[5]);
        assert_eq!(kb1.runs_of_level, 5);
        assert_eq!(kb1.runs_with_input, 1);
        // The glove practice (a minute), its three trials (a nominal minute each), the keyboard practice.
        assert!((kb1.minutes_on_task - 5.0).abs() < 1e-6);
        // P2 starts afresh.
        assert_eq!(Practice::before(&s, &plan[8]), Practice::default());
        let t0 = ParticipantTrial::in_session(&s, &plan[0]);
        let t3 = ParticipantTrial::in_session(&s, &plan[3]);
        assert_eq!(t0.who, t3.who);
        assert!(t3.skill() < t0.skill() && t0.skill() == 1.0);
        assert!(t3.tau(Condition::Glove) < t0.tau(Condition::Glove));
        assert!(t3.lapse_probability() < t0.lapse_probability() / 4.0);
        assert!(t3.fatigue() > t0.fatigue());
        assert_ne!(t0.seed, t3.seed);
    }
}
