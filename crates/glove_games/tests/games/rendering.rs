//! Rendering tests: real windows under Xvfb with Mesa's software Vulkan. Ignored by default (they need a
//! display); `.ci/run` runs them with `xvfb-run cargo test --test games -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Decode a PNG and return (width, height, RGBA pixels).
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let rgba: Vec<u8> = match info.color_type {
        png::ColorType::Rgba => buf[..info.buffer_size()].to_vec(),
        png::ColorType::Rgb => buf[..info.buffer_size()]
            .chunks(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    (info.width, info.height, rgba)
}

/// Copy a screenshot into `docs/screenshots/` for the README.
fn publish(shot: &Path, name: &str) {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/screenshots");
    if std::fs::create_dir_all(&docs).is_ok() {
        let _ = std::fs::copy(shot, docs.join(name));
    }
}

/// Run `glove-games ARGS` capturing frames `frame` and `frame + 6`, and return both pictures.
fn two_frames_of(tag: &str, args: &[&std::ffi::OsStr], frame: u32) -> (PathBuf, Vec<u8>, Vec<u8>) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (a, b) = (
        dir.join(format!("{tag}_a.png")),
        dir.join(format!("{tag}_b.png")),
    );
    let _ = std::fs::remove_file(&a);
    let _ = std::fs::remove_file(&b);
    let status = Command::new(env!("CARGO_BIN_EXE_glove-games"))
        .args(args)
        .arg("--screenshot")
        .arg(&a)
        .args(["--frames", &frame.to_string(), "--also"])
        .arg(format!("{}:{}", frame + 6, b.display()))
        .status()
        .expect("start the demo");
    assert!(status.success(), "demo exited with {status}");
    let (w, h, pa) = read_png(&a);
    let (_, _, pb) = read_png(&b);
    assert_eq!((w, h), (1280, 720));
    (a, pa, pb)
}

/// Run `glove-games ARGS --screenshot NAME.png --frames FRAMES` in the test's temporary folder and return the
/// picture's path and RGBA pixels (asserting that it exited cleanly and the picture is 1280x720).
fn screenshot_of(name: &str, args: &[&str], frames: u32) -> (PathBuf, Vec<u8>) {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.png"));
    let _ = std::fs::remove_file(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_glove-games"))
        .args(args)
        .arg("--screenshot")
        .arg(&out)
        .args(["--frames", &frames.to_string()])
        .status()
        .expect("start glove-games");
    assert!(
        status.success(),
        "glove-games {args:?} exited with {status}"
    );
    let (w, h, px) = read_png(&out);
    assert_eq!((w, h), (1280, 720));
    (out, px)
}

/// Pixels within `tolerance` of `rgb` in each channel, among those with x < `max_x` and y < `max_y` of a
/// 1280-wide picture.
fn pixels_near(px: &[u8], rgb: [u8; 3], tolerance: u8, (max_x, max_y): (u32, u32)) -> usize {
    px.chunks_exact(4)
        .enumerate()
        .filter(|(i, p)| {
            let (x, y) = (*i as u32 % 1280, *i as u32 / 1280);
            x < max_x
                && y < max_y
                && p[..3]
                    .iter()
                    .zip(rgb)
                    .all(|(a, b)| a.abs_diff(b) <= tolerance)
        })
        .count()
}

/// Distinct colours (5 bits a channel) among every `step`-th pixel: a blank or uniform picture has few.
fn distinct_colours(px: &[u8], step: usize) -> usize {
    px.chunks(4)
        .step_by(step)
        .map(|p| [p[0] >> 3, p[1] >> 3, p[2] >> 3])
        .collect::<std::collections::HashSet<_>>()
        .len()
}

/// Pixels of the biped robot's orange body.
fn orange_pixels(px: &[u8]) -> usize {
    px.chunks(4)
        .filter(|p| p[0] > 150 && p[1] > 50 && p[1] < 140 && p[2] < 60)
        .count()
}

/// Pixels of RobotExpressive's orange ("Main") body, lit.
fn expressive_pixels(px: &[u8]) -> usize {
    px.chunks(4)
        .filter(|p| {
            let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
            r > 200 && (155..200).contains(&g) && (85..130).contains(&b) && r - b > 90
        })
        .count()
}

/// Pixels that differ clearly between two pictures.
fn differing(pa: &[u8], pb: &[u8]) -> usize {
    pa.chunks(4)
        .zip(pb.chunks(4))
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > 24))
        .count()
}

