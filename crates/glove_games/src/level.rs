//! Levels: RON files in `assets/levels/` that describe one game's arena (format in `docs/levels.md`).
//!
//! All positions are metres on the ground plane as `(x, z)`; `y` is up. A heading of 0 faces +z, and positive
//! headings turn left (towards +x), as a wrist turned to the left does.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The level format's version, written as `version: 1`.
pub const LEVEL_VERSION: u32 = 1;

/// Which of the three games a level is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GameKind {
    /// Hop over bars that rise from the ground and bouncing obstacles.
    Hop,
    /// Walk between boxes, stop, and shoot at a target.
    Zigzag,
    /// Run through a maze to the goal.
    Maze,
}

impl GameKind {
    /// All games, in menu order.
    pub const ALL: [GameKind; 3] = [GameKind::Hop, GameKind::Zigzag, GameKind::Maze];

    /// The lower-case name used on the command line and in results files.
    pub fn name(self) -> &'static str {
        match self {
            GameKind::Hop => "hop",
            GameKind::Zigzag => "zigzag",
            GameKind::Maze => "maze",
        }
    }

    /// Parse a command-line name.
    ///
    /// # Errors
    /// A message listing the games.
    pub fn parse(text: &str) -> Result<Self, String> {
        GameKind::ALL
            .into_iter()
            .find(|g| g.name() == text)
            .ok_or_else(|| format!("unknown game {text:?}; the games are hop, zigzag and maze"))
    }

    /// The bundled level of this game, under `assets/levels/`.
    pub fn default_level(self) -> PathBuf {
        assets_dir()
            .join("levels")
            .join(format!("{}.ron", self.name()))
    }
}

/// The `assets/` folder with the bundled levels and clips: `./assets` when the program runs from the repository
/// (as `cargo run` does), else the repository it was built from.
pub fn assets_dir() -> PathBuf {
    let here = Path::new("assets");
    let dir = if here.join("levels").is_dir() {
        here.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
    };
    std::fs::canonicalize(&dir).unwrap_or(dir)
}

/// Where the character starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Start {
    /// Position `(x, z)`.
    pub position: (f32, f32),
    /// Heading, degrees (0 faces +z, positive turns left).
    #[serde(default)]
    pub heading: f32,
}

/// A circle on the ground: the maze's goal, the zigzag's firing spot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Zone {
    /// Centre `(x, z)`.
    pub position: (f32, f32),
    /// Radius, metres.
    pub radius: f32,
}

/// A straight wall from one point to another.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// One end `(x, z)`.
    pub from: (f32, f32),
    /// The other end `(x, z)`.
    pub to: (f32, f32),
    /// Thickness, metres.
    #[serde(default = "default_wall_thickness")]
    pub thickness: f32,
    /// Height, metres.
    #[serde(default = "default_wall_height")]
    pub height: f32,
}

fn default_wall_thickness() -> f32 {
    0.3
}
fn default_wall_height() -> f32 {
    1.2
}

/// A box standing on the ground (the zigzag's boxes, the maze's obstacles).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxObstacle {
    /// Centre `(x, z)`.
    pub center: (f32, f32),
    /// Size along x and z, metres.
    pub size: (f32, f32),
    /// Height, metres.
    #[serde(default = "default_box_height")]
    pub height: f32,
}

fn default_box_height() -> f32 {
    1.0
}

/// A bar across the track that rises out of the ground when the character comes near.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bar {
    /// Centre `(x, z)`.
    pub position: (f32, f32),
    /// Length across the track (along x), metres.
    pub width: f32,
    /// Height once risen, metres.
    pub height: f32,
    /// The character's distance at which the bar starts to rise, metres.
    #[serde(default = "default_rise_distance")]
    pub rise_distance: f32,
    /// Seconds the bar takes to rise.
    #[serde(default = "default_rise_time")]
    pub rise_time: f32,
}

fn default_rise_distance() -> f32 {
    5.0
}
fn default_rise_time() -> f32 {
    0.6
}

/// A block that bounces up and down on the track.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bouncer {
    /// Centre `(x, z)`.
    pub position: (f32, f32),
    /// Edge length of the cube, metres.
    pub size: f32,
    /// Highest lift of its bottom above the ground, metres.
    pub lift: f32,
    /// Seconds per bounce.
    pub period: f32,
}

/// The zigzag's target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Centre `(x, z)`.
    pub position: (f32, f32),
    /// Radius of the disc, metres.
    pub radius: f32,
    /// Height of its centre, metres.
    #[serde(default = "default_target_height")]
    pub height: f32,
}

