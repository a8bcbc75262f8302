//! Evaluation sessions (the paper's experiment): participants, conditions in a counterbalanced order, an
//! untimed practice per condition, then timed maze trials, every finished trial appended to a CSV results file
//! and flushed at once. A session that was interrupted resumes where it stopped: trials already in the results
//! file are not run again.
//!
//! Formats: `docs/evaluation.md`.

use crate::game::TrialResult;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The session file format's version.
pub const SESSION_VERSION: u32 = 1;

pub use crate::results::{RESULTS_HEADER, ResultsFile, parse_results};

/// An input condition of the experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Condition {
    /// The sensing glove (the puppetry controller).
    Glove,
    /// The keyboard baseline.
    Keyboard,
}

impl Condition {
    /// Lower-case name, as in results files.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Glove => "glove",
            Condition::Keyboard => "keyboard",
        }
    }
}

/// An evaluation session, from a RON file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// Format version ([`SESSION_VERSION`]).
    pub version: u32,
    /// Name, for the launcher.
    pub name: String,
    /// The level file (relative paths are relative to the session file's folder, then `assets/levels/`).
    pub level: String,
    /// Participant ids (letters, digits, `-` and `_`).
    pub participants: Vec<String>,
    /// The conditions; each participant gets them in a rotated order (participant `i` starts with condition
    /// `i mod n`), which counterbalances two conditions as AB, BA, AB, ...
    pub conditions: Vec<Condition>,
    /// Timed trials per participant and condition.
    pub trials: u32,
    /// Seconds of untimed practice before each condition's first trial (0: none).
    #[serde(default = "default_practice")]
    pub practice_seconds: f32,
    /// The results file (relative to the session file's folder).
    pub results: String,
    /// Save each trial's glove recording, path and calibration next to the results.
    #[serde(default = "default_true")]
    pub save_trials: bool,
    /// Ask the SUS and the raw NASA-TLX after each condition ([`crate::questionnaire`]).
    #[serde(default)]
    pub questionnaires: bool,
}

/// Check a participant id: letters, digits, `-` and `_` (it names files and CSV cells).
///
/// # Errors
/// What is wrong with it.
pub fn check_participant_id(p: &str) -> Result<(), String> {
    if p.is_empty()
        || !p
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(format!(
            "participant id {p:?} must be letters, digits, '-' or '_' (it names files and CSV cells)"
        ));
    }
    Ok(())
}

fn default_practice() -> f32 {
    60.0
}
fn default_true() -> bool {
    true
}

/// One trial of the plan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedTrial {
    /// Participant id.
    pub participant: String,
    /// Index of the participant in the session.
    pub participant_index: usize,
    /// Condition.
    pub condition: Condition,
    /// Trial number within the condition, 1-based; 0 is the practice.
    pub trial: u32,
}

impl PlannedTrial {
    /// Whether this is the untimed practice.
    pub fn is_practice(&self) -> bool {
        self.trial == 0
    }

    /// The glove bot's seed for this trial, the same in the window's flow and in a headless rehearsal:
    /// `1000 * (participant index + 1) + trial` (the practice is trial 0).
    pub fn seed(&self) -> u64 {
        1000 * (self.participant_index as u64 + 1) + u64::from(self.trial)
    }

    /// The file stem of its saved recording.
    pub fn stem(&self) -> String {
        format!(
            "{}_{}_{}",
            self.participant,
            self.condition.name(),
            self.trial
        )
    }
}

