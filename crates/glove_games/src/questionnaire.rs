//! The questionnaires a session asks after each condition (`questionnaires: true` in the session file): the
//! System Usability Scale (SUS, Brooke 1996: ten statements, 1 = strongly disagree .. 5 = strongly agree) and
//! the raw NASA Task Load Index (raw TLX, Hart 2006: six subscales, 0 .. 100 in steps of 5, unweighted).
//!
//! The answers are kept crash-safe beside the trials: `RESULTS.trials/PARTICIPANT_CONDITION.questionnaire.json`,
//! written atomically after every answer, so a kill loses nothing answered and a session started again resumes
//! the questionnaire where it stopped. Scores: SUS = 2.5 x the sum of (answer - 1) over the odd items and
//! (5 - answer) over the even items (0 .. 100); raw TLX = the mean of the six subscales (0 .. 100).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The SUS's ten statements, in order ("the system": the input the participant just used).
pub const SUS_ITEMS: [&str; 10] = [
    "I think that I would like to use this system frequently.",
    "I found the system unnecessarily complex.",
    "I thought the system was easy to use.",
    "I think that I would need the support of a technical person to be able to use this system.",
    "I found the various functions in this system were well integrated.",
    "I thought there was too much inconsistency in this system.",
    "I would imagine that most people would learn to use this system very quickly.",
    "I found the system very cumbersome to use.",
    "I felt very confident using the system.",
    "I needed to learn a lot of things before I could get going with this system.",
];

/// The raw TLX's six subscales: name and question, in order.
pub const TLX_SCALES: [(&str, &str); 6] = [
    ("Mental demand", "How mentally demanding was the task?"),
    ("Physical demand", "How physically demanding was the task?"),
    (
        "Temporal demand",
        "How hurried or rushed was the pace of the task?",
    ),
    (
        "Performance",
        "How successful were you in accomplishing what you were asked to do? (0 perfect, 100 failure)",
    ),
    (
        "Effort",
        "How hard did you have to work to accomplish your level of performance?",
    ),
    (
        "Frustration",
        "How insecure, discouraged, irritated, stressed and annoyed were you?",
    ),
];

/// Items in all: the SUS's, then the TLX's.
pub const ITEMS: usize = SUS_ITEMS.len() + TLX_SCALES.len();

/// The answers file's format version.
pub const ANSWERS_VERSION: u32 = 1;

/// One participant's answers after one condition.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Answers {
    /// Format version ([`ANSWERS_VERSION`]).
    pub version: u32,
    /// Participant id.
    pub participant: String,
    /// Condition (`glove`, `keyboard`).
    pub condition: String,
    /// SUS answers 1..=5 (`None`: not answered yet).
    pub sus: [Option<u8>; 10],
    /// TLX answers 0..=100 in steps of 5.
    pub tlx: [Option<u8>; 6],
    /// The participant confirmed the answers.
    pub complete: bool,
}

impl Answers {
    /// Nothing answered yet.
    pub fn new(participant: &str, condition: &str) -> Answers {
        Answers {
            version: ANSWERS_VERSION,
            participant: participant.into(),
            condition: condition.into(),
            ..Default::default()
        }
    }

    /// Item `i`'s answer (SUS items first, then TLX).
    pub fn get(&self, i: usize) -> Option<u8> {
        if i < 10 {
            self.sus[i]
        } else {
            self.tlx.get(i - 10).copied().flatten()
        }
    }

    /// Set item `i` (the value is clamped to its scale: 1..=5 for the SUS, 0..=100 by 5 for the TLX).
    pub fn set(&mut self, i: usize, value: i32) {
        if i < 10 {
            self.sus[i] = Some(value.clamp(1, 5) as u8);
        } else if let Some(t) = self.tlx.get_mut(i - 10) {
            *t = Some((((value.clamp(0, 100) + 2) / 5) * 5) as u8);
        }
    }

    /// Move item `i` one step up (`up`) or down its scale; an unanswered item starts in the middle.
    pub fn step(&mut self, i: usize, up: bool) {
        let (middle, step) = if i < 10 { (3, 1) } else { (50, 5) };
        let next = match self.get(i) {
            None => middle,
            Some(v) => i32::from(v) + if up { step } else { -step },
        };
        self.set(i, next);
    }

