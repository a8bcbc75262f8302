//! Glove recordings: the CSV format of `docs/formats.md`, a writer, a reader with line-numbered errors
//! (`read`), and replay at real time or as fast as possible, looping or not.
//!
//! Columns: `time_s`, `thumb,index,middle,ring,pinky` (raw bend 0..=63; decimals allowed), `x,y,z` (wrist
//! position, metres), `yaw,pitch,roll` (degrees), `buttons` (bit mask), `joy_x,joy_y` (a thumb joystick, -1..=1).
//! Extra columns are ignored; missing or empty wrist, button and joystick columns mean "not tracked" (files
//! written before the joystick columns read as they did).

use crate::sample::{GloveSample, RAW_BEND_MAX};
use std::io::{BufRead, Write};
use std::path::Path;

mod error;
mod read;

pub use error::{HEADER, RecordingError};
pub use read::MAX_LINE_BYTES;
use read::{BoundedLines, Columns, Row, check_timing};

pub use crate::validity::{MAX_ANGLE_DEG, MAX_GAP_S, MAX_POSITION_M, MAX_TIME_S};

/// A glove recording in memory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Samples in time order.
    pub samples: Vec<GloveSample>,
}

impl Recording {
    /// Duration from the first to the last sample, seconds.
    pub fn duration(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.time - a.time,
            _ => 0.0,
        }
    }

    /// Mean sample interval, seconds (1/60 for fewer than two samples).
    pub fn mean_interval(&self) -> f64 {
        if self.samples.len() < 2 {
            1.0 / 60.0
        } else {
            self.duration() / (self.samples.len() - 1) as f64
        }
    }

    /// Read a recording file.
    ///
    /// # Errors
    /// I/O errors, a missing column, or the first bad value, with its line number.
    pub fn load(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
        let path = path.as_ref();
        // A regular file of at most 1 GiB (`files::MAX_INPUT_BYTES`): a FIFO, a device or a huge sparse file is
        // refused before reading.
        let file =
            crate::files::open_input(path, crate::files::MAX_INPUT_BYTES).map_err(|source| {
                RecordingError::Io {
                    path: path.to_owned(),
                    source,
                }
            })?;
        Self::read(std::io::BufReader::new(file), path)
    }

    /// Read a recording from any reader; `path` names it in errors.
    ///
    /// # Errors
    /// As [`Recording::load`].
    pub fn read(reader: impl BufRead, path: &Path) -> Result<Recording, RecordingError> {
        let mut lines = BoundedLines::new(reader);
        let io = |source| RecordingError::Io {
            path: path.to_owned(),
            source,
        };
        let columns = Columns::read_header(&mut lines, path)?;
        let mut samples: Vec<GloveSample> = Vec::new();
        for (n, line) in lines {
            let line = line.map_err(io)?;
            let t = line.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let row = Row {
                columns: &columns,
                cells: t.split(',').map(str::trim).collect(),
                line: n + 1,
                path,
            };
            samples.push(row.sample(samples.last())?);
        }
        if samples.is_empty() {
            return Err(RecordingError::NoSamples {
                path: path.to_owned(),
            });
        }
        check_timing(&samples, path)?;
        Ok(Recording { samples })
    }

    /// Check that the recording is one the reader reads back ([`Recording::read`]): at least one sample, each
    /// within the sample ranges and the time rules of [`crate::validity`], times in seconds. `path` names it in
    /// errors.
    ///
    /// # Errors
    /// The first sample that breaks a rule, or the timing.
    pub fn validate(&self, path: &Path) -> Result<(), RecordingError> {
        if self.samples.is_empty() {
            return Err(RecordingError::NoSamples {
                path: path.to_owned(),
            });
        }
        let mut clock = crate::validity::SampleClock::new();
        for (index, s) in self.samples.iter().enumerate() {
            clock
                .admit(s)
                .map_err(|problem| RecordingError::Unsavable {
                    path: path.to_owned(),
                    index,
                    problem,
                })?;
        }
        check_timing(&self.samples, path)
    }

    /// Write the recording to a file, atomically (a failure leaves the old file; see [`crate::files`]). A
    /// recording the reader would refuse ([`Recording::validate`]) is not written.
    ///
    /// # Errors
    /// A recording that could not be read back, and I/O errors.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), RecordingError> {
        let path = path.as_ref();
        self.validate(path)?;
        let io = |source| RecordingError::Io {
            path: path.to_owned(),
            source,
        };
        crate::files::write_file_with(path, |out| {
            let mut w = RecordingWriter::new(out)?;
            for s in &self.samples {
                w.write(s)?;
            }
            w.flush()
        })
        .map_err(io)
    }
}

