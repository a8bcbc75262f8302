//! The results file of an evaluation session: one CSV row per timed trial, through the `csv` crate and serde.
//!
//! Format 2 (`docs/evaluation.md`): a first line `# glove-games results, format 2`, the header row
//! [`RESULTS_HEADER`], then the rows. Text cells are kept exactly (quoted where they hold a comma, a quote or a
//! line break); columns are found by their header name, in any order, and extra columns are ignored. A file of
//! format 1 (the same header without the first line, written before text cells were quoted) still reads; a file
//! of a later format is refused, never misread. A last row without its newline is a write that a crash
//! interrupted: it is set apart ([`ResultsFile::incomplete`]) and its trial is run again.

use crate::game::TrialResult;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// The header of a results file.
pub const RESULTS_HEADER: &str = "participant,condition,trial,input,game,level,seed,time_s,collisions,reached_goal,obstacles_cleared,obstacles_total,hit,timed_out,frames";

/// The results format this build writes.
pub const RESULTS_FORMAT: u32 = 2;

/// The first line of a results file of [`RESULTS_FORMAT`].
pub const FORMAT_LINE: &str = "# glove-games results, format 2";

const FORMAT_PREFIX: &str = "# glove-games results, format ";

/// Why a results file cannot be read.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ResultsError {
    /// The first lines are not a results file's.
    #[error(
        "{path}:1: this is not a glove-games results file: it starts with `{FORMAT_LINE}` and the header {RESULTS_HEADER}"
    )]
    NotResults {
        /// The file.
        path: String,
    },
    /// A results file of a format this build does not know.
    #[error(
        "{path}:1: results format {found} was written by another version of glove-games; this build reads formats 1 and {RESULTS_FORMAT} (update glove-games to read it)"
    )]
    Format {
        /// The file.
        path: String,
        /// The format it says.
        found: String,
    },
    /// A row that does not parse.
    #[error("{path}:{line}: {message}")]
    Row {
        /// The file.
        path: String,
        /// Line, 1-based.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// What a results file holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResultsFile {
    /// Complete rows.
    pub rows: Vec<TrialResult>,
    /// A trailing partial row, if a write was interrupted.
    pub incomplete: Option<String>,
    /// The file's format (1 or [`RESULTS_FORMAT`]; an empty text is the current one).
    pub format: u32,
}

/// One row, in the file's column order and names.
#[derive(Debug, Serialize, Deserialize)]
struct Row {
    participant: String,
    condition: String,
    trial: u32,
    input: String,
    game: String,
    level: String,
    seed: u64,
    #[serde(serialize_with = "milliseconds", deserialize_with = "duration")]
    time_s: f64,
    collisions: u32,
    reached_goal: bool,
    obstacles_cleared: u32,
    obstacles_total: u32,
    hit: Option<bool>,
    timed_out: bool,
    frames: u64,
}

/// Times are written to the millisecond (the clock's resolution at 60 Hz is 17 ms), as format 1 wrote them.
fn milliseconds<S: serde::Serializer>(t: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{t:.3}"))
}

fn duration<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let text = String::deserialize(d)?;
    let t: f64 = text
        .trim()
        .parse()
        .map_err(|_| serde::de::Error::custom(format!("time_s {text:?} is not a number")))?;
    if !t.is_finite() || t < 0.0 {
        return Err(serde::de::Error::custom(format!(
            "time_s {text:?} is not a duration"
        )));
    }
    Ok(t)
}

impl From<&TrialResult> for Row {
    fn from(r: &TrialResult) -> Self {
        Row {
            participant: r.participant.clone(),
            condition: r.condition.clone(),
            trial: r.trial,
            input: r.input.clone(),
            game: r.game.clone(),
            level: r.level.clone(),
            seed: r.seed,
            time_s: r.time_s,
            collisions: r.collisions,
            reached_goal: r.reached_goal,
            obstacles_cleared: r.obstacles_cleared,
            obstacles_total: r.obstacles_total,
            hit: r.hit,
            timed_out: r.timed_out,
            frames: r.frames,
        }
    }
}

