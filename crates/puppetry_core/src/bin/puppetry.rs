//! `puppetry`: calibrate a character from a glove recording, apply a calibration to new glove motion, write
//! mimic recordings, cut loops, and inspect calibrations. Errors go to stderr with a nonzero exit status.

use clap::{Parser, Subcommand};
use glam::{DQuat, DVec3};
use glove_data::Recording;
use glove_data::Script;
use glove_data::files::refuse_inputs;
use glove_data::options::{number_within, on_off, whole_within, within};
use puppetry_core::bvh::{BvhOptions, ensure_channels, load_bvh, write_bvh};
use puppetry_core::gltf_import::{ClipSelector, load_gltf_clip};
use puppetry_core::tools::eval::{MimicWith, PlayerKind, evaluate_calibration, evaluate_mimicking};
use puppetry_core::tools::mimic::{MimicSettings, synthesize_mimic};
use puppetry_core::tools::player::{PlayerSettings, play};
use puppetry_core::tools::plot::{Series, time_series_svg};
use puppetry_core::{
    CalibrationOptions, Category, Clip, Controller, PrepareOptions, Profile, Reference,
    calibrate_reference, prepare_reference,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Whether standard output's reader has gone (a pipe into `head` that closed).
static STDOUT_GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Print to standard output as a script may read it: once the reader has gone (`puppetry calibrate ... | head`),
/// what is left to print is dropped and the command still does the rest of its work (a calibration is still
/// saved) and exits as it would have, instead of panicking on the closed pipe.
fn say_fmt(args: std::fmt::Arguments) {
    use std::io::Write;
    use std::sync::atomic::Ordering;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|()| out.flush()).is_err() {
        STDOUT_GONE.store(true, Ordering::Relaxed);
    }
}

/// `print!` through [`say_fmt`].
macro_rules! say {
    ($($t:tt)*) => { say_fmt(format_args!($($t)*)) };
}

/// `println!` through [`say_fmt`].
macro_rules! sayln {
    ($($t:tt)*) => { say_fmt(format_args!("{}\n", format_args!($($t)*))) };
}