fn trim_number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_owned()
        } else {
            s.to_owned()
        }
    } else {
        s
    }
}

/// Writes samples as CSV rows, header first. Each row is written whole; call [`RecordingWriter::flush`] (or
/// drop) to push it to the file.
pub struct RecordingWriter<W: Write> {
    out: W,
}

impl<W: Write> RecordingWriter<W> {
    /// Start a recording: writes the header.
    ///
    /// # Errors
    /// I/O errors.
    pub fn new(mut out: W) -> std::io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(RecordingWriter { out })
    }

    /// Write one sample as a row. Bends are written as `bend * 63`, so a P5's raw values stay integers.
    ///
    /// # Errors
    /// I/O errors, and a sample out of the ranges of [`GloveSample::check`] (`InvalidData`; nothing is
    /// written): a recording never holds `NaN` or `inf`.
    pub fn write(&mut self, s: &GloveSample) -> std::io::Result<()> {
        s.check()
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        let mut row = trim_number(s.time, 6);
        for b in s.bends {
            row.push(',');
            row.push_str(&trim_number(f64::from(b) * f64::from(RAW_BEND_MAX), 3));
        }
        match s.wrist {
            Some(w) => {
                for p in w.position {
                    row.push(',');
                    row.push_str(&trim_number(f64::from(p), 5));
                }
                match w.orientation {
                    Some(o) => {
                        for a in [o.yaw, o.pitch, o.roll] {
                            row.push(',');
                            row.push_str(&trim_number(f64::from(a), 3));
                        }
                    }
                    None => row.push_str(",,,"),
                }
            }
            None => row.push_str(",,,,,,"),
        }
        row.push(',');
        row.push_str(&s.buttons.0.to_string());
        match s.joystick {
            Some(j) => {
                for a in j {
                    row.push(',');
                    row.push_str(&trim_number(f64::from(a), 4));
                }
            }
            None => row.push_str(",,"),
        }
        writeln!(self.out, "{row}")
    }

    /// Flush buffered rows.
    ///
    /// # Errors
    /// I/O errors.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Replays a recording against a clock: ask for the samples due by a given time
/// ([`Replayer::next_due`]), or read it as a looped finger cycle at any time ([`Replayer::cycle_sample`]).
///
/// Time 0 of the replay is the recording's first sample, or with [`Replayer::on_recorded_clock`] time 0 of
/// the recording itself (a saved trial's samples are stamped on the trial's clock and replay on it exactly).
/// With looping, the recording repeats with one mean sample interval between its last sample and the next
/// first sample, and times keep increasing.
#[derive(Clone, Debug)]
pub struct Replayer {
    recording: Recording,
    looping: bool,
    next: usize,
    offset: f64,
    recorded_clock: bool,
}

impl Replayer {
    /// A replayer at the start of `recording`.
    pub fn new(recording: Recording, looping: bool) -> Self {
        Replayer {
            recording,
            looping,
            next: 0,
            offset: 0.0,
            recorded_clock: false,
        }
    }

    /// Replay on the recording's own clock: a sample stamped `t` is due at `t` seconds of replay, and keeps its
    /// time.
    #[must_use]
    pub fn on_recorded_clock(mut self) -> Self {
        self.recorded_clock = true;
        self
    }

    /// The sample at `t` seconds into a loop of `window` (whole cycles of a mimicked clip, see
    /// [`CycleWindow`]): bends interpolated between the two samples around it and rounded to the 6 bits a P5
    /// reports; the wrist, buttons and time are left for the caller (a bot steering with its wrist). `None`
    /// for a recording with fewer than two samples.
    pub fn cycle_sample(&self, window: CycleWindow, t: f64) -> Option<GloveSample> {
        let s = &self.recording.samples;
        if s.len() < 2 {
            return None;
        }
        let want = s[0].time + (window.start + t.rem_euclid(window.length.max(1e-6)));
        let i = s.partition_point(|x| x.time <= want).clamp(1, s.len() - 1);
        let (a, b) = (&s[i - 1], &s[i]);
        let f = if b.time > a.time {
            ((want - a.time) / (b.time - a.time)).clamp(0.0, 1.0) as f32
        } else {
            0.0
        };
        let bends = std::array::from_fn(|k| {
            let v = a.bends[k] + (b.bends[k] - a.bends[k]) * f;
            f32::from(crate::sample::quantize_bend(v)) / 63.0
        });
        Some(GloveSample::from_bends(want, bends))
    }