fn default_target_height() -> f32 {
    1.0
}

/// One level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Level {
    /// Format version ([`LEVEL_VERSION`]).
    pub version: u32,
    /// Shown in the launcher and the HUD.
    pub name: String,
    /// Which game.
    pub game: GameKind,
    /// Half extents of the ground `(x, z)`, metres, centred on the origin.
    pub ground: (f32, f32),
    /// Where the character starts.
    pub start: Start,
    /// The maze's goal (required for mazes; optional elsewhere: the hop track's finish line).
    #[serde(default)]
    pub goal: Option<Zone>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Boxes.
    #[serde(default)]
    pub boxes: Vec<BoxObstacle>,
    /// Bars that rise from the ground (hop).
    #[serde(default)]
    pub bars: Vec<Bar>,
    /// Bouncing blocks (hop).
    #[serde(default)]
    pub bouncers: Vec<Bouncer>,
    /// The target to shoot (zigzag; required there).
    #[serde(default)]
    pub target: Option<Target>,
    /// Where to stop and shoot from (zigzag; required there).
    #[serde(default)]
    pub fire_zone: Option<Zone>,
    /// Waypoints `(x, z)` the bots follow from the start; the last is where they stop.
    pub bot_path: Vec<(f32, f32)>,
    /// A trial ends unfinished after this many seconds.
    #[serde(default = "default_time_limit")]
    pub time_limit: f32,
    /// Metres the character rises per metre the wrist rises.
    #[serde(default = "default_hop_gain")]
    pub hop_gain: f32,
}

fn default_time_limit() -> f32 {
    180.0
}
fn default_hop_gain() -> f32 {
    12.0
}

/// Why a level file cannot be used.
#[derive(Debug, Error)]
pub enum LevelError {
    /// The file cannot be read.
    #[error("{path}: cannot read the level: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid level RON.
    #[error("{path}:{line}:{column}: {message} (the level format is in docs/levels.md)")]
    Syntax {
        /// The file.
        path: String,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// The file parses but describes an unusable level.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong and what to change.
        message: String,
    },
}

impl Level {
    /// Load and check a level file.
    ///
    /// # Errors
    /// [`LevelError`] naming the file and, for syntax errors, the line.
    pub fn load(path: impl AsRef<Path>) -> Result<Level, LevelError> {
        let path = path.as_ref();
        let text = glove_device::files::read_document(path).map_err(|source| LevelError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Level::parse(&text, &path.display().to_string())
    }

    /// Parse and check level RON; `path` names it in errors.
    ///
    /// # Errors
    /// [`LevelError`].
    pub fn parse(text: &str, path: &str) -> Result<Level, LevelError> {
        let level: Level = ron::from_str(text).map_err(|e| LevelError::Syntax {
            path: path.into(),
            line: e.position.line,
            column: e.position.col,
            message: e.code.to_string(),
        })?;
        level.validate().map_err(|message| LevelError::Invalid {
            path: path.into(),
            message,
        })?;
        Ok(level)
    }

    /// The level as RON (what [`Level::parse`] reads).
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a level always serializes")
    }

