//! Any skinned glTF character works the same way: CesiumMan (the glTF sample model), whose one clip has no name
//! and is chosen by index, calibrated on screen from a glove, then puppeteered.
//! The code is `glove_games::puppet_demo::cesium_app`, a thin call of `gltf_app`.
//!
//! ```text
//! cargo run --release --features glove_games/jpeg --example puppet_cesium -- [PATH/TO/CesiumMan.glb] [--source bot|...]
//! ```
//!
//! `bot` (the default) is a simulated player who mimics CesiumMan's walk with two fingers. CesiumMan's skin is a
//! JPEG texture, which Bevy decodes only with its `jpeg` feature (`glove_games/jpeg`); without it the scene does
//! not load.

fn main() {
    glove_games::puppet_demo::run_example(
        "puppet_cesium",
        "../shared/data/mocap/CesiumMan.glb",
        glove_games::puppet_demo::cesium_app,
    );
}