/// Why a session or results file cannot be used.
#[derive(Debug, Error)]
pub enum EvaluationError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The session file is wrong.
    #[error("{path}: {message}")]
    Session {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A results file is wrong (not one, of another version, or a row that does not parse).
    #[error(transparent)]
    Results(#[from] crate::results::ResultsError),
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> EvaluationError + '_ {
    move |source| EvaluationError::Io {
        path: path.display().to_string(),
        source,
    }
}

impl Session {
    /// Load and check a session file.
    ///
    /// # Errors
    /// [`EvaluationError::Session`] saying what is wrong.
    pub fn load(path: &Path) -> Result<Session, EvaluationError> {
        let text = glove_device::files::read_document(path).map_err(io_error(path))?;
        let bad = |message: String| EvaluationError::Session {
            path: path.display().to_string(),
            message,
        };
        let s: Session = ron::from_str(&text).map_err(|e| {
            bad(format!(
                "line {}: {} (the session format is in docs/evaluation.md)",
                e.position.line, e.code
            ))
        })?;
        s.validate().map_err(bad)?;
        Ok(s)
    }

    /// Check the session makes sense.
    ///
    /// # Errors
    /// What is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if self.version != SESSION_VERSION {
            return Err(format!(
                "session format version {} is not supported; this build reads version {SESSION_VERSION}",
                self.version
            ));
        }
        if self.participants.is_empty() {
            return Err("the session has no participants".into());
        }
        for p in &self.participants {
            check_participant_id(p)?;
        }
        let mut seen = std::collections::HashSet::new();
        if let Some(d) = self.participants.iter().find(|p| !seen.insert(*p)) {
            return Err(format!("participant {d:?} is listed twice"));
        }
        if self.conditions.is_empty() {
            return Err("the session has no conditions (use [Glove, Keyboard])".into());
        }
        if self.trials == 0 {
            return Err("trials must be at least 1".into());
        }
        if !self.practice_seconds.is_finite() || self.practice_seconds < 0.0 {
            return Err("practice_seconds must be 0 or more".into());
        }
        Ok(())
    }

    /// The conditions in participant `index`'s order.
    pub fn order(&self, index: usize) -> Vec<Condition> {
        let n = self.conditions.len();
        (0..n).map(|k| self.conditions[(index + k) % n]).collect()
    }

    /// Every trial of the session in the order they are run (practices included).
    pub fn plan(&self) -> Vec<PlannedTrial> {
        let mut out = Vec::new();
        for (i, p) in self.participants.iter().enumerate() {
            for c in self.order(i) {
                let first = if self.practice_seconds > 0.0 { 0 } else { 1 };
                for trial in first..=self.trials {
                    out.push(PlannedTrial {
                        participant: p.clone(),
                        participant_index: i,
                        condition: c,
                        trial,
                    });
                }
            }
        }
        out
    }

    /// The trials still to run, given the rows already in the results file: done trials are skipped, and a
    /// condition's practice is skipped once any of its timed trials is done.
    pub fn pending(&self, done: &[ResultRow]) -> Vec<PlannedTrial> {
        let is_done = |p: &str, c: Condition, t: u32| {
            done.iter()
                .any(|r| r.participant == p && r.condition == c.name() && r.trial == t)
        };
        self.plan()
            .into_iter()
            .filter(|t| {
                if t.is_practice() {
                    !(1..=self.trials).any(|k| is_done(&t.participant, t.condition, k))
                } else {
                    !is_done(&t.participant, t.condition, t.trial)
                }
            })
            .collect()
    }

    /// Resolve a path of the session file (relative to the session's folder).
    pub fn resolve(session_file: &Path, relative: &str) -> PathBuf {
        let p = Path::new(relative);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        session_file
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(p)
    }

    /// The level file: relative to the session file, or a bundled level's name.
    pub fn level_path(&self, session_file: &Path) -> PathBuf {
        let near = Session::resolve(session_file, &self.level);
        if near.exists() {
            near
        } else {
            crate::level::assets_dir().join("levels").join(&self.level)
        }
    }
}

/// A session for the tests: three participants, glove then keyboard, two trials after a 30 s practice.
#[cfg(test)]
pub(crate) fn example_session() -> Session {
    Session {
        version: 1,
        name: "t".into(),
        level: "maze.ron".into(),
        participants: vec!["P1".into(), "P2".into(), "P3".into()],
        conditions: vec![Condition::Glove, Condition::Keyboard],
        trials: 2,
        practice_seconds: 30.0,
        results: "r.csv".into(),
        save_trials: false,
        questionnaires: false,
    }
}

/// One row of a results file: a trial's result.
pub type ResultRow = TrialResult;

/// Read a results file. A last line without its newline is an interrupted write: it is reported in
/// `incomplete` and not returned (the trial will be run again).
///
/// # Errors
/// A row that does not parse (with its line), or a file that is not a results file.
pub fn read_results(path: &Path) -> Result<ResultsFile, EvaluationError> {
    let text = glove_device::files::read_document(path).map_err(io_error(path))?;
    Ok(parse_results(&text, path)?)
}

/// [`read_results`], with a file that does not exist yet read as empty (a session not started).
///
/// # Errors
/// As [`read_results`], except a missing file.
pub fn read_results_if_any(path: &Path) -> Result<ResultsFile, EvaluationError> {
    match read_results(path) {
        Err(EvaluationError::Io { source, .. })
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            Ok(ResultsFile::default())
        }
        other => other,
    }
}

/// Where the trials of a results file keep their recordings: `RESULTS.trials/` beside it.
pub fn trials_dir(results: &Path) -> PathBuf {
    results.with_extension("trials")
}

/// Appends trial results to a CSV file, one flushed and synced row per trial.
#[derive(Debug)]
pub struct ResultsWriter {
    path: PathBuf,
    file: std::fs::File,
}

