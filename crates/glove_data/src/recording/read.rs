//! Reading a recording: its lines (each bounded), the header's columns found by name, and each row's values
//! checked with the file, line and column named; the timing check of a whole recording.

use super::error::RecordingError;
use crate::sample::{
    Buttons, FINGER_COUNT, Finger, GloveSample, Orientation, RAW_BEND_MAX, WristPose,
};
use crate::validity::{MAX_ANGLE_DEG, MAX_GAP_S, MAX_POSITION_M, MAX_TIME_S};
use std::io::BufRead;
use std::path::Path;

/// The longest line a recording may hold, bytes: a row is under 100; a line without end (`/dev/zero`, a
/// binary file) is refused at this length rather than read into memory.
pub const MAX_LINE_BYTES: usize = 4096;

/// A reader's lines, numbered from 0, each at most [`MAX_LINE_BYTES`] (a longer one is an `InvalidData` error
/// and ends the reading).
pub(super) struct BoundedLines<R> {
    reader: R,
    line: usize,
    done: bool,
}

impl<R> BoundedLines<R> {
    pub(super) fn new(reader: R) -> Self {
        BoundedLines {
            reader,
            line: 0,
            done: false,
        }
    }
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    type Item = (usize, std::io::Result<String>);

    fn next(&mut self) -> Option<Self::Item> {
        use std::io::Read;
        if self.done {
            return None;
        }
        let n = self.line;
        self.line += 1;
        let mut bytes = Vec::new();
        let limit = (MAX_LINE_BYTES + 1) as u64;
        match (&mut self.reader).take(limit).read_until(b'\n', &mut bytes) {
            Ok(0) => None,
            Err(e) => {
                self.done = true;
                Some((n, Err(e)))
            }
            Ok(_) if bytes.len() > MAX_LINE_BYTES && !bytes.ends_with(b"\n") => {
                self.done = true;
                Some((
                    n,
                    Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "line {} is longer than {MAX_LINE_BYTES} bytes; this is not a glove recording (CSV)",
                            n + 1
                        ),
                    )),
                ))
            }
            Ok(_) => {
                while bytes.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
                    bytes.pop();
                }
                Some((
                    n,
                    String::from_utf8(bytes).map_err(|_| {
                        std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            format!("line {} is not UTF-8 text", n + 1),
                        )
                    }),
                ))
            }
        }
    }
}

/// The columns of a recording, found by name in its header.
pub(super) struct Columns {
    names: Vec<String>,
    time: usize,
    fingers: Vec<usize>,
    position: [Option<usize>; 3],
    angles: [Option<usize>; 3],
    buttons: Option<usize>,
    joystick: [Option<usize>; 2],
}

impl Columns {
    /// The header: the first line that is not blank or a comment, comma-separated, with the time and the
    /// five fingers.
    pub(super) fn read_header(
        lines: &mut impl Iterator<Item = (usize, std::io::Result<String>)>,
        path: &Path,
    ) -> Result<Columns, RecordingError> {
        let (header_line, header) = loop {
            match lines.next() {
                None => {
                    return Err(RecordingError::Empty {
                        path: path.to_owned(),
                    });
                }
                Some((n, line)) => {
                    let line = line.map_err(|source| RecordingError::Io {
                        path: path.to_owned(),
                        source,
                    })?;
                    // A byte-order mark (spreadsheets write one) is not part of the first column's name.
                    let t = line.trim_start_matches('\u{feff}').trim();
                    if !t.is_empty() && !t.starts_with('#') {
                        break (n + 1, t.to_owned());
                    }
                }
            }
        };
        if !header.contains(',') {
            for (raw, separator) in [(';', "semicolons"), ('\t', "tabs"), ('|', "bars")] {
                if header.contains(raw) {
                    return Err(RecordingError::Separator {
                        path: path.to_owned(),
                        line: header_line,
                        separator: separator.into(),
                        raw,
                    });
                }
            }
        }
        let names: Vec<String> = header
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect();
        let find = |name: &str| names.iter().position(|c| c == name);
        let need = |name: &str| {
            find(name).ok_or_else(|| RecordingError::MissingColumn {
                path: path.to_owned(),
                line: header_line,
                column: name.to_owned(),
            })
        };
        Ok(Columns {
            time: need("time_s")?,
            fingers: Finger::ALL
                .iter()
                .map(|f| need(f.name()))
                .collect::<Result<_, _>>()?,
            position: [find("x"), find("y"), find("z")],
            angles: [find("yaw"), find("pitch"), find("roll")],
            buttons: find("buttons"),
            joystick: [find("joy_x"), find("joy_y")],
            names,
        })
    }
}

/// One data row of a recording, with what names it in errors.
pub(super) struct Row<'a> {
    pub(super) columns: &'a Columns,
    pub(super) cells: Vec<&'a str>,
    pub(super) line: usize,
    pub(super) path: &'a Path,
}