/// The glove monitor, driven by a synthetic glove, opens a real window, draws the glove's panel and traces,
/// and saves a screenshot that is neither blank nor uniform.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn glove_monitor_draws_a_synthetic_glove() {
    let (out, px) = screenshot_of("glove_monitor", &["monitor", "--source", "synth:1.5"], 150);
    // Distinct colours: the finger traces use five colours on a dark plot.
    let colours = distinct_colours(&px, 7);
    assert!(colours > 20, "screenshot looks blank: {colours} colours");
    // The plot area is there: a trace colour (index finger blue, 86,180,233) appears.
    let blue = pixels_near(&px, [86, 180, 233], 24, (1280, 720));
    assert!(blue > 200, "no index-finger trace drawn ({blue} pixels)");
    publish(&out, "glove_monitor.png");
}

/// The Fox, puppeteered by a bot that mimics its walk, moves its legs: two frames of the live control stage
/// differ where the Fox is, and the picture is not blank.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_fox_is_puppeteered_by_a_synthetic_glove() {
    gltf_demo_moves("fox", "Fox.glb", 500);
}

/// Run `--demo NAME` on the shared glTF `file` with a bot, and check that two frames of live control differ by
/// more than `min_differing` pixels and are not blank; publish the first as `NAME_puppet.png`. The mocap must
/// be there under CI; elsewhere the test skips with a reason.
fn gltf_demo_moves(name: &str, file: &str, min_differing: usize) {
    // Fails under CI, skips elsewhere with a reason written past the harness's capture.
    let Some(path) = puppetry_testdata::mocap(file) else {
        return;
    };
    let flag = format!("--{name}");
    let (a, pa, pb) = two_frames_of(
        name,
        &[
            "demo",
            name,
            "--source",
            "bot",
            "--record-cycles",
            "3",
            &flag,
        ]
        .map(std::ffi::OsStr::new)
        .into_iter()
        .chain([path.as_os_str()])
        .collect::<Vec<_>>(),
        80,
    );
    let differing = differing(&pa, &pb);
    assert!(
        differing > min_differing,
        "{name} did not move between frames ({differing} pixels differ)"
    );
    assert!(distinct_colours(&pa, 5) > 30, "screenshot looks blank");
    publish(&a, &format!("{name}_puppet.png"));
}

/// The project's robot, calibrated on screen from a bot mimicking its authored walk, then puppeteered: two
/// frames of live control differ.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_robot_is_puppeteered_by_a_synthetic_glove() {
    let (a, pa, pb) = two_frames_of(
        "robot",
        &["demo", "robot", "--source", "bot", "--record-cycles", "3"].map(std::ffi::OsStr::new),
        80,
    );
    let differing = differing(&pa, &pb);
    assert!(
        differing > 300,
        "the robot did not move between frames ({differing} pixels differ)"
    );
    // The robot's orange body is on screen.
    let orange = orange_pixels(&pa);
    assert!(orange > 1000, "no robot on screen ({orange} orange pixels)");
    publish(&a, "robot_puppet.png");
}

/// A calibration-stage demo played by the bot, recording for 100 cycles after a second's countdown: long
/// enough that a screenshot falls inside the recording however slow the software renderer is.
fn stage_demo<'a>(kind: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "demo",
        kind,
        "--source",
        "bot",
        "--countdown",
        "1",
        "--record-cycles",
        "100",
    ];
    args.extend_from_slice(extra);
    args
}

/// The calibration stage traces the glove live beside the looping clip: while it records (a long recording, so
/// that the screenshot falls inside it however slow the software renderer is), the stage panel shows the bot's
/// index (orange) and middle (green) fingers.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_calibration_stage_traces_the_fingers() {
    let (out, px) = screenshot_of("calibration_stage", &stage_demo("robot", &[]), 40);
    // In the panel at the top left, where the trace is drawn.
    let panel = (480, 300);
    let index = pixels_near(&px, [255, 127, 14], 11, panel);
    let middle = pixels_near(&px, [44, 160, 44], 11, panel);
    assert!(
        index > 150 && middle > 150,
        "no live trace in the stage panel ({index} index, {middle} middle pixels)"
    );
    publish(&out, "calibration_stage.png");
}