    /// Every item answered.
    pub fn all_answered(&self) -> bool {
        (0..ITEMS).all(|i| self.get(i).is_some())
    }

    /// The first unanswered item.
    pub fn first_unanswered(&self) -> Option<usize> {
        (0..ITEMS).find(|&i| self.get(i).is_none())
    }

    /// The SUS score, 0..=100 (`None` until every SUS item is answered).
    pub fn sus_score(&self) -> Option<f64> {
        let mut sum = 0.0;
        for (i, a) in self.sus.iter().enumerate() {
            let a = f64::from((*a)?);
            sum += if i % 2 == 0 { a - 1.0 } else { 5.0 - a };
        }
        Some(sum * 2.5)
    }

    /// The raw TLX score, 0..=100: the mean of the subscales (`None` until all are answered).
    pub fn tlx_raw(&self) -> Option<f64> {
        let mut sum = 0.0;
        for a in &self.tlx {
            sum += f64::from((*a)?);
        }
        Some(sum / self.tlx.len() as f64)
    }

    fn check(&self) -> Result<(), String> {
        if self.version != ANSWERS_VERSION {
            return Err(format!(
                "answers format version {} is not supported; this build reads version {ANSWERS_VERSION}",
                self.version
            ));
        }
        if let Some((i, a)) = self
            .sus
            .iter()
            .enumerate()
            .find(|(_, a)| a.is_some_and(|a| !(1..=5).contains(&a)))
        {
            return Err(format!("SUS item {} is {a:?}: answers are 1 to 5", i + 1));
        }
        if let Some((i, a)) = self
            .tlx
            .iter()
            .enumerate()
            .find(|(_, a)| a.is_some_and(|a| a > 100 || a % 5 != 0))
        {
            return Err(format!(
                "TLX subscale {} is {a:?}: answers are 0 to 100 in steps of 5",
                TLX_SCALES[i].0
            ));
        }
        if self.complete && !self.all_answered() {
            return Err("marked complete with items unanswered".into());
        }
        Ok(())
    }

    /// Save atomically (a crash leaves the previous answers or these, never half a file).
    ///
    /// # Errors
    /// I/O errors, with the file named.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let json =
            serde_json::to_string_pretty(self).map_err(|e| format!("{}: {e}", path.display()))?;
        glove_device::files::write_file(path, (json + "\n").as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Load saved answers (`None` when there are none yet).
    ///
    /// # Errors
    /// A file that does not parse (with its line), holds answers off their scale, or belongs to another
    /// participant or condition.
    pub fn load(
        path: &Path,
        participant: &str,
        condition: &str,
    ) -> Result<Option<Answers>, String> {
        let text = match glove_device::files::read_document(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("{}: {e}", path.display())),
        };
        let a: Answers = serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}:{}: {e} (not a questionnaire file glove-games saved; move it away to answer again)",
                path.display(),
                e.line()
            )
        })?;
        a.check().map_err(|e| format!("{}: {e}", path.display()))?;
        if a.participant != participant || a.condition != condition {
            return Err(format!(
                "{}: holds {}'s answers for {}, not {participant}'s for {condition}",
                path.display(),
                a.participant,
                a.condition
            ));
        }
        Ok(Some(a))
    }
}

/// Where a participant's answers after a condition are kept: `RESULTS.trials/P_CONDITION.questionnaire.json`.
pub fn answers_path(results: &Path, participant: &str, condition: &str) -> PathBuf {
    crate::evaluation::trials_dir(results)
        .join(format!("{participant}_{condition}.questionnaire.json"))
}

/// Whether the participant has completed the questionnaire after `condition`.
pub fn answered(results: &Path, participant: &str, condition: &str) -> bool {
    matches!(
        Answers::load(&answers_path(results, participant, condition), participant, condition),
        Ok(Some(a)) if a.complete
    )
}

