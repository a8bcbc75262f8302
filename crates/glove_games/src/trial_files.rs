//! A trial as saved for replay and audit: its result, the character's path, the glove samples it received and
//! the calibrations it ran with.

use crate::game::{CollisionMark, PathPoint, TrialResult};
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
    /// Where each collision began.
    pub collisions: Vec<CollisionMark>,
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
    /// The collisions (CSV: time_s,x,z,obstacle; only the header when there were none).
    pub collisions: PathBuf,
    /// The calibrations the trial ran with (a profile: one per clip), when it had them.
    pub calibration: Option<PathBuf>,
}

/// The path file's header.
pub const PATH_HEADER: &str = "time_s,x,lift,z,heading_deg,speed";
/// The collision file's header.
pub const COLLISIONS_HEADER: &str = "time_s,x,z,obstacle";

/// Save a trial for replay and audit: `<dir>/<stem>.json`, `.path.csv`, `.collisions.csv`, and for glove
/// inputs `.glove.csv`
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
    let mut text = format!("{PATH_HEADER}\n");
    for p in &run.path {
        text.push_str(&format!(
            "{:.4},{:.4},{:.4},{:.4},{:.3},{:.4}\n",
            p.time, p.x, p.lift, p.z, p.heading, p.speed
        ));
    }
    write_file(&path, text.as_bytes()).map_err(|e| e.to_string())?;
    let collisions = dir.join(format!("{stem}.collisions.csv"));
    let mut text = format!("{COLLISIONS_HEADER}\n");
    for c in &run.collisions {
        text.push_str(&format!(
            "{:.4},{:.4},{:.4},{}\n",
            c.time, c.x, c.z, c.obstacle
        ));
    }
    write_file(&collisions, text.as_bytes()).map_err(|e| e.to_string())?;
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
        collisions,
        calibration,
    })
}

/// Read a saved trial's path (`STEM.path.csv`).
///
/// # Errors
/// The file and line of a row that does not parse or holds a number that is not finite.
pub fn read_path(file: &Path) -> Result<Vec<PathPoint>, String> {
    read_rows(file, PATH_HEADER, |cells| {
        let n: Vec<f32> = cells.iter().map(|c| finite(c)).collect::<Result<_, _>>()?;
        Ok(PathPoint {
            time: n[0],
            x: n[1],
            lift: n[2],
            z: n[3],
            heading: n[4],
            speed: n[5],
        })
    })
}

/// Read a saved trial's collisions (`STEM.collisions.csv`).
///
/// # Errors
/// The file and line of a row that does not parse.
pub fn read_collisions(file: &Path) -> Result<Vec<CollisionMark>, String> {
    read_rows(file, COLLISIONS_HEADER, |cells| {
        let obstacle = cells[3].trim();
        if obstacle.is_empty() || !obstacle.chars().all(|c| c.is_ascii_lowercase()) {
            return Err(format!(
                "obstacle {obstacle:?} is not a name such as wall or box"
            ));
        }
        Ok(CollisionMark {
            time: finite(cells[0])?,
            x: finite(cells[1])?,
            z: finite(cells[2])?,
            obstacle: obstacle.into(),
        })
    })
}

fn finite(cell: &str) -> Result<f32, String> {
    match cell.trim().parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{cell:?} is not a finite number")),
    }
}

/// Rows of a small CSV file the project writes: its header exactly, then rows of as many cells.
fn read_rows<T>(
    file: &Path,
    header: &str,
    row: impl Fn(&[&str]) -> Result<T, String>,
) -> Result<Vec<T>, String> {
    let text =
        glove_device::files::read_document(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some(header) {
        return Err(format!(
            "{}:1: the first line should be {header:?}: this is not a file glove-games saved",
            file.display()
        ));
    }
    let width = header.split(',').count();
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != width {
                return Err(format!(
                    "{}:{}: {} cells where {header:?} has {width}",
                    file.display(),
                    i + 2,
                    cells.len()
                ));
            }
            row(&cells).map_err(|e| format!("{}:{}: {e}", file.display(), i + 2))
        })
        .collect()
}