/// Each game opens in a real window with a bot playing its default character, RobotExpressive; after a few
/// seconds the picture is not blank, the character (orange) is on screen, and six frames later it has moved
/// its legs (the pictures differ where it is). The mocap must be there under CI.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn each_game_shows_robot_expressive_playing() {
    if puppetry_testdata::mocap("RobotExpressive.glb").is_none() {
        return;
    }
    for (game, input) in [
        ("maze", "glove-bot"),
        ("hop", "glove-bot"),
        ("zigzag", "keyboard-bot"),
    ] {
        let (a, pa, pb) = two_frames_of(
            &format!("game_{game}"),
            &["play", "--game", game, "--input", input].map(std::ffi::OsStr::new),
            150,
        );
        assert!(
            distinct_colours(&pa, 5) > 30,
            "{game}: screenshot looks blank"
        );
        let orange = expressive_pixels(&pa);
        assert!(
            orange > 2000,
            "{game}: no RobotExpressive on screen ({orange} orange pixels)"
        );
        let moved = differing(&pa, &pb);
        assert!(
            moved > 300,
            "{game}: nothing moved in six frames ({moved} pixels)"
        );
        publish(&a, &format!("game_{game}.png"));
    }
}

/// The box robots stay in the games: the biped plays the maze with the glove bot.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_box_robot_still_plays() {
    let (out, px) = screenshot_of(
        "game_maze_robot",
        &[
            "play",
            "--game",
            "maze",
            "--input",
            "glove-bot",
            "--character",
            "robot",
        ],
        150,
    );
    let orange = orange_pixels(&px);
    assert!(orange > 500, "no robot on screen ({orange} orange pixels)");
    publish(&out, "game_maze_robot.png");
}

/// RobotExpressive's calibration stage: the walk loops while the panel says it is the first of three clips
/// (walk, run, jump) and traces the bot's fingers as it records them (a long recording, as above).
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn robot_expressive_calibrates_three_clips_on_screen() {
    let Some(path) = puppetry_testdata::mocap("RobotExpressive.glb") else {
        return;
    };
    let (out, px) = screenshot_of(
        "calibration_stage_expressive",
        &stage_demo("expressive", &["--expressive", path.to_str().unwrap()]),
        60,
    );
    let index = pixels_near(&px, [255, 127, 14], 11, (480, 300));
    assert!(
        index > 150,
        "no live trace in the stage panel ({index} index pixels)"
    );
    assert!(
        expressive_pixels(&px) > 2000,
        "no RobotExpressive on the stage"
    );
    publish(&out, "calibration_stage_expressive.png");
}

/// The launcher opens with its choices (level, character, input, profile, session).
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_launcher_opens() {
    let (out, px) = screenshot_of("launcher", &["launcher"], 40);
    // egui's dark window on the light sky: many dark pixels.
    let dark = px
        .chunks(4)
        .filter(|p| p[0] < 40 && p[1] < 40 && p[2] < 40)
        .count();
    assert!(dark > 50_000, "no launcher window ({dark} dark pixels)");
    publish(&out, "launcher.png");
}

/// The questionnaire panel opens on a participant's answers saved beside the results, every item of the SUS
/// and the TLX on it; opening it writes nothing.
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn the_questionnaire_panel_opens_on_the_saved_answers() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("questionnaire");
    let _ = std::fs::remove_dir_all(&dir);
    let results = dir.join("results.csv");
    let answers = glove_games::questionnaire::answers_path(&results, "P01", "glove");
    let mut saved = glove_games::questionnaire::Answers::new("P01", "glove");
    for (i, v) in [4, 2, 5, 1, 4].into_iter().enumerate() {
        saved.set(i, v);
    }
    saved.save(&answers).unwrap();
    let before = std::fs::read(&answers).unwrap();
    let results_arg = results.display().to_string();
    let (out, px) = screenshot_of(
        "questionnaire",
        &[
            "questionnaire",
            &results_arg,
            "--participant",
            "P01",
            "--condition",
            "glove",
        ],
        40,
    );
    let dark = px
        .chunks(4)
        .filter(|p| p[0] < 40 && p[1] < 40 && p[2] < 40)
        .count();
    assert!(
        dark > 50_000,
        "no questionnaire window ({dark} dark pixels)"
    );
    assert_eq!(
        std::fs::read(&answers).unwrap(),
        before,
        "opening writes nothing"
    );
    publish(&out, "questionnaire.png");
}

/// CesiumMan (one unnamed clip, chosen by index) is calibrated from a bot and puppeteered: two frames of live
/// control differ and the picture is not blank. Its texture is a JPEG: needs the `jpeg` feature.
#[cfg(feature = "jpeg")]
#[test]
#[ignore = "needs a display: run under xvfb-run (see .ci/run)"]
fn cesium_man_is_puppeteered_by_a_synthetic_glove() {
    gltf_demo_moves("cesium", "CesiumMan.glb", 300);
}
