//! A complete minimal puppet: the Fox from a glTF file, calibrated on screen from a glove, then puppeteered.
//! The code is in `glove_games::puppet_demo` (read it: about a hundred lines).
//!
//! ```text
//! cargo run --release --example puppet_fox -- [PATH/TO/Fox.glb] [--source bot|virtual|p5|udp[:PORT]]
//! ```
//!
//! `bot` (the default) is a simulated player who mimics the Fox's walk (index finger = left hind leg), so the
//! example runs with no glove at all: the walk loops for a 3 s countdown, the bot's fingers are recorded for 8
//! gait cycles, the calibration report is logged, and the Fox then walks from the bot's fingers.

fn main() {
    glove_games::puppet_demo::run_example(
        "puppet_fox",
        "../shared/data/mocap/Fox.glb",
        glove_games::puppet_demo::fox_app,
    );
}
