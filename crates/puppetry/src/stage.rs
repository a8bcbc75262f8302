//! The calibration stage as a state machine, without an `App`: [`Stage::advance`] takes a frame's time step and
//! the puppet's glove samples and moves through the steps (open hand, fist, countdown, recording), saying what
//! the plugin must do ([`StageEvent`]): report a bend range, or fit a recording. The plugin's system resolves
//! the glove, fits (on or off the frame), writes messages and poses.

use crate::{PuppetrySettings, Stage, StageStep};
use glove_device::{BendRange, Finger, GloveSample, Recording};
use puppetry_core::{Clip, Pose};

/// What a frame of the stage asks of the plugin.
#[derive(Clone, Debug, PartialEq)]
pub enum StageEvent {
    /// Nothing this frame.
    None,
    /// The bend range was measured (the stage counts down next).
    BendRangeMeasured(BendRange),
    /// The bend range could not be measured: the stage has failed with this message.
    BendRangeFailed(String),
    /// The mimicry is recorded: fit it (the stage is [`StageStep::Fitting`] until the plugin says otherwise).
    Fit(Recording),
}

impl Stage {
    /// Advance the stage by `dt` seconds with this frame's `samples` of the puppet's glove (a slow frame brings
    /// a burst; its newest sample is the one shown now). The clip advances from the stage's second frame (frame
    /// 0 is shown in the first) and stands still while the bend range is measured.
    pub fn advance(
        &mut self,
        dt: f64,
        samples: &[GloveSample],
        settings: &PuppetrySettings,
    ) -> StageEvent {
        let measuring = matches!(self.step, StageStep::OpenHand(_) | StageStep::Fist(_));
        if self.running && !measuring {
            self.clip_time += dt;
        }
        self.running = !measuring;
        let newest = samples.iter().map(|s| s.time).reduce(f64::max);
        if let Some(newest) = newest {
            // The trace places the burst's earlier samples back by their own timestamps.
            for s in samples {
                self.trace.push(self.clip_time - (newest - s.time), s);
            }
        }
        match &mut self.step {
            StageStep::OpenHand(left) | StageStep::Fist(left) => {
                for s in samples {
                    self.bend_recorder.observe(s);
                }
                *left -= dt as f32;
                let done = *left <= 0.0;
                if done && matches!(self.step, StageStep::OpenHand(_)) {
                    self.step = StageStep::Fist(settings.bend_range_seconds);
                } else if done {
                    return self.finish_bend_range(settings);
                }
            }
            StageStep::Countdown(left) => {
                *left -= dt as f32;
                if *left <= 0.0 {
                    self.step = StageStep::Recording(0.0);
                    self.record_start = self.clip_time;
                    self.recording.clear();
                    self.record_origin = None;
                }
            }
            StageStep::Recording(elapsed) => {
                *elapsed = (self.clip_time - self.record_start) as f32;
                if let Some(newest) = newest {
                    self.record(samples, newest);
                }
                if self.clip_time - self.record_start
                    >= f64::from(settings.record_cycles) * self.period
                {
                    self.step = StageStep::Fitting;
                    return StageEvent::Fit(Recording {
                        samples: self.recording.clone(),
                    });
                }
            }
            StageStep::Fitting | StageStep::Failed(_) | StageStep::Review(_) => {}
        }
        StageEvent::None
    }

    /// The reference clip's pose at the stage's clip time, in place (as under control: the game, not the clip,
    /// moves the character). The stage keeps its pose buffer, so looping the clip allocates nothing per frame.
    pub fn loop_pose(&mut self, clip: &Clip) -> &Pose {
        clip.sample(self.clip_time, true, &mut self.pose);
        if let Some(root) = self.pose.translations.first_mut() {
            (root[0], root[2]) = (self.root_xz[0], self.root_xz[1]);
        }
        &self.pose
    }