/// The completed questionnaires of the given participants and conditions (with a note for each file that
/// cannot be read, and for each questionnaire left unfinished).
pub fn read_completed(
    results: &Path,
    participants: &[String],
    conditions: &[String],
) -> (Vec<Answers>, Vec<String>) {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    for p in participants {
        for c in conditions {
            match Answers::load(&answers_path(results, p, c), p, c) {
                Ok(Some(a)) if a.complete => out.push(a),
                Ok(Some(_)) => notes.push(format!("{p} {c}: the questionnaire is unfinished")),
                Ok(None) => {}
                Err(e) => notes.push(e),
            }
        }
    }
    (out, notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_follow_the_instruments_rules() {
        let mut a = Answers::new("P01", "glove");
        assert_eq!(a.sus_score(), None);
        // All 3s: each item contributes 2: 20 x 2.5 = 50.
        for i in 0..10 {
            a.set(i, 3);
        }
        assert_eq!(a.sus_score(), Some(50.0));
        // The best answers: 5 on odd items, 1 on even items: 100. The worst: 0.
        for i in 0..10 {
            a.set(i, if i % 2 == 0 { 5 } else { 1 });
        }
        assert_eq!(a.sus_score(), Some(100.0));
        for i in 0..10 {
            a.set(i, if i % 2 == 0 { 1 } else { 5 });
        }
        assert_eq!(a.sus_score(), Some(0.0));
        // The pattern 4,2,4,1,4,2,5,1,4,2: odd items give 16, even items 17: 33 x 2.5 = 82.5.
        for (i, v) in [4, 2, 4, 1, 4, 2, 5, 1, 4, 2].into_iter().enumerate() {
            a.set(i, v);
        }
        assert_eq!(a.sus_score(), Some(82.5));
        assert_eq!(a.tlx_raw(), None);
        for (k, v) in [20, 35, 50, 10, 40, 15].into_iter().enumerate() {
            a.set(10 + k, v);
        }
        assert_eq!(a.tlx_raw(), Some(28.333333333333332));
        assert!(a.all_answered());
        // Values are kept on their scales.
        a.set(0, 9);
        a.set(10, 103);
        a.set(11, 42);
        assert_eq!(
            (a.get(0), a.get(10), a.get(11)),
            (Some(5), Some(100), Some(40))
        );
        let mut b = Answers::new("P01", "glove");
        b.step(0, true);
        b.step(10, false);
        assert_eq!((b.get(0), b.get(10)), (Some(3), Some(50)));
        b.step(0, true);
        b.step(10, false);
        assert_eq!((b.get(0), b.get(10)), (Some(4), Some(45)));
        assert_eq!(b.first_unanswered(), Some(1));
    }

    #[test]
    fn answers_are_saved_and_bad_files_are_explained() {
        let dir = std::env::temp_dir().join(format!("gp-questionnaire-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let results = dir.join("r.csv");
        let path = answers_path(&results, "P01", "glove");
        assert_eq!(Answers::load(&path, "P01", "glove").unwrap(), None);
        let mut a = Answers::new("P01", "glove");
        a.set(0, 4);
        a.save(&path).unwrap();
        assert_eq!(
            Answers::load(&path, "P01", "glove").unwrap(),
            Some(a.clone())
        );
        assert!(!answered(&results, "P01", "glove"));
        assert!(
            Answers::load(&path, "P02", "glove")
                .unwrap_err()
                .contains("P01's answers for glove")
        );
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("\"version\": 1", "\"version\": 7")).unwrap();
        assert!(
            Answers::load(&path, "P01", "glove")
                .unwrap_err()
                .contains("version 7")
        );
        std::fs::write(&path, text.replacen("4", "9", 1)).unwrap();
        assert!(
            Answers::load(&path, "P01", "glove")
                .unwrap_err()
                .contains("1 to 5")
        );
        std::fs::write(&path, "{ not json").unwrap();
        let e = Answers::load(&path, "P01", "glove").unwrap_err();
        assert!(e.contains(":1:") && e.contains("move it away"), "{e}");
        let (done, notes) = read_completed(&results, &["P01".into()], &["glove".into()]);
        assert!(done.is_empty() && notes.len() == 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
