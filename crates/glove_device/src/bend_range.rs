//! Per-user bend ranges on disk ([`BendRangeStore`]); the range itself is [`glove_data::bend_range`].

pub use glove_data::bend_range::{
    BEND_RANGE_VERSION, BendRange, BendRangeError, BendRangeRecorder, MIN_BEND_RANGE,
};
use std::path::PathBuf;

/// A folder of per-user bend ranges (`<user>.bends.json`).
#[derive(Clone, Debug)]
pub struct BendRangeStore {
    dir: PathBuf,
}

fn check_user(user: &str) -> Result<(), BendRangeError> {
    let ok = !user.is_empty()
        && user.len() <= 64
        && user
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(BendRangeError::BadUserName(user.to_owned()))
    }
}

impl BendRangeStore {
    /// A store in `dir` (created on first save).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        BendRangeStore { dir: dir.into() }
    }

    /// The file that holds `user`'s bend range.
    pub fn path(&self, user: &str) -> PathBuf {
        self.dir.join(format!("{user}.bends.json"))
    }

    /// Save `user`'s bend range, atomically (a crash leaves the old file or the new one, never half).
    ///
    /// # Errors
    /// A bad user name, or an I/O error.
    pub fn save(&self, user: &str, range: &BendRange) -> Result<PathBuf, BendRangeError> {
        check_user(user)?;
        let path = self.path(user);
        let io = |source| BendRangeError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(&self.dir).map_err(io)?;
        // A range JSON cannot write is an error, never an empty file written over a good one.
        let text = serde_json::to_string_pretty(range).map_err(|e| io(std::io::Error::other(e)))?;
        crate::files::write_file(&path, text.as_bytes()).map_err(io)?;
        Ok(path)
    }

    /// Load `user`'s bend range; `Ok(None)` when the user has none yet.
    ///
    /// # Errors
    /// A bad user name, an I/O error, or a corrupt file.
    pub fn load(&self, user: &str) -> Result<Option<BendRange>, BendRangeError> {
        check_user(user)?;
        let path = self.path(user);
        let text = match crate::files::read_document(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(BendRangeError::Io { path, source }),
        };
        let range: BendRange =
            serde_json::from_str(&text).map_err(|e| BendRangeError::Corrupt {
                path: path.clone(),
                message: e.to_string(),
            })?;
        range
            .validate()
            .map_err(|message| BendRangeError::Corrupt { path, message })?;
        Ok(Some(range))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_round_trip_and_reject_corruption() {
        let dir = tempfile::tempdir().unwrap();
        let store = BendRangeStore::new(dir.path().join("profiles"));
        assert!(store.load("ana").unwrap().is_none());
        let range = BendRange {
            version: 1,
            min: [1, 2, 3, 4, 5],
            max: [40, 41, 42, 43, 44],
        };
        store.save("ana", &range).unwrap();
        assert_eq!(store.load("ana").unwrap(), Some(range));
        std::fs::write(store.path("bob"), "{ not json").unwrap();
        let err = store.load("bob").unwrap_err().to_string();
        assert!(
            err.contains("bob.bends.json") && err.contains("measure the bend range again"),
            "{err}"
        );
        std::fs::write(
            store.path("eve"),
            r#"{"version":1,"min":[9,0,0,0,0],"max":[3,63,63,63,63]}"#,
        )
        .unwrap();
        assert!(
            store
                .load("eve")
                .unwrap_err()
                .to_string()
                .contains("thumb has range 9..3")
        );
        assert!(matches!(
            store.save("../x", &range),
            Err(BendRangeError::BadUserName(_))
        ));
    }
}