impl ResultsWriter {
    /// Open `path` for appending (created with its header if new). A partial last row left by an interrupted
    /// write is cut off first, so the file stays well-formed.
    ///
    /// # Errors
    /// I/O errors; a file that is not a results file.
    pub fn open(path: &Path) -> Result<Self, EvaluationError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        }
        let existing = match glove_device::files::read_document(path) {
            Ok(t) => Some(t),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(io_error(path)(e)),
        };
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io_error(path))?;
        // A new or empty file starts with the format line and the header.
        match existing.filter(|t| !t.is_empty()) {
            None => {
                file.write_all(crate::results::file_start().as_bytes())
                    .map_err(io_error(path))?;
            }
            Some(t) => {
                let parsed = parse_results(&t, path)?;
                if parsed.format < crate::results::RESULTS_FORMAT {
                    // A format-1 file gets the format line (its rows read the same in format 2): replaced
                    // whole, atomically, then appended to.
                    drop(file);
                    let mut text = crate::results::file_start();
                    for r in &parsed.rows {
                        text.push_str(
                            &crate::results::row_line(r)
                                .map_err(|e| io_error(path)(std::io::Error::other(e)))?,
                        );
                    }
                    glove_device::files::write_file(path, text.as_bytes())
                        .map_err(io_error(path))?;
                    file = std::fs::OpenOptions::new()
                        .append(true)
                        .open(path)
                        .map_err(io_error(path))?;
                } else if let Some(partial) = parsed.incomplete {
                    let keep = t.len() - partial.len();
                    file.set_len(keep as u64).map_err(io_error(path))?;
                }
            }
        }
        file.sync_all().map_err(io_error(path))?;
        Ok(ResultsWriter {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Append one row and make it durable before returning.
    ///
    /// # Errors
    /// I/O errors.
    pub fn append(&mut self, row: &ResultRow) -> Result<(), EvaluationError> {
        let line = crate::results::row_line(row)
            .map_err(|e| io_error(&self.path)(std::io::Error::other(e)))?;
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .and_then(|()| self.file.sync_data())
            .map_err(io_error(&self.path))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session() -> Session {
        example_session()
    }

    fn row(p: &str, c: &str, t: u32) -> ResultRow {
        crate::results::example_row(p, c, t)
    }

    #[test]
    fn orders_are_counterbalanced_and_practice_comes_first() {
        let s = session();
        assert_eq!(s.order(0), vec![Condition::Glove, Condition::Keyboard]);
        assert_eq!(s.order(1), vec![Condition::Keyboard, Condition::Glove]);
        assert_eq!(s.order(2), vec![Condition::Glove, Condition::Keyboard]);
        let plan = s.plan();
        assert_eq!(plan.len(), 3 * 2 * 3);
        assert!(plan[0].is_practice() && plan[0].condition == Condition::Glove);
        assert_eq!(plan[3].condition, Condition::Keyboard);
        assert!(plan[3].is_practice());
        assert_eq!(plan[6].participant, "P2");
        assert_eq!(plan[6].condition, Condition::Keyboard);
    }

    #[test]
    fn done_trials_are_not_run_again() {
        let s = session();
        let done = vec![row("P1", "glove", 1)];
        let pending = s.pending(&done);
        assert_eq!(
            pending.len(),
            s.plan().len() - 2,
            "the trial and its practice"
        );
        assert_eq!(pending[0].trial, 2);
        assert_eq!(pending[0].condition, Condition::Glove);
    }

    #[test]
    fn bad_sessions_are_explained() {
        let mut s = session();
        s.participants.push("P1".into());
        assert!(s.validate().unwrap_err().contains("twice"));
        s.participants = vec!["a,b".into()];
        assert!(s.validate().unwrap_err().contains("letters, digits"));
        let s = Session {
            trials: 0,
            ..session()
        };
        assert!(s.validate().unwrap_err().contains("at least 1"));
    }

    #[test]
    fn rows_round_trip_and_a_torn_last_row_is_cut_off() {
        let dir = std::env::temp_dir().join(format!("gp-results-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("r.csv");
        let mut w = ResultsWriter::open(&path).unwrap();
        w.append(&row("P1", "glove", 1)).unwrap();
        let mut r2 = row("P1", "keyboard", 1);
        r2.hit = Some(false);
        w.append(&r2).unwrap();
        drop(w);
        // A write torn by a kill: half a row, no newline.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        f.write_all(b"P2,glove,1,glove-bot,ma").unwrap();
        drop(f);
        let read = read_results(&path).unwrap();
        assert_eq!(read.rows, vec![row("P1", "glove", 1), r2.clone()]);
        assert!(read.incomplete.is_some());
        let mut w = ResultsWriter::open(&path).unwrap();
        w.append(&row("P2", "glove", 1)).unwrap();
        let read = read_results(&path).unwrap();
        assert_eq!(read.rows.len(), 3);
        assert!(read.incomplete.is_none());
        // A corrupt row in the middle is an error that names its line.
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("41.250", "fast")).unwrap();
        let e = read_results(&path).unwrap_err().to_string();
        assert!(e.contains(":3:") && e.contains("time_s"), "{e}");
        std::fs::write(&path, "a,b\n").unwrap();
        assert!(
            read_results(&path)
                .unwrap_err()
                .to_string()
                .contains("not a glove-games results file")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
