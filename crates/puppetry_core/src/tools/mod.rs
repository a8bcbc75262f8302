//! Tooling around the method, kept apart from it: nothing in the method (analysis, calibration, controller)
//! uses these. Simulated players and the mimic synthesizer make glove takes for tests, demos and bots;
//! [`eval`] measures a calibration on another take; [`plot`] draws the mapping functions; [`author`] writes
//! the project's own clips.

pub mod author;
pub mod bot;
pub mod eval;
pub mod feet;
pub mod mimic;
pub mod player;
pub mod plot;