#[derive(Parser)]
#[command(
    name = "puppetry",
    version,
    about = "Glove puppetry (Komura & Lam): calibrate, apply, synthesize, inspect"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Calibrate a clip against a glove recording of a user mimicking it; prints the calibration report.
    Calibrate {
        /// The reference clip: FILE.bvh, or FILE.glb#CLIP (name or index; default the first).
        #[arg(long)]
        clip: String,
        /// The glove recording (CSV).
        #[arg(long)]
        glove: PathBuf,
        /// Where to save the calibration (RON).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Drop the first BVH frame (a T-pose reference frame).
        #[arg(long)]
        drop_first_frame: bool,
    },
    /// Generate motion from a calibration and a glove recording, as BVH on the clip's skeleton. Give
    /// `--calibration` several times (e.g. a walk and a run of one character) to blend them by cadence.
    Apply {
        /// A calibration (`.calibration.ron`) or a player profile (`.profile.ron`, its bend range applied to the
        /// recording); repeat to blend several clips (the profile's rules: one skeleton, no clip twice, at most 16).
        #[arg(long, required = true)]
        calibration: Vec<PathBuf>,
        /// The glove recording (CSV).
        #[arg(long)]
        glove: PathBuf,
        /// The BVH to write.
        #[arg(long)]
        out: PathBuf,
        /// Output frame rate (default: the recording's sample rate), 1 to 1000.
        #[arg(long, value_parser = within(1.0, 1000.0, "fps"))]
        fps: Option<f64>,
    },
    /// Measure fidelity: calibrate on one take of a player, drive the character from another take, compare
    /// with the pose the player followed; also the period at 1.5x tempo and the root speed.
    Eval {
        /// The clip: FILE.bvh, or FILE.glb#CLIP (a raw take is cut into a loop first).
        #[arg(long)]
        clip: String,
        /// Which simulated player: `realistic` (a nonlinear, lagging, wobbling, noisy 6-bit player) or `ideal`
        /// (the project's mimicry synthesizer).
        #[arg(long, default_value = "realistic")]
        player: String,
        /// Folder for an SVG of the clip's and the generated hip and knee angles over time.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Per-joint errors and the error by phase of the cycle.
        #[arg(long)]
        verbose: bool,
        /// Direction hysteresis of the controller, as a fraction of the finger's range. Default: 0.1, or 0.2
        /// where that measures closer on cycles each fit never saw; given, it is used as it is.
        #[arg(long, value_parser = within(0.0, 0.5, ""))]
        hysteresis: Option<f64>,
        /// Whether a finger that turns short of its calibrated end carries the limb from where it was (`on`) or
        /// takes the difference up within the soft turn (`off`). Default: on where that measures closer on
        /// cycles each fit never saw; given, it is used as it is.
        #[arg(long, value_parser = on_off)]
        carry_turns: Option<bool>,
        /// Feed the raw samples, without the 1€ filter a game's glove input applies.
        #[arg(long)]
        raw: bool,
        /// Drop the first BVH frame (detected without the flag when it is a T-pose).
        #[arg(long)]
        drop_first_frame: bool,
        /// Mimic with the hand bouncing (a hop) whatever the clip's feet do: for a hop whose feet do not swing
        /// together, as an IK rig's (RobotExpressive's `Jump`). Without it a clip is a hop when its legs swing
        /// together.
        #[arg(long)]
        hop: bool,
        /// Evaluate this calibration (a `.calibration.ron`, or a `.profile.ron` holding one of the clip) instead
        /// of fitting one on a first take of the player.
        #[arg(long)]
        calibration: Option<PathBuf>,
        /// The most whole cycles of a raw take the reference loop holds (1 to 1000). Default: at most 4, or, where
        /// the take holds more and 4 measure worse by a self-check of the project's mimicry, its longest loop (at
        /// most 12).
        #[arg(long, value_parser = whole_within(1, 1000, "cycles"))]
        loop_cycles: Option<u64>,
        /// Hold each foot where it landed while the clip's foot is on the ground (two-bone IK on the leg).
        #[arg(long)]
        plant_feet: bool,
    },
    /// Write the glove recording a simulated player makes mimicking a clip (`synth` is the old name).
    #[command(alias = "synth")]
    Mimic {
        /// The clip: FILE.bvh, or FILE.glb#CLIP.
        #[arg(long)]
        clip: String,
        /// Which simulated player: `ideal` (the mimicry synthesizer) or `realistic`.
        #[arg(long, default_value = "ideal")]
        player: String,
        /// Tempo relative to the clip (1.5: fingers 1.5 times faster), or keyframes TIME:TEMPO,...
        #[arg(long, default_value = "1")]
        tempo: String,
        /// Length, seconds (0.5 to 3600).
        #[arg(long, default_value_t = 20.0, value_parser = within(0.5, 3600.0, "s"))]
        seconds: f64,
        /// Mimic with the wrist (a hop) instead of two fingers.
        #[arg(long)]
        wrist: bool,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The recording to write.
        #[arg(long)]
        out: PathBuf,
        /// Drop the first BVH frame.
        #[arg(long)]
        drop_first_frame: bool,
    },
    /// Cut a take of several cycles into a seamless loop of whole cycles (BVH).
    Loop {
        /// The clip: FILE.bvh, or FILE.glb#CLIP.
        #[arg(long)]
        clip: String,
        /// The BVH to write.
        #[arg(long)]
        out: PathBuf,
        /// Drop the first BVH frame.
        #[arg(long)]
        drop_first_frame: bool,
    },
    /// Write the project's authored robot clips (walk, hop, trot) as BVH into a folder.
    Author {
        /// The folder (e.g. assets/clips).
        #[arg(long)]
        out_dir: PathBuf,
        /// Frame rate (10 to 240).
        #[arg(long, default_value_t = 60.0, value_parser = within(10.0, 240.0, "fps"))]
        fps: f64,
    },
    /// Summarize a calibration or a player profile; with --plot, draw the mapping functions as SVG.
    Inspect {
        /// The calibration (`.calibration.ron`) or player profile (`.profile.ron`).
        calibration: PathBuf,
        /// Folder for the plots.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Calibrate {
            clip,
            glove,
            out,
            drop_first_frame,
        } => cmd_calibrate(&clip, &glove, out.as_deref(), drop_first_frame),
        Command::Apply {
            calibration,
            glove,
            out,
            fps,
        } => cmd_apply(&calibration, &glove, &out, fps),
        Command::Mimic {
            clip,
            player,
            tempo,
            seconds,
            wrist,
            seed,
            out,
            drop_first_frame,
        } => cmd_mimic(
            &clip,
            &player,
            &tempo,
            seconds,
            wrist,
            seed,
            &out,
            drop_first_frame,
        ),
        Command::Eval {
            clip,
            player,
            plot,
            verbose,
            hysteresis,
            carry_turns,
            raw,
            drop_first_frame,
            hop,
            calibration,
            loop_cycles,
            plant_feet,
        } => cmd_eval(
            &clip,
            &player,
            plot.as_deref(),
            verbose,
            (hysteresis, carry_turns),
            raw,
            drop_first_frame,
            hop,
            calibration.as_deref(),
            loop_cycles.map(|c| c as usize),
            plant_feet,
        ),
        Command::Loop {
            clip,
            out,
            drop_first_frame,
        } => cmd_loop(&clip, &out, drop_first_frame),
        Command::Inspect { calibration, plot } => cmd_inspect(&calibration, plot.as_deref()),
        Command::Author { out_dir, fps } => cmd_author(&out_dir, fps),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("puppetry: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The most frames `apply` writes (an hour at 240 fps is 864 000).
const MAX_OUTPUT_FRAMES: usize = 1_000_000;
/// The most channel values `apply` writes (frames times 6 per joint): 60 million, about 600 MB of BVH text
/// and as much again of poses in memory; an hour at 60 fps of a 101-joint rig is 22 million.
const MAX_OUTPUT_VALUES: usize = 60_000_000;

/// Load every `--calibration` (a `.calibration.ron` or a `.profile.ron`, decided by parsing) into one profile,
/// checked by the profile's rules (1 to 16 calibrations, one skeleton, no clip twice); an error names the
/// files.
fn load_profiles(paths: &[PathBuf]) -> Result<Profile, String> {
    let mut bend_range: Option<(glove_data::BendRange, &Path)> = None;
    let mut cals = Vec::new();
    let mut from: Vec<&Path> = Vec::new();
    for path in paths {
        let p = Profile::load(path).map_err(|e| e.to_string())?;
        if let Some(r) = p.bend_range {
            match &bend_range {
                Some((seen, first)) if *seen != r => {
                    return Err(format!(
                        "{} and {} hold different bend ranges; give the profiles of one player",
                        first.display(),
                        path.display()
                    ));
                }
                _ => bend_range = Some((r, path)),
            }
        }
        from.extend(std::iter::repeat_n(path.as_path(), p.calibrations.len()));
        cals.extend(p.calibrations);
    }
    let profile = Profile::new(bend_range.map(|(r, _)| r), cals);
    profile.validate().map_err(|m| {
        let files: Vec<String> = from
            .iter()
            .enumerate()
            .map(|(i, f)| format!("calibrations[{i}] from {}", f.display()))
            .collect();
        format!(
            "the --calibration files do not make one blend: {m} ({})",
            files.join(", ")
        )
    })?;
    Ok(profile)
}

/// Write an output file atomically (a failure leaves the old file whole and no temporary file).
fn write_out(path: &Path, bytes: &[u8]) -> Result<(), String> {
    glove_data::files::write_file(path, bytes).map_err(|e| e.to_string())
}

/// Write a plot the command names inside a folder it was given: atomically, and never through a link planted
/// under the plot's name.
fn write_plot(path: &Path, bytes: &[u8]) -> Result<(), String> {
    glove_data::files::write_file_no_follow(path, bytes).map_err(|e| e.to_string())
}

/// The file of a clip argument (`FILE.glb#CLIP` names `FILE.glb`).
fn clip_file(spec: &str) -> &Path {
    Path::new(spec.rsplit_once('#').map_or(spec, |(f, _)| f))
}

/// Refuse an output that is one of the inputs, or a file the clip refers to (a `.gltf`'s external buffers).
fn refuse_clip_inputs(out: &Path, clip: &str, others: &[&Path]) -> Result<(), String> {
    let files = puppetry_core::gltf_import::clip_inputs(clip_file(clip));
    let mut inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    inputs.extend_from_slice(others);
    refuse_inputs(out, &inputs)
}

/// Load `FILE.bvh` or `FILE.glb#CLIP`.
/// (A T-pose first frame is handled by [`load_reference`], which detects it or drops it on the flag.)
fn load_clip(spec: &str) -> Result<Clip, String> {
    let (file, selector) = match spec.rsplit_once('#') {
        Some((f, c)) => (f, Some(c)),
        None => (spec, None),
    };
    let lower = file.to_ascii_lowercase();
    if lower.ends_with(".bvh") {
        if selector.is_some() {
            return Err(format!(
                "{spec}: a BVH file holds one clip; drop the #{}",
                selector.unwrap_or("")
            ));
        }
        load_bvh(file, BvhOptions::default()).map_err(|e| e.to_string())
    } else if lower.ends_with(".glb") || lower.ends_with(".gltf") {
        let sel = ClipSelector::parse(selector.unwrap_or("0"));
        load_gltf_clip(file, &sel, 60.0).map_err(|e| e.to_string())
    } else {
        Err(format!(
            "{spec}: unknown clip format; use a .bvh file or a .glb/.gltf file (FILE.glb#CLIP)"
        ))
    }
}

/// Load a clip and prepare it as a reference: a T-pose first frame dropped (detected, or by the flag), a BVH
/// file turned Y-up, a take cut into its best loop of whole cycles.
fn load_reference(spec: &str, drop_first_frame: bool) -> Result<Reference, String> {
    load_reference_within(spec, drop_first_frame, None)
}

/// [`load_reference`] with a loop of at most `loop_cycles` whole cycles cut from a raw take.
fn load_reference_within(
    spec: &str,
    drop_first_frame: bool,
    loop_cycles: Option<usize>,
) -> Result<Reference, String> {
    let clip = load_clip(spec)?;
    let options = PrepareOptions {
        detect_up: spec.to_ascii_lowercase().ends_with(".bvh"),
        drop_first_frame: drop_first_frame.then_some(true),
        max_loop_cycles: loop_cycles,
    };
    prepare_reference(clip, options, &Default::default()).map_err(|e| format!("{spec}: {e}"))
}

fn parse_player(player: &str) -> Result<PlayerKind, String> {
    match player {
        "realistic" => Ok(PlayerKind::Realistic),
        // `synth` was the ideal player's name before the glossary (docs/glossary.md).
        "ideal" | "synth" => Ok(PlayerKind::Ideal),
        other => Err(format!(
            "--player {other:?}: expected `realistic` or `ideal`"
        )),
    }
}

fn cmd_calibrate(spec: &str, glove: &Path, out: Option<&Path>, drop: bool) -> Result<(), String> {
    if let Some(out) = out {
        refuse_clip_inputs(out, spec, &[glove])?;
    }
    let reference = load_reference(spec, drop)?;
    let rec = Recording::load(glove).map_err(|e| e.to_string())?;
    let cal =
        calibrate_reference(&reference, &rec, &CalibrationOptions::default()).map_err(|e| {
            format!(
                "calibration of clip {spec} against recording {} failed: {e}",
                glove.display()
            )
        })?;
    say!("{}", cal.report());
    // The quality above is on the recording the mapping was fitted to; this one is on cycles it never fitted.
    match puppetry_core::calibration::cross_validate(
        &reference,
        &rec,
        &cal,
        &CalibrationOptions::default(),
    ) {
        Ok(cv) => {
            sayln!(
                "self-check: {:.2} deg on cycles it never fitted (each half of the recording from a fit on the other; {:.2} deg in sample)",
                cv.held_out_degrees,
                cv.in_sample_degrees
            );
            let poor = puppetry_core::calibration::POOR_QUALITY_DEGREES;
            if cv.held_out_degrees > poor && cv.in_sample_degrees <= poor {
                sayln!(
                    "warning: the mapping fits this recording but not cycles it never saw ({:.1} deg, over {poor}): \
                     the mimicry changed during the take; calibrate again with a steadier rhythm",
                    cv.held_out_degrees
                );
            }
        }
        Err(e) => sayln!("self-check: not made ({e}); record twice as long for it"),
    }
    if let Some(out) = out {
        cal.save(out).map_err(|e| e.to_string())?;
        eprintln!("saved {}", out.display());
    }
    Ok(())
}

fn cmd_apply(
    cal_paths: &[PathBuf],
    glove: &Path,
    out: &Path,
    fps: Option<f64>,
) -> Result<(), String> {
    let mut inputs: Vec<&Path> = cal_paths.iter().map(PathBuf::as_path).collect();
    inputs.push(glove);
    refuse_inputs(out, &inputs)?;
    let Profile {
        bend_range,
        calibrations: cals,
        ..
    } = load_profiles(cal_paths)?;
    let cal = cals[0].clone();
    let mut rec = Recording::load(glove).map_err(|e| e.to_string())?;
    if let Some(range) = &bend_range {
        // The profile's bend range normalizes the raw bends, as the games' glove input does.
        for s in &mut rec.samples {
            range.apply(s);
        }
    }
    let rate = match fps {
        Some(fps) => fps,
        None => {
            let rate = 1.0 / rec.mean_interval();
            if !(rate.is_finite() && (1.0..=1000.0).contains(&rate)) {
                return Err(format!(
                    "{}: its sample rate, {rate:.3} Hz, is not an output rate of 1 to 1000 fps; give --fps",
                    glove.display()
                ));
            }
            rate
        }
    };
    enum Driver {
        One(Box<Controller>),
        Blend(Box<puppetry_core::blend::BlendController>),
    }
    let mut ctl = if cals.len() == 1 {
        Driver::One(Box::new(Controller::new(cal.clone())))
    } else {
        Driver::Blend(Box::new(
            puppetry_core::blend::BlendController::new(cals).map_err(|e| e.to_string())?,
        ))
    };
    let mut frames = Vec::new();
    let dt = 1.0 / rate;
    let t0 = rec.samples[0].time;
    let end = rec.samples[rec.samples.len() - 1].time;
    let forward = DVec3::from(cal.heading.forward);
    let start = match &ctl {
        Driver::One(c) => cal.travel_position(&c.output().pose),
        Driver::Blend(b) => cal.travel_position(&b.output().pose),
    };
    let (mut pos, mut heading) = (DVec3::new(start[0], 0.0, start[1]), 0.0f64);
    let mut next = 0;
    // Frame i is at t0 + i / rate (never an accumulated sum), and their number is bounded by the data.
    let count = ((end - t0) * rate + 1e-6).floor() as usize + 1;
    // Every frame is held until the BVH is written: at most MAX_OUTPUT_VALUES channel values (6 a joint at
    // most), so that the poses and the text fit in memory (docs/reliability.md).
    let values = count.saturating_mul(6 * cal.skeleton.joints.len());
    if count > MAX_OUTPUT_FRAMES || values > MAX_OUTPUT_VALUES {
        return Err(format!(
            "{}: {:.0} s at {rate:.0} fps would be {count} frames of {} joints, more than {} frames or \
             {MAX_OUTPUT_VALUES} channel values; give a lower --fps or a shorter recording",
            glove.display(),
            end - t0,
            cal.skeleton.joints.len(),
            MAX_OUTPUT_FRAMES
        ));
    }
    frames.reserve(count);
    for i in 0..count {
        let t = t0 + i as f64 / rate;
        while next < rec.samples.len() && rec.samples[next].time <= t + 1e-9 {
            match &mut ctl {
                Driver::One(c) => {
                    c.update(&rec.samples[next]);
                }
                Driver::Blend(b) => {
                    b.update(&rec.samples[next]);
                }
            }
            next += 1;
        }
        let o = match &ctl {
            Driver::One(c) => c.output(),
            Driver::Blend(b) => b.output(),
        };
        heading += o.turn_rate.to_radians() * dt;
        let turn = DQuat::from_axis_angle(DVec3::new(0.0, 1.0, 0.0), heading);
        pos += turn.mul_vec3(forward) * (o.speed * dt);
        let mut pose = o.pose.clone();
        cal.place(&mut pose, [pos.x, pos.z], heading);
        frames.push(pose);
    }
    let mut clip = Clip {
        name: format!("{}_generated", cal.clip_name),
        skeleton: cal.skeleton.clone(),
        frame_time: dt,
        frames,
        raw_channels: None,
    };
    ensure_channels(&mut clip);
    write_out(out, write_bvh(&clip).as_bytes())?;
    eprintln!(
        "wrote {} frames ({:.1} s at {rate:.0} fps) to {}",
        clip.frames.len(),
        clip.duration(),
        out.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn cmd_mimic(
    clip: &str,
    player: &str,
    tempo: &str,
    seconds: f64,
    wrist: bool,
    seed: u64,
    out: &Path,
    drop: bool,
) -> Result<(), String> {
    refuse_clip_inputs(out, clip, &[])?;
    let kind = parse_player(player)?;
    let tempo_script = match tempo.parse::<f64>() {
        Ok(_) => Script::constant(
            number_within(tempo, 0.01, 5.0, "times the clip's tempo")
                .map_err(|e| format!("--tempo: {e}"))?,
        ),
        Err(_) => Script::parse_within(tempo, 0.0, 5.0, "times the clip's tempo")
            .map_err(|e| format!("--tempo: {e}"))?,
    };
    let reference = load_reference(clip, drop)?;
    let rec = match kind {
        PlayerKind::Ideal => {
            let settings = MimicSettings {
                seconds,
                tempo: tempo_script,
                wrist,
                seed,
                ..Default::default()
            };
            synthesize_mimic(&reference.clip, &reference.analysis, &settings)
                .map_err(|e| format!("{clip}: {e}"))?
        }
        PlayerKind::Realistic => {
            let tempo = tempo.parse::<f64>().map_err(|_| {
                "--tempo: the realistic player takes one tempo (a number), not keyframes"
                    .to_string()
            })?;
            let settings = PlayerSettings {
                seconds,
                tempo,
                wrist,
                seed,
                ..Default::default()
            };
            play(&reference.clip, &reference.analysis, &settings)
                .map_err(|e| format!("{clip}: {e}"))?
                .recording
        }
    };
    rec.save(out).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {} samples ({seconds:.1} s) to {}, mimicking {}",
        rec.samples.len(),
        out.display(),
        reference.describe()
    );
    Ok(())
}

#[expect(clippy::too_many_arguments, reason = "one per option of the command")]
fn cmd_eval(
    clip: &str,
    player: &str,
    plot: Option<&Path>,
    verbose: bool,
    (hysteresis, carry_turns): (Option<f64>, Option<bool>),
    raw: bool,
    drop: bool,
    hop: bool,
    calibration: Option<&Path>,
    loop_cycles: Option<usize>,
    plant_feet: bool,
) -> Result<(), String> {
    let kind = parse_player(player)?;
    let mut options = CalibrationOptions::default();
    if let Some(h) = hysteresis {
        options.control.hysteresis = h;
        options.choose_hysteresis = false;
    }
    if let Some(carry) = carry_turns {
        options.control.carry_turns = carry;
        options.choose_carry = false;
    }
    options.control.plant_feet = plant_feet;
    let reference = load_reference_within(clip, drop, loop_cycles)?;
    let with = if hop {
        MimicWith::Wrist
    } else {
        MimicWith::Auto
    };
    let f = match calibration {
        None => evaluate_mimicking(&reference, kind, &options, !raw, with).map_err(|e| e.to_string()),
        Some(path) => {
            if hysteresis.is_some() || carry_turns.is_some() {
                return Err(
                    "--hysteresis and --carry-turns are settings of a fit; a given --calibration has its own"
                        .into(),
                );
            }
            let profile = Profile::load(path).map_err(|e| e.to_string())?;
            let name = &reference.clip.name;
            let cal = match profile.calibrations.as_slice() {
                [one] => one,
                all => all.iter().find(|c| &c.clip_name == name).ok_or_else(|| {
                    let names: Vec<&str> = all.iter().map(|c| c.clip_name.as_str()).collect();
                    format!(
                        "{}: no calibration of clip {name:?} (it holds {}); give the clip of one of them",
                        path.display(),
                        names.join(", ")
                    )
                })?,
            };
            let mut cal = cal.clone();
            cal.settings.plant_feet |= plant_feet;
            evaluate_calibration(&reference, &cal, kind, !raw, with)
                .map_err(|e| format!("{}: {e}", path.display()))
        }
    }
    .map_err(|e| format!("{clip}: {e}"))?;
    sayln!("clip {clip}: {}", reference.describe());
    say!("{}", f.summary(verbose));
    if let Some(dir) = plot {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let col = |k: usize| f.trace.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
        let labels: Vec<String> = (0..4)
            .map(|k| {
                let which = if k % 2 == 0 { "clip" } else { "generated" };
                format!("{which} {}", f.plotted[k / 2])
            })
            .collect();
        // A leg with one moving joint has no knee to draw.
        let series: Vec<Series> = (0..4)
            .filter(|k| !f.plotted[k / 2].is_empty())
            .map(|k| Series {
                label: &labels[k],
                colour: if k < 2 { "#1f77b4" } else { "#d62728" },
                dash: if k % 2 == 0 { "" } else { "4 3" },
                points: col(k + 1),
            })
            .collect();
        let title = format!(
            "{clip}: hip and knee, clip (solid) and generated (dashed), another take of the {player} player"
        );
        let svg = time_series_svg(&title, "time (s)", "degrees", &series);
        let file = dir.join("eval_hip_knee.svg");
        write_plot(&file, svg.as_bytes())?;
        eprintln!("wrote {}", file.display());
    }
    Ok(())
}

fn cmd_loop(clip: &str, out: &Path, drop: bool) -> Result<(), String> {
    refuse_clip_inputs(out, clip, &[])?;
    let reference = load_reference(clip, drop)?;
    let mut c = reference.clip.clone();
    ensure_channels(&mut c);
    write_out(out, write_bvh(&c).as_bytes())?;
    let cut = &reference.cut;
    if cut.unchanged {
        eprintln!(
            "{clip}: {}; wrote it unchanged to {}",
            reference.describe(),
            out.display()
        );
    } else {
        if !reference.notes.is_empty() {
            eprintln!("{clip}: {}", reference.notes.join("; "));
        }
        eprintln!(
            "loop of {}: frames {}..{} ({:.3} s), seam difference {:.1} deg spread over the loop; wrote {}",
            cut.describe(),
            cut.start,
            cut.start + cut.frames,
            c.duration(),
            cut.seam_error_degrees,
            out.display()
        );
    }
    Ok(())
}

fn cmd_inspect(path: &Path, plot: Option<&Path>) -> Result<(), String> {
    // A calibration, or a profile (each of its calibrations, and its bend range).
    let profile = Profile::load(path).map_err(|e| e.to_string())?;
    let several = profile.calibrations.len() > 1;
    if let Some(r) = &profile.bend_range {
        sayln!(
            "bend range (raw, thumb first): min {:?}, max {:?}",
            r.min,
            r.max
        );
    }
    let mut n = 0;
    for cal in &profile.calibrations {
        if several {
            sayln!("== {}", cal.clip_name);
        }
        say!("{}", cal.report());
        let Some(dir) = plot else { continue };
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for d in cal
            .coordinates
            .iter()
            .filter(|d| d.category != Category::Exceptional)
        {
            if let Some(svg) = puppetry_core::tools::plot::mapping_svg(cal, d) {
                let mut name = d.kind.name(&cal.skeleton);
                if several {
                    name = format!("{}-{name}", cal.clip_name);
                }
                let name: String = name
                    .chars()
                    .map(|c| {
                        if c.is_alphanumeric() || "._-".contains(c) {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                let file = dir.join(format!("{name}.svg"));
                write_plot(&file, svg.as_bytes())?;
                n += 1;
            }
        }
    }
    if let Some(dir) = plot {
        eprintln!("wrote {n} plots to {}", dir.display());
    }
    Ok(())
}

fn cmd_author(dir: &Path, fps: f64) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for (file, clip) in puppetry_core::tools::author::all_clips(fps) {
        let path = dir.join(file);
        write_out(&path, write_bvh(&clip).as_bytes())?;
        eprintln!(
            "wrote {} ({} frames, {:.2} s)",
            path.display(),
            clip.frames.len(),
            clip.duration()
        );
    }
    Ok(())
}
