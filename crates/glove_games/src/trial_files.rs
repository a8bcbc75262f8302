//! A trial as saved for replay and audit: its result, the character's path, the glove samples it received and
//! the calibrations it ran with.

use crate::game::{PathPoint, TrialResult};
use glove_device::GloveSample;
use std::path::{Path, PathBuf};

/// What a headless trial produced.
#[derive(Debug, Clone)]
pub struct HeadlessRun {
    /// The result.
    pub result: TrialResult,
    /// The glove samples it received (trial clock).
    pub glove: Vec<GloveSample>,
    /// The character's path.
    pub path: Vec<PathPoint>,
}

/// The files a saved trial consists of.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialFiles {
    /// The result as JSON.
    pub result: PathBuf,
    /// The glove samples (recording CSV), when the input was a glove.
    pub glove: Option<PathBuf>,
    /// The path (CSV: time_s,x,lift,z,heading_deg,speed).
    pub path: PathBuf,
    /// The calibrations the trial ran with (a profile: one per clip), when it had them.
    pub calibration: Option<PathBuf>,
}

/// Save a trial for replay and audit: `<dir>/<stem>.json`, `.path.csv`, and for glove inputs `.glove.csv`
/// and `.profile.ron` (the calibrations: what `glove-games run --replay` needs). Every file is written
/// atomically (`glove_device::files`): a crash leaves the old file or the new one, never half of one.
///
/// # Errors
/// I/O errors, with the file named.
pub fn save_trial(
    dir: &Path,
    stem: &str,
    run: &HeadlessRun,
    calibration: Option<&puppetry_core::Profile>,
) -> Result<TrialFiles, String> {
    use glove_device::files::{write_file, write_file_with};
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let result = dir.join(format!("{stem}.json"));
    let json = serde_json::to_string_pretty(&run.result)
        .map_err(|e| format!("{}: cannot write the result as JSON: {e}", result.display()))?;
    write_file(&result, (json + "\n").as_bytes()).map_err(|e| e.to_string())?;
    let path = dir.join(format!("{stem}.path.csv"));
    let mut text = String::from("time_s,x,lift,z,heading_deg,speed\n");
    for p in &run.path {
        text.push_str(&format!(
            "{:.4},{:.4},{:.4},{:.4},{:.3},{:.4}\n",
            p.time, p.x, p.lift, p.z, p.heading, p.speed
        ));
    }
    write_file(&path, text.as_bytes()).map_err(|e| e.to_string())?;
    let glove = if run.glove.is_empty() {
        None
    } else {
        let g = dir.join(format!("{stem}.glove.csv"));
        write_file_with(&g, |out| {
            let mut w = glove_device::RecordingWriter::new(out)?;
            for s in &run.glove {
                w.write(s)?;
            }
            w.flush()
        })
        .map_err(|e| e.to_string())?;
        Some(g)
    };
    let calibration = match calibration {
        Some(c) => {
            let p = dir.join(format!("{stem}.profile.ron"));
            c.save(&p).map_err(|e| e.to_string())?;
            Some(p)
        }
        None => None,
    };
    Ok(TrialFiles {
        result,
        glove,
        path,
        calibration,
    })
}
