//! The glove-puppetry demo application: the glove monitor today; the hop, zigzag and maze games, keyboard
//! mode and the evaluation runner as they land.

pub mod monitor;
pub mod puppet_demo;
pub mod robots;
pub mod screenshot;
pub mod source_args;
