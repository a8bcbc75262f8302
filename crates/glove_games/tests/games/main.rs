//! The games' integration tests, in one binary: headless trials with bots, collision counting, evaluation
//! sessions killed mid-run, the windowed flow run headless, the command line, and (ignored unless a display is
//! there) rendering.

mod cli;
mod collisions;
mod files;
mod flow;
mod headless;
mod participants;
mod rendering;
mod schedule;
#[cfg(unix)]
mod serial_chain;