    /// Check the numbers make a playable level.
    ///
    /// # Errors
    /// What is wrong, in words.
    pub fn validate(&self) -> Result<(), String> {
        if self.version != LEVEL_VERSION {
            return Err(format!(
                "level format version {} is not supported; this build reads version {LEVEL_VERSION}",
                self.version
            ));
        }
        let finite = |v: f32| v.is_finite();
        let positive = |v: f32| v.is_finite() && v > 0.0;
        let (gx, gz) = self.ground;
        if !positive(gx) || !positive(gz) || gx > 1000.0 || gz > 1000.0 {
            return Err(format!(
                "ground half extents ({gx}, {gz}) must be positive and at most 1000 m"
            ));
        }
        let inside = |(x, z): (f32, f32)| finite(x) && finite(z) && x.abs() <= gx && z.abs() <= gz;
        if !inside(self.start.position) || !finite(self.start.heading) {
            return Err(format!(
                "start {:?} is not on the ground (half extents {:?})",
                self.start.position, self.ground
            ));
        }
        for (i, w) in self.walls.iter().enumerate() {
            if !inside(w.from) || !inside(w.to) {
                return Err(format!("wall {i} ends outside the ground"));
            }
            if !positive(w.thickness) || !positive(w.height) {
                return Err(format!("wall {i} needs a positive thickness and height"));
            }
        }
        for (i, b) in self.boxes.iter().enumerate() {
            if !inside(b.center)
                || !positive(b.size.0)
                || !positive(b.size.1)
                || !positive(b.height)
            {
                return Err(format!(
                    "box {i} must be on the ground with a positive size and height"
                ));
            }
        }
        for (i, b) in self.bars.iter().enumerate() {
            if !inside(b.position)
                || !positive(b.width)
                || !positive(b.height)
                || !positive(b.rise_time)
                || !finite(b.rise_distance)
            {
                return Err(format!(
                    "bar {i} must be on the ground with a positive width, height and rise time"
                ));
            }
        }
        for (i, b) in self.bouncers.iter().enumerate() {
            if !inside(b.position) || !positive(b.size) || !finite(b.lift) || !positive(b.period) {
                return Err(format!(
                    "bouncer {i} must be on the ground with a positive size and period"
                ));
            }
        }
        for (what, zone) in [("goal", self.goal), ("fire_zone", self.fire_zone)] {
            if let Some(z) = zone
                && (!inside(z.position) || !positive(z.radius))
            {
                return Err(format!(
                    "{what} must be on the ground with a positive radius"
                ));
            }
        }
        match self.game {
            GameKind::Maze if self.goal.is_none() => {
                return Err(
                    "a maze needs a goal: add `goal: Some((position: (x, z), radius: 1.0))`".into(),
                );
            }
            GameKind::Zigzag if self.target.is_none() || self.fire_zone.is_none() => {
                return Err("a zigzag level needs a `target` and a `fire_zone`".into());
            }
            GameKind::Hop if self.bars.is_empty() && self.bouncers.is_empty() => {
                return Err("a hop level needs at least one bar or bouncer".into());
            }
            _ => {}
        }
        if let Some(t) = self.target
            && (!inside(t.position) || !positive(t.radius) || !positive(t.height))
        {
            return Err(
                "the target must be on the ground with a positive radius and height".into(),
            );
        }
        if self.bot_path.is_empty() {
            return Err("bot_path needs at least one waypoint (where the bots walk to)".into());
        }
        if let Some(p) = self.bot_path.iter().find(|p| !inside(**p)) {
            return Err(format!("bot_path point {p:?} is not on the ground"));
        }
        if !positive(self.time_limit) || !positive(self.hop_gain) {
            return Err("time_limit and hop_gain must be positive".into());
        }
        Ok(())
    }

    /// The hop obstacles' positions in index order, bars first, then bouncers: bouncer `i` is obstacle
    /// `bars.len() + i` (the order of `Trial::passed` and `Trial::touched`).
    pub fn hop_obstacles(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        self.bars
            .iter()
            .map(|b| b.position)
            .chain(self.bouncers.iter().map(|b| b.position))
    }

    /// Every level file in `dir`, sorted by file name, with its load result.
    pub fn list(dir: &Path) -> Vec<(PathBuf, Result<Level, LevelError>)> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        files
            .into_iter()
            .map(|p| {
                let l = Level::load(&p);
                (p, l)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_levels_load() {
        for game in GameKind::ALL {
            let level = Level::load(game.default_level()).unwrap();
            assert_eq!(level.game, game);
            let again = Level::parse(&level.to_ron(), "again").unwrap();
            assert_eq!(again, level);
        }
        let all = Level::list(&assets_dir().join("levels"));
        assert!(all.len() >= 3);
        for (p, l) in all {
            assert!(l.is_ok(), "{}: {:?}", p.display(), l.err());
        }
    }

    #[test]
    fn bad_levels_say_what_is_wrong() {
        let maze = std::fs::read_to_string(GameKind::Maze.default_level()).unwrap();
        let e = Level::parse(&maze.replace("version: 1", "version: 7"), "m.ron").unwrap_err();
        assert!(e.to_string().contains("version 7"), "{e}");
        let e = Level::parse("(version: 1, name: \"x\",\n game: Chess)", "m.ron").unwrap_err();
        assert!(e.to_string().starts_with("m.ron:2:"), "{e}");
        let e = Level::parse(&maze.replace("goal: Some", "goal: None, _g: Some"), "m.ron")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.ron"), "{e}");
        let no_goal = Level {
            goal: None,
            ..Level::parse(&maze, "m").unwrap()
        };
        assert!(no_goal.validate().unwrap_err().contains("needs a goal"));
        let far = Level {
            start: Start {
                position: (1e6, 0.0),
                heading: 0.0,
            },
            ..Level::parse(&maze, "m").unwrap()
        };
        assert!(far.validate().unwrap_err().contains("not on the ground"));
        assert!(
            Level::load("/nonexistent/level.ron")
                .unwrap_err()
                .to_string()
                .contains("cannot read")
        );
    }
}
