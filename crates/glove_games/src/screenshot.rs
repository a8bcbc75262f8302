//! Save a screenshot after a number of frames, then optionally exit: for rendering tests and README images.

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use std::path::PathBuf;

/// Take a screenshot of the primary window after `after_frames` frames (and more at `also`), and exit
/// `exit_after` frames after the last.
#[derive(Resource, Clone, Debug)]
pub struct ScreenshotRequest {
    /// Where to save (PNG).
    pub path: PathBuf,
    /// Frames to wait before capturing.
    pub after_frames: u32,
    /// Exit the app this many frames after the last capture (`None`: keep running).
    pub exit_after: Option<u32>,
    /// Further captures: (frame, path).
    pub also: Vec<(u32, PathBuf)>,
}

/// Adds [`ScreenshotRequest`] handling.
pub struct ScreenshotPlugin(pub ScreenshotRequest);

impl Plugin for ScreenshotPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.0.clone())
            .add_systems(Last, take_screenshot);
    }
}

fn take_screenshot(
    mut commands: Commands,
    request: Res<ScreenshotRequest>,
    mut frame: Local<u32>,
    mut started: Local<Option<std::time::Instant>>,
    mut exit: MessageWriter<AppExit>,
) {
    *frame += 1;
    // Frame rate from frame 30 on (after start-up and shader compilation), printed at exit.
    if *frame == 30 {
        *started = Some(std::time::Instant::now());
    }
    if *frame == request.after_frames {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(request.path.clone()));
    }
    for (at, path) in &request.also {
        if *frame == *at {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path.clone()));
        }
    }
    let last = request
        .also
        .iter()
        .map(|a| a.0)
        .chain([request.after_frames])
        .max()
        .unwrap_or(0);
    if let Some(after) = request.exit_after
        && *frame >= last + after
    {
        if let Some(t) = *started {
            let n = *frame - 30;
            let secs = t.elapsed().as_secs_f64();
            eprintln!(
                "frame rate: {n} frames in {secs:.1} s = {:.1} fps",
                f64::from(n) / secs.max(1e-9)
            );
        }
        exit.write(AppExit::Success);
    }
}