impl Row<'_> {
    fn bad(&self, col: usize, problem: String) -> RecordingError {
        RecordingError::BadValue {
            path: self.path.to_owned(),
            line: self.line,
            column: self.columns.names[col].clone(),
            problem,
        }
    }

    fn cell(&self, col: usize) -> &str {
        self.cells.get(col).copied().unwrap_or("")
    }

    /// A cell's finite number, `None` when it is empty.
    fn number(&self, col: usize) -> Result<Option<f64>, RecordingError> {
        let c = self.cell(col);
        if c.is_empty() {
            return Ok(None);
        }
        match c.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(self.bad(col, format!("{c:?} is not a finite number"))),
        }
    }

    /// The row as a sample, checked against the previous one.
    pub(super) fn sample(&self, prev: Option<&GloveSample>) -> Result<GloveSample, RecordingError> {
        let time = self.time(prev)?;
        let mut bends = [0.0f32; FINGER_COUNT];
        for (i, &col) in self.columns.fingers.iter().enumerate() {
            let v = self
                .number(col)?
                .ok_or_else(|| self.bad(col, "missing bend".into()))?;
            if !(0.0..=f64::from(RAW_BEND_MAX)).contains(&v) {
                return Err(self.bad(col, format!("bend {v} is outside 0..=63")));
            }
            bends[i] = (v / f64::from(RAW_BEND_MAX)) as f32;
        }
        let mut sample = GloveSample::from_bends(time, bends);
        sample.wrist = self.wrist()?;
        if let Some(col) = self.columns.buttons {
            let c = self.cell(col);
            if !c.is_empty() {
                let b = c
                    .parse::<u8>()
                    .map_err(|_| self.bad(col, format!("{c:?} is not a button mask 0..=255")))?;
                sample.buttons = Buttons(b);
            }
        }
        sample.joystick = self.joystick()?;
        Ok(sample)
    }

    /// The row's time: present, not an epoch timestamp, never back from the previous row, no long gap.
    fn time(&self, prev: Option<&GloveSample>) -> Result<f64, RecordingError> {
        let col = self.columns.time;
        let time = self
            .number(col)?
            .ok_or_else(|| self.bad(col, "missing time".into()))?;
        if time.abs() > MAX_TIME_S {
            return Err(self.bad(
                col,
                format!(
                    "time {time:.6e} s is beyond {MAX_TIME_S:.0e} s: it looks like an epoch timestamp; write \
                     seconds from the start of the recording (subtract the first time)"
                ),
            ));
        }
        if let Some(prev) = prev {
            if time < prev.time {
                return Err(self.bad(
                    col,
                    format!(
                        "time {time} goes back from {} on the previous row",
                        prev.time
                    ),
                ));
            }
            if time - prev.time > MAX_GAP_S {
                return Err(self.bad(
                    col,
                    format!(
                        "time {time:.3} s comes {:.1} s after the previous row, more than the {MAX_GAP_S:.0} s \
                         a recording may skip; split it into two recordings, or check that the times are \
                         in seconds",
                        time - prev.time
                    ),
                ));
            }
        }
        Ok(time)
    }

    /// The joystick, when both its columns have values (each within -1..=1).
    fn joystick(&self) -> Result<Option<[f32; 2]>, RecordingError> {
        let mut axes = [0.0f32; 2];
        for (axis, col) in axes.iter_mut().zip(self.columns.joystick) {
            let Some(col) = col else { return Ok(None) };
            let Some(v) = self.number(col)? else {
                return Ok(None);
            };
            if !(-1.0..=1.0).contains(&v) {
                return Err(self.bad(col, format!("joystick axis {v} is outside -1..=1")));
            }
            *axis = v as f32;
        }
        Ok(Some(axes))
    }

    /// The wrist, when all three position columns have values (its orientation when all three angles do).
    fn wrist(&self) -> Result<Option<WristPose>, RecordingError> {
        let read = |cols: &[Option<usize>; 3]| -> Result<Vec<Option<f64>>, RecordingError> {
            cols.iter()
                .map(|c| c.map_or(Ok(None), |c| self.number(c)))
                .collect()
        };
        let (pos, ang) = (read(&self.columns.position)?, read(&self.columns.angles)?);
        for (k, v) in pos.iter().enumerate() {
            if let (Some(v), Some(col)) = (v, self.columns.position[k])
                && v.abs() > MAX_POSITION_M
            {
                return Err(self.bad(
                    col,
                    format!("wrist position {v:.3e} m is beyond {MAX_POSITION_M} m"),
                ));
            }
        }
        for (k, v) in ang.iter().enumerate() {
            if let (Some(v), Some(col)) = (v, self.columns.angles[k])
                && v.abs() > MAX_ANGLE_DEG
            {
                return Err(self.bad(
                    col,
                    format!("wrist angle {v:.3e} degrees is beyond {MAX_ANGLE_DEG}"),
                ));
            }
        }
        let (Some(x), Some(y), Some(z)) = (pos[0], pos[1], pos[2]) else {
            return Ok(None);
        };
        let orientation = match (ang[0], ang[1], ang[2]) {
            (Some(yaw), Some(pitch), Some(roll)) => Some(Orientation {
                yaw: yaw as f32,
                pitch: pitch as f32,
                roll: roll as f32,
            }),
            _ => None,
        };
        Ok(Some(WristPose {
            position: [x as f32, y as f32, z as f32],
            orientation,
        }))
    }
}

/// A glove samples at tens of Hz: a median step of a second or more is milliseconds written as seconds.
pub(super) fn check_timing(samples: &[GloveSample], path: &Path) -> Result<(), RecordingError> {
    if samples.len() >= 3 {
        let mut steps: Vec<f64> = samples.windows(2).map(|w| w[1].time - w[0].time).collect();
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        if median >= 1.0 {
            return Err(RecordingError::Timing {
                path: path.to_owned(),
                problem: format!(
                    "time_s steps by {median:.3} s from row to row (a glove sends tens of samples a second): the \
                     times look like milliseconds; divide them by 1000"
                ),
            });
        }
    }
    Ok(())
}
