//! A player's profile: what calibration learnt about one person with one character. Their glove's bend range
//! (how far their fingers open and close on this glove) and one calibration per reference clip (a walk, a run,
//! a hop), saved together as one RON file (`profiles/NAME.profile.ron` in the games).
//!
//! A profile is read whole or not at all: every calibration is validated as a calibration file is, the clips
//! must be of one skeleton (they are blended) and have different names, and the bend range must be usable.

use crate::calibration::{CALIBRATION_VERSION, Calibration};
use glove_data::bend_range::BendRange;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Version of the profile file format.
pub const PROFILE_VERSION: u32 = 1;

/// Most calibrations a profile holds (a character has a few clips, not hundreds).
pub const MAX_PROFILE_CALIBRATIONS: usize = 16;

/// One player's bend range and calibrations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// File format version ([`PROFILE_VERSION`]).
    pub version: u32,
    /// The player's bend range on their glove (`None`: not measured; the glove's own normalization is used).
    #[serde(default)]
    pub bend_range: Option<BendRange>,
    /// One calibration per reference clip, in the order the clips were calibrated.
    pub calibrations: Vec<Calibration>,
}

/// Why a profile could not be read or written.
#[derive(Debug, Error)]
pub enum ProfileError {
    /// I/O.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Not valid RON, or not a profile.
    #[error("{path}: not a valid player profile: {message}; delete it and calibrate again")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (with its line and column).
        message: String,
    },
    /// A version this build does not read.
    #[error(
        "{path}: profile format version {found}, this build reads version {PROFILE_VERSION}; calibrate again"
    )]
    Version {
        /// The file.
        path: String,
        /// The version found.
        found: u32,
    },
    /// A lone calibration file that is not valid.
    #[error(transparent)]
    Calibration(crate::calibration::CalibrationFileError),
    /// Internally inconsistent.
    #[error("{path}: inconsistent profile ({message}); delete it and calibrate again")]
    Invalid {
        /// The file.
        path: String,
        /// What is inconsistent.
        message: String,
    },
}

/// A profile's head, read by deserializing the top level alone (every other field skipped unparsed): its
/// version and whether it has a `calibrations` list at all.
#[derive(Deserialize)]
#[serde(rename = "Profile")]
struct ProfileHead {
    version: u32,
    #[serde(default)]
    calibrations: Present,
}

/// Whether a field is there, whatever its value (skipped unparsed). RON writes an `Option` as `Some(..)`, so
/// `Option<IgnoredAny>` would not read a plain list.
#[derive(Default)]
struct Present(bool);

impl<'de> Deserialize<'de> for Present {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        serde::de::IgnoredAny::deserialize(d).map(|_| Present(true))
    }
}

impl ProfileHead {
    fn read(text: &str) -> Option<ProfileHead> {
        ron::from_str(text).ok()
    }
}

impl Profile {
    /// A profile of calibrations (and a bend range, if measured).
    pub fn new(bend_range: Option<BendRange>, calibrations: Vec<Calibration>) -> Self {
        Profile {
            version: PROFILE_VERSION,
            bend_range,
            calibrations,
        }
    }

    /// The calibration of the clip named `clip_name`.
    pub fn calibration(&self, clip_name: &str) -> Option<&Calibration> {
        self.calibrations.iter().find(|c| c.clip_name == clip_name)
    }