    /// The bend range from the open hand and the fist: index and middle drive the puppet; the other fingers
    /// may keep the full range.
    fn finish_bend_range(&mut self, settings: &PuppetrySettings) -> StageEvent {
        let recorder = std::mem::take(&mut self.bend_recorder);
        match recorder.finish(&[Finger::Thumb, Finger::Ring, Finger::Pinky]) {
            Ok(range) => {
                self.bend_range = Some(range);
                self.step = StageStep::Countdown(settings.countdown);
                StageEvent::BendRangeMeasured(range)
            }
            Err(e) => {
                self.step = StageStep::Failed(e.to_string());
                StageEvent::BendRangeFailed(e.to_string())
            }
        }
    }

    /// Record a frame's samples on the clip's clock: the glove's clock is mapped onto the clip's by the newest
    /// sample of the first frame that brings any.
    fn record(&mut self, samples: &[GloveSample], newest: f64) {
        for s in samples {
            let origin = *self.record_origin.get_or_insert(newest - self.clip_time);
            let mut s = *s;
            s.time -= origin;
            if s.time >= 0.0 {
                self.recording.push(s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use puppetry_core::tools::author::biped_walk;

    fn sample(time: f64, bend: f32) -> GloveSample {
        GloveSample::from_bends(time, [bend; 5])
    }

    #[test]
    fn the_stage_measures_the_hand_counts_down_records_and_asks_for_a_fit() {
        let clip = biped_walk(60.0);
        let settings = PuppetrySettings {
            countdown: 0.5,
            bend_range_seconds: 0.2,
            record_cycles: 2.0,
            ..Default::default()
        };
        let mut stage = Stage::for_clip(StageStep::OpenHand(0.2), &clip, 0);
        let dt = 1.0 / 60.0;
        let mut t = 0.0;
        let mut events = Vec::new();
        // Open hand, then a fist: the clip stands still meanwhile.
        for bend in [0.05, 0.9] {
            for _ in 0..13 {
                t += dt;
                events.push(stage.advance(dt, &[sample(t, bend)], &settings));
            }
        }
        assert_eq!(
            stage.clip_time, 0.0,
            "the clip waits while the hand is measured"
        );
        let measured = events
            .iter()
            .find_map(|e| match e {
                StageEvent::BendRangeMeasured(r) => Some(*r),
                _ => None,
            })
            .expect("a bend range");
        assert_eq!(Some(measured), stage.bend_range);
        assert!(matches!(stage.step, StageStep::Countdown(_)));
        // Count down, then record two cycles; then it asks for a fit, once.
        let mut fit = None;
        for _ in 0..((0.5 + 2.0 * stage.period()) / dt) as usize + 3 {
            t += dt;
            if let StageEvent::Fit(rec) = stage.advance(dt, &[sample(t, 0.5)], &settings) {
                assert!(fit.is_none(), "one fit");
                fit = Some(rec);
            }
        }
        let rec = fit.expect("a fit was asked for");
        assert!(matches!(stage.step, StageStep::Fitting));
        // The recording is on the clip's clock (a sample at t saw clip time t): it starts a frame after the
        // countdown ended and spans two cycles.
        let first = rec.samples[0].time;
        assert!((first - (stage.record_start + dt)).abs() < 1e-9, "{first}");
        let span = rec.samples.last().unwrap().time - stage.record_start;
        assert!((span - 2.0 * stage.period()).abs() < 2.0 * dt, "{span}");
    }

    #[test]
    fn a_hand_that_does_not_move_fails_the_bend_range_with_the_fingers_named() {
        let clip = biped_walk(60.0);
        let settings = PuppetrySettings {
            bend_range_seconds: 0.1,
            ..Default::default()
        };
        let mut stage = Stage::for_clip(StageStep::OpenHand(0.1), &clip, 0);
        let mut last = StageEvent::None;
        for i in 0..20 {
            let e = stage.advance(1.0 / 60.0, &[sample(f64::from(i) / 60.0, 0.5)], &settings);
            if e != StageEvent::None {
                last = e;
            }
        }
        let StageEvent::BendRangeFailed(msg) = last else {
            panic!("{last:?}")
        };
        assert!(msg.contains("index") && msg.contains("middle"), "{msg}");
        assert!(matches!(stage.step, StageStep::Failed(_)));
    }
}