    /// The recording.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// Whether every sample has been handed out (never, when looping).
    pub fn finished(&self) -> bool {
        !self.looping && self.next >= self.recording.samples.len()
    }

    /// Length of one pass, including the gap before the loop restarts: at least one 60 Hz frame, so a
    /// recording whose samples share one timestamp still advances the replay clock.
    fn period(&self) -> f64 {
        (self.recording.duration() + self.recording.mean_interval()).max(1.0 / 60.0)
    }

    /// Hand out, in order, the next sample due at or before `elapsed` seconds of replay, with its time
    /// rewritten onto the replay clock. Call until it returns `None`.
    pub fn next_due(&mut self, elapsed: f64) -> Option<GloveSample> {
        let samples = &self.recording.samples;
        if samples.is_empty() {
            return None;
        }
        if self.next >= samples.len() {
            if !self.looping {
                return None;
            }
            self.next = 0;
            self.offset += self.period();
        }
        let t0 = if self.recorded_clock {
            0.0
        } else {
            samples[0].time
        };
        let s = samples[self.next];
        let at = s.time - t0 + self.offset;
        if at <= elapsed + 1e-9 {
            self.next += 1;
            let mut out = s;
            out.time = at;
            Some(out)
        } else {
            None
        }
    }

    /// The next sample regardless of the clock (as fast as possible), or `None` at the end.
    pub fn next_sample(&mut self) -> Option<GloveSample> {
        self.next_due(f64::INFINITY)
    }
}

/// The part of a mimicry recording a bot loops: whole cycles of the clip, from the third (the first two are
/// the player settling in).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleWindow {
    /// Seconds after the recording's first sample where the loop starts.
    pub start: f64,
    /// Seconds of one pass of the loop (a whole number of cycles).
    pub length: f64,
}

impl CycleWindow {
    /// Whole cycles of `period` seconds in a recording of `duration` seconds, from the third cycle (or the
    /// second quarter of a short recording); at least one cycle.
    pub fn whole_cycles(duration: f64, period: f64) -> Self {
        let start = (2.0 * period).min(duration * 0.25);
        let cycles = ((duration - start) / period).floor().max(1.0);
        CycleWindow {
            start,
            length: cycles * period,
        }
    }
}