    /// Whether it holds a calibration for each of these clips.
    pub fn covers<'a>(&self, mut clip_names: impl Iterator<Item = &'a str>) -> bool {
        clip_names.all(|n| self.calibration(n).is_some())
    }

    /// Check it whole: a supported version, one to [`MAX_PROFILE_CALIBRATIONS`] valid calibrations of one
    /// skeleton with different clip names, and a usable bend range. The message names the item
    /// (`calibrations[1] ("Running")`).
    ///
    /// # Errors
    /// What is wrong, in words.
    pub fn validate(&self) -> Result<(), String> {
        if self.calibrations.is_empty() {
            return Err("calibrations is empty".into());
        }
        if self.calibrations.len() > MAX_PROFILE_CALIBRATIONS {
            return Err(format!(
                "calibrations holds {}, more than {MAX_PROFILE_CALIBRATIONS}",
                self.calibrations.len()
            ));
        }
        if let Some(r) = &self.bend_range {
            r.validate().map_err(|m| format!("bend_range: {m}"))?;
        }
        let first = &self.calibrations[0];
        for (i, c) in self.calibrations.iter().enumerate() {
            let at = format!("calibrations[{i}] ({:?})", c.clip_name);
            if c.version != CALIBRATION_VERSION {
                return Err(format!(
                    "{at}: calibration version {}, this build reads {CALIBRATION_VERSION}",
                    c.version
                ));
            }
            c.validate().map_err(|m| format!("{at}: {m}"))?;
            if self.calibrations[..i]
                .iter()
                .any(|o| o.clip_name == c.clip_name)
            {
                return Err(format!("{at}: a second calibration of the same clip"));
            }
            if !crate::blend::same_skeleton(first, c) {
                return Err(format!(
                    "{at}: a different skeleton from calibrations[0] ({:?}); a profile is for one character",
                    first.clip_name
                ));
            }
        }
        Ok(())
    }

    /// As RON text.
    ///
    /// # Errors
    /// A value RON cannot write (it has none today; the error is kept rather than an empty text).
    pub fn to_ron(&self) -> Result<String, ron::Error> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(5))
    }

    /// From RON text; `path` names it in errors.
    ///
    /// # Errors
    /// Parse errors (with line and column), an unsupported version, or an inconsistent profile.
    pub fn from_ron(text: &str, path: &str) -> Result<Profile, ProfileError> {
        // The version is read first (by deserializing the head alone), so an old or newer file says so rather
        // than failing on a field.
        if let Some(found) = ProfileHead::read(text).map(|h| h.version)
            && found != PROFILE_VERSION
        {
            return Err(ProfileError::Version {
                path: path.into(),
                found,
            });
        }
        let profile: Profile = ron::from_str(text).map_err(|e| ProfileError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        if profile.version != PROFILE_VERSION {
            return Err(ProfileError::Version {
                path: path.into(),
                found: profile.version,
            });
        }
        profile
            .validate()
            .map_err(|message| ProfileError::Invalid {
                path: path.into(),
                message,
            })?;
        Ok(profile)
    }

    /// Whether RON text is a profile rather than a lone calibration file, decided by parsing its top level: a
    /// profile is a struct with a `calibrations` field (a calibration has none). Text that does not parse at
    /// all is neither (`false`); [`Profile::parse`] then goes by the file's name for its error.
    pub fn is_profile_text(text: &str) -> bool {
        ProfileHead::read(text).is_some_and(|h| h.calibrations.0)
    }

    /// From RON text that is either a profile or a lone calibration file (`*.calibration.ron`, made a profile
    /// of one calibration without a bend range); `path` names it in errors. The kind is decided by parsing
    /// ([`Profile::is_profile_text`]); text too broken to tell is reported as a profile's error when `path`
    /// ends in `.profile.ron`, else as a calibration's.
    ///
    /// # Errors
    /// As [`Profile::from_ron`] or [`Calibration::from_ron`].
    pub fn parse(text: &str, path: &str) -> Result<Profile, ProfileError> {
        let profile = match ProfileHead::read(text) {
            Some(head) => head.calibrations.0,
            None => {
                path.ends_with(".profile.ron") && crate::calibration::read_version(text).is_none()
            }
        };
        if profile {
            Profile::from_ron(text, path)
        } else {
            let cal = Calibration::from_ron(text, path).map_err(ProfileError::Calibration)?;
            Ok(Profile::new(None, vec![cal]))
        }
    }

    /// Save as RON, atomically (a crash leaves the old file or the new one). An invalid profile (a NaN that got
    /// in, no calibration) is refused rather than written.
    ///
    /// # Errors
    /// An invalid profile, or I/O errors.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), ProfileError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        self.validate().map_err(|message| ProfileError::Invalid {
            path: name.clone(),
            message,
        })?;
        let text = self.to_ron().map_err(|e| ProfileError::Io {
            path: name.clone(),
            message: format!("could not write the profile as RON: {e}"),
        })?;
        glove_data::files::write_file(path, text.as_bytes()).map_err(|e| ProfileError::Io {
            path: name,
            message: e.to_string(),
        })
    }

    /// Load from a RON file: a profile, or a lone calibration file ([`Profile::parse`]).
    ///
    /// # Errors
    /// As [`Profile::parse`], plus I/O errors.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Profile, ProfileError> {
        let path = path.as_ref();
        let text = glove_data::files::read_document(path).map_err(|e| ProfileError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Profile::parse(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibration(clip: &crate::Clip, seed: u64) -> Calibration {
        let analysis = crate::analysis::analyse_clip(clip, &Default::default()).unwrap();
        let settings = crate::tools::mimic::MimicSettings {
            seconds: 12.0,
            seed,
            // A hop is mimicked with the hand bouncing, as a player does.
            wrist: clip.name.contains("hop"),
            ..Default::default()
        };
        let rec = crate::tools::mimic::synthesize_mimic(clip, &analysis, &settings).unwrap();
        crate::calibrate(clip, &rec, &Default::default()).unwrap()
    }

    #[test]
    fn the_file_kind_is_decided_by_parsing_not_by_a_substring() {
        let mut walk = calibration(&crate::tools::author::biped_walk(60.0), 1);
        // A clip name that spells the profile's field: still a lone calibration.
        walk.clip_name = "calibrations: walk".into();
        let text = walk.to_ron().unwrap();
        assert!(!Profile::is_profile_text(&text));
        let one = Profile::parse(&text, "walk.calibration.ron").unwrap();
        assert_eq!(one.calibrations[0].clip_name, "calibrations: walk");
        let profile = Profile::new(None, vec![walk]).to_ron().unwrap();
        assert!(Profile::is_profile_text(&profile));
        // A profile of another version says so, even with a comment that names another one first.
        let newer = format!(
            "// version: 1\n{}",
            profile.replacen("version: 1", "version: 2", 1)
        );
        let err = Profile::parse(&newer, "p.profile.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("profile format version 2"), "{err}");
        // Text too broken to tell: the file's name decides which error is given.
        let broken = "(version: 1, calibrations: [";
        let err = Profile::parse(broken, "p.profile.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a valid player profile"), "{err}");
        let err = Profile::parse(broken, "w.calibration.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a valid calibration file"), "{err}");
    }

    #[test]
    fn profiles_round_trip_and_refuse_what_cannot_be_blended() {
        let walk = crate::tools::author::biped_walk(60.0);
        let hop = crate::tools::author::biped_hop(60.0);
        let range = BendRange {
            version: 1,
            min: [3, 5, 6, 2, 2],
            max: [50, 58, 60, 40, 40],
        };
        let profile = Profile::new(
            Some(range),
            vec![calibration(&walk, 1), calibration(&hop, 2)],
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ana.profile.ron");
        profile.save(&path).unwrap();
        let back = Profile::load(&path).unwrap();
        // A lone calibration file reads as a profile of one.
        let lone = dir.path().join("walk.calibration.ron");
        profile.calibrations[0].save(&lone).unwrap();
        let one = Profile::load(&lone).unwrap();
        assert_eq!((one.calibrations.len(), one.bend_range), (1, None));
        assert_eq!(back.bend_range, Some(range));
        assert_eq!(back.calibrations.len(), 2);
        assert!(back.covers(["robot_walk", "robot_hop"].into_iter()));
        assert!(!back.covers(["robot_walk", "jump"].into_iter()));
        assert_eq!(
            back.calibration("robot_hop").unwrap().quality.rms_degrees,
            profile.calibrations[1].quality.rms_degrees
        );

        // Two calibrations of one clip, another character's clip, a NaN, a bad range: refused, and never saved.
        let mut twice = profile.clone();
        twice.calibrations[1].clip_name = "robot_walk".into();
        let err = twice
            .save(dir.path().join("twice.profile.ron"))
            .unwrap_err();
        assert!(err.to_string().contains("second calibration"), "{err}");
        assert!(!dir.path().join("twice.profile.ron").exists());
        let mut other = profile.clone();
        other.calibrations[1] = calibration(&crate::tools::author::quadruped_trot(60.0), 3);
        let err = other.validate().unwrap_err();
        assert!(err.contains("different skeleton"), "{err}");
        let mut nan = profile.clone();
        nan.calibrations[1].wrist_height = f64::NAN;
        let err = nan.save(&path).unwrap_err().to_string();
        assert!(err.contains("calibrations[1] (\"robot_hop\")"), "{err}");
        assert_eq!(
            Profile::load(&path).unwrap(),
            back,
            "the saved file is kept"
        );
        let mut bad_range = profile.clone();
        bad_range.bend_range = Some(BendRange {
            min: [9, 0, 0, 0, 0],
            max: [3, 63, 63, 63, 63],
            version: 1,
        });
        assert!(bad_range.validate().unwrap_err().contains("bend_range"));
    }

    #[test]
    fn corrupt_profiles_name_the_file_and_say_what_to_do() {
        let err = Profile::from_ron("(version: 7, calibrations: [])", "p.profile.ron").unwrap_err();
        assert!(
            err.to_string().contains("p.profile.ron") && err.to_string().contains("version 7"),
            "{err}"
        );
        let err = Profile::from_ron("(version: 1,\n calibrations: [ (oops", "q.profile.ron")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("q.profile.ron") && err.contains("2:") && err.contains("calibrate again"),
            "{err}"
        );
        let err = Profile::from_ron("(version: 1, calibrations: [])", "e.profile.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("calibrations is empty"), "{err}");
        let err = Profile::load("/nonexistent/x.profile.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("/nonexistent/x.profile.ron"), "{err}");
    }
}
