//! Integration tests, one binary with a module per crate (links once).

mod glove_input_plugin;
mod puppetry_plugin;