/// `sample` as a recording CSV keeps it (times to the microsecond, angles and positions as written), so that
/// what a live source hands out and what its saved recording replays are the same numbers. A sample a recording
/// cannot hold (see [`crate::validity`]) is returned unchanged: the recorder refuses it when it is saved.
pub fn as_written(sample: &GloveSample) -> GloveSample {
    let mut w = RecordingWriter { out: Vec::new() };
    if w.write(sample).is_err() {
        return *sample;
    }
    let bytes = [HEADER.as_bytes(), b"\n", &w.out].concat();
    Recording::read(std::io::Cursor::new(bytes), Path::new("memory"))
        .ok()
        .and_then(|r| r.samples.first().copied())
        .unwrap_or(*sample)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{Buttons, Orientation, WristPose};

    fn read(text: &str) -> Result<Recording, RecordingError> {
        Recording::read(text.as_bytes(), Path::new("rec.csv"))
    }

    #[test]
    fn round_trips_through_csv() {
        let mut a = GloveSample::from_raw_bends(0.0, [1, 2, 3, 4, 63]);
        a.wrist = Some(WristPose {
            position: [0.1, -0.02, 0.3],
            orientation: Some(Orientation {
                yaw: 12.5,
                pitch: -3.0,
                roll: 0.25,
            }),
        });
        a.buttons = Buttons(5);
        a.joystick = Some([-0.25, 1.0]);
        let b = GloveSample::from_raw_bends(0.016667, [10, 20, 30, 40, 50]);
        let rec = Recording {
            samples: vec![a, b],
        };
        let mut w = RecordingWriter::new(Vec::new()).unwrap();
        for s in &rec.samples {
            w.write(s).unwrap();
        }
        let text = String::from_utf8(w.into_inner()).unwrap();
        assert!(text.starts_with(HEADER));
        assert!(
            text.contains("\n0,1,2,3,4,63,0.1,-0.02,0.3,12.5,-3,0.25,5,-0.25,1\n"),
            "{text}"
        );
        assert!(
            text.contains("\n0.016667,10,20,30,40,50,,,,,,,0,,\n"),
            "{text}"
        );
        let back = read(&text).unwrap();
        assert_eq!(back.samples[0].raw_bends, a.raw_bends);
        assert_eq!(back.samples[0].wrist, a.wrist);
        assert_eq!(back.samples[0].buttons, a.buttons);
        assert_eq!(back.samples[0].joystick, a.joystick);
        assert_eq!(back.samples[1].wrist, None);
        assert_eq!(back.samples[1].joystick, None);
        // A joystick out of range names its column and line.
        let e = read(&format!("{HEADER}\n0,1,2,3,4,5,,,,,,,0,1.5,0\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rec.csv:2") && e.contains("joy_x") && e.contains("-1..=1"),
            "{e}"
        );
    }

    #[test]
    fn extra_and_missing_optional_columns() {
        let rec = read("# comment\nTIME_S,index,middle,ring,pinky,thumb,label\n0,1,2,3,4,5,a\n0.5,6,7,8,9,10.5,b\n").unwrap();
        assert_eq!(rec.samples.len(), 2);
        assert_eq!(rec.samples[0].raw_bends, [5, 1, 2, 3, 4]);
        assert_eq!(rec.samples[1].raw_bends[0], 11);
        assert!(rec.samples.iter().all(|s| s.wrist.is_none()));
        assert!((rec.duration() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn bad_rows_name_their_line() {
        let h = format!("{HEADER}\n");
        let e = read(&format!("{h}0,1,2,3,4,5,,,,,,,0\n0.1,1,2,x,4,5,,,,,,,0\n"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "rec.csv:3: column `middle`: \"x\" is not a finite number"
        );
        let e = read(&format!("{h}0,1,2,3,4,99\n")).unwrap_err().to_string();
        assert!(
            e.contains("rec.csv:2") && e.contains("outside 0..=63"),
            "{e}"
        );
        let e = read(&format!("{h}1,1,2,3,4,5\n0.5,1,2,3,4,5\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("rec.csv:3") && e.contains("goes back"), "{e}");
        let e = read(&format!("{h}0,1,2,3\n")).unwrap_err().to_string();
        assert!(e.contains("missing bend"), "{e}");
        let e = read("time_s,index,middle\n").unwrap_err().to_string();
        assert!(e.contains("no `thumb` column"), "{e}");
        assert!(matches!(read(""), Err(RecordingError::Empty { .. })));
        assert!(matches!(read(&h), Err(RecordingError::NoSamples { .. })));
        let e = read(&format!("{h}0,1,2,3,4,5,,,,,,,300\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("button mask"), "{e}");
        let e = read(&format!("{h}NaN,1,2,3,4,5\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("time_s"), "{e}");
    }

    #[test]
    fn replays_on_a_clock_and_loops() {
        let rec = Recording {
            samples: (0..3)
                .map(|i| GloveSample::from_raw_bends(10.0 + f64::from(i) * 0.1, [i as u8; 5]))
                .collect(),
        };
        let mut r = Replayer::new(rec.clone(), false);
        assert_eq!(r.next_due(0.0).unwrap().time, 0.0);
        assert!(r.next_due(0.05).is_none());
        assert!((r.next_due(0.1).unwrap().time - 0.1).abs() < 1e-9);
        assert!(r.next_due(0.15).is_none());
        assert!(r.next_sample().is_some());
        assert!(r.next_sample().is_none());
        assert!(r.finished());

        let mut l = Replayer::new(rec, true);
        let times: Vec<f64> = std::iter::from_fn(|| l.next_due(0.65))
            .map(|s| s.time)
            .collect();
        assert_eq!(times.len(), 7);
        assert!((times[3] - 0.3).abs() < 1e-9, "{times:?}");
        assert!(times.windows(2).all(|w| w[1] > w[0]));
        assert!(!l.finished());
    }

    #[test]
    fn replays_on_the_recorded_clock() {
        let rec = Recording {
            samples: (0..3)
                .map(|i| GloveSample::from_raw_bends(0.5 + f64::from(i) * 0.1, [i as u8; 5]))
                .collect(),
        };
        let mut r = Replayer::new(rec, false).on_recorded_clock();
        assert!(r.next_due(0.4).is_none(), "stamped 0.5: not due at 0.4");
        assert_eq!(r.next_due(0.5).unwrap().time, 0.5);
        assert!((r.next_due(0.61).unwrap().time - 0.6).abs() < 1e-12);
        assert!(r.next_due(0.61).is_none());
    }

    #[test]
    fn cycle_samples_loop_whole_cycles_and_interpolate() {
        // A 1 s cycle recorded for 8 s at 10 Hz, starting at 100 s: index bend = phase.
        let rec = Recording {
            samples: (0..=80)
                .map(|i| {
                    let t = f64::from(i) * 0.1;
                    let mut bends = [0.0; 5];
                    bends[1] = t.rem_euclid(1.0) as f32 * 0.9;
                    GloveSample::from_bends(100.0 + t, bends)
                })
                .collect(),
        };
        let window = CycleWindow::whole_cycles(rec.duration(), 1.0);
        assert_eq!(window.start, 2.0);
        assert_eq!(window.length, 6.0);
        let r = Replayer::new(rec, true);
        let at = |t| r.cycle_sample(window, t).unwrap().bends[1];
        // Interpolated between samples and rounded to 6 bits.
        assert!((at(0.25) - (0.225f32 * 63.0).round() / 63.0).abs() < 1e-6);
        // The loop repeats after six cycles, and at any cycle it is the same phase.
        assert_eq!(at(0.25), at(6.25));
        assert_eq!(at(0.25), at(1.25));
        assert!(at(0.75) > at(0.25));
        let short = Replayer::new(Recording { samples: vec![] }, true);
        assert!(short.cycle_sample(window, 0.0).is_none());
    }

    #[test]
    fn as_written_is_what_a_recording_reads_back() {
        let mut s = GloveSample::from_bends(1.234_567_89, [0.1, 0.2, 0.3, 0.4, 0.5]);
        s.wrist = Some(WristPose {
            position: [0.1234567, 0.0, 0.3],
            orientation: Some(Orientation {
                yaw: 12.345678,
                pitch: 0.0,
                roll: 0.0,
            }),
        });
        let w = as_written(&s);
        assert_eq!(as_written(&w), w, "writing again changes nothing");
        assert!((w.time - s.time).abs() < 1e-5);
        assert_eq!(w.raw_bends, s.raw_bends);
    }

    #[test]
    fn hostile_timing_and_values_are_explained() {
        let read = |text: &str| Recording::read(text.as_bytes(), Path::new("r.csv"));
        let head = "time_s,thumb,index,middle,ring,pinky,x,y,z,yaw,pitch,roll\n";
        // A byte-order mark is ignored.
        let ok = read(&format!("\u{feff}{head}0,1,2,3,4,5,0,0,0,0,0,0\n")).unwrap();
        assert_eq!(ok.samples.len(), 1);
        // Other separators are named.
        let e = read("time_s;thumb;index;middle;ring;pinky\n0;1;2;3;4;5\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("semicolons") && e.contains("r.csv:1"), "{e}");
        let e = read("time_s\tthumb\tindex\n").unwrap_err().to_string();
        assert!(e.contains("tabs"), "{e}");
        // A wrist value that is finite as f64 but not as f32 is refused.
        let e = read(&format!("{head}0,1,2,3,4,5,0,1e39,0,0,0,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(":2:") && e.contains("`y`"), "{e}");
        let e = read(&format!("{head}0,1,2,3,4,5,0,0,0,1e39,0,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`yaw`"), "{e}");
        // Epoch seconds, a long gap, milliseconds.
        let e = read(&format!("{head}1765800000000,1,2,3,4,5,0,0,0,0,0,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("epoch"), "{e}");
        let e = read(&format!(
            "{head}0,1,2,3,4,5,0,0,0,0,0,0\n1000000,1,2,3,4,5,0,0,0,0,0,0\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains(":3:") && e.contains("skip"), "{e}");
        let ms: String = (0..10)
            .map(|i| format!("{},1,2,3,4,5\n", f64::from(i) * 16.7))
            .collect();
        let e = read(&format!("time_s,thumb,index,middle,ring,pinky\n{ms}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("milliseconds"), "{e}");
    }

    #[test]
    fn a_loop_of_equal_timestamps_advances() {
        let samples = vec![GloveSample::from_bends(2.0, [0.5; 5]); 3];
        let mut r = Replayer::new(Recording { samples }, true);
        let mut n = 0;
        while r.next_due(1.0).is_some() {
            n += 1;
            assert!(n < 1000, "the replay clock does not advance");
        }
        // One pass per 60 Hz frame, three samples a pass, for one second.
        assert!((150..=200).contains(&n), "{n}");
    }
}