impl From<Row> for TrialResult {
    fn from(r: Row) -> Self {
        TrialResult {
            game: r.game,
            level: r.level,
            input: r.input,
            seed: r.seed,
            participant: r.participant,
            condition: r.condition,
            trial: r.trial,
            time_s: r.time_s,
            collisions: r.collisions,
            reached_goal: r.reached_goal,
            obstacles_cleared: r.obstacles_cleared,
            obstacles_total: r.obstacles_total,
            hit: r.hit,
            timed_out: r.timed_out,
            frames: r.frames,
        }
    }
}

/// The first lines of a new results file: the format line and the header, each with its newline.
pub fn file_start() -> String {
    format!("{FORMAT_LINE}\n{RESULTS_HEADER}\n")
}

/// One result as its CSV line, newline included.
///
/// # Errors
/// Never in practice (every field is text or a number); kept for the writer's error type.
pub fn row_line(result: &TrialResult) -> Result<String, String> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.serialize(Row::from(result)).map_err(|e| e.to_string())?;
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| e.to_string())
}

/// Parse a results file's text (`path` names it in errors).
///
/// # Errors
/// A file that is not a results file, of a later format, or with a row that does not parse (its line named).
pub fn parse_results(text: &str, path: &Path) -> Result<ResultsFile, ResultsError> {
    let name = path.display().to_string();
    if text.trim().is_empty() {
        return Ok(ResultsFile {
            format: RESULTS_FORMAT,
            ..Default::default()
        });
    }
    // A last line without its newline is a torn write.
    let (body, incomplete) = match text.rfind('\n') {
        _ if text.ends_with('\n') => (text, None),
        Some(i) => (&text[..=i], Some(text[i + 1..].to_owned())),
        None => (text, None),
    };
    let first = body.lines().next().unwrap_or_default().trim();
    let (format, skip) = match first.strip_prefix(FORMAT_PREFIX) {
        Some(n) if n.trim() == RESULTS_FORMAT.to_string() => (RESULTS_FORMAT, 1),
        Some(n) => {
            return Err(ResultsError::Format {
                path: name,
                found: n.trim().to_owned(),
            });
        }
        None if first.trim_start_matches('\u{feff}') == RESULTS_HEADER => (1, 0),
        None => return Err(ResultsError::NotResults { path: name }),
    };
    // The format line is skipped by hand: csv's comment option would also swallow a row whose first cell starts
    // with '#'.
    let rest = if skip == 1 {
        &body[body.find('\n').map_or(body.len(), |i| i + 1)..]
    } else {
        body
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(rest.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| ResultsError::Row {
            path: name.clone(),
            line: 1 + skip,
            message: e.to_string(),
        })?
        .clone();
    for column in RESULTS_HEADER.split(',') {
        if !headers.iter().any(|h| h.trim() == column) {
            return Err(ResultsError::Row {
                path: name,
                line: 1 + skip,
                message: format!("no `{column}` column (the header is {RESULTS_HEADER})"),
            });
        }
    }
    let mut rows = Vec::new();
    for record in reader.deserialize::<Row>() {
        let row = record.map_err(|e| {
            let line = e.position().map_or(0, csv::Position::line) + skip;
            let message = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => match err.field() {
                    Some(k) => format!(
                        "column `{}`: {}",
                        headers.get(k as usize).unwrap_or("?"),
                        err.kind()
                    ),
                    None => err.kind().to_string(),
                },
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => {
                    format!("{len} cells where the header has {expected_len}")
                }
                _ => e.to_string(),
            };
            ResultsError::Row {
                path: name.clone(),
                line,
                message,
            }
        })?;
        rows.push(TrialResult::from(row));
    }
    Ok(ResultsFile {
        rows,
        incomplete,
        format,
    })
}

/// A maze trial's result for the tests: the glove bot, 41.25 s, 2 collisions, the goal reached.
#[cfg(test)]
pub(crate) fn example_row(participant: &str, condition: &str, trial: u32) -> TrialResult {
    TrialResult {
        game: "maze".into(),
        level: "Maze".into(),
        input: "glove-bot".into(),
        seed: 3,
        participant: participant.into(),
        condition: condition.into(),
        trial,
        time_s: 41.25,
        collisions: 2,
        reached_goal: true,
        obstacles_cleared: 0,
        obstacles_total: 0,
        hit: None,
        timed_out: false,
        frames: 2475,
    }
}

#[cfg(test)]
mod tests;
