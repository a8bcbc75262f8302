//! Starting a glove source named by a [`GloveSourceSpec`] (the `--source` vocabulary) in a running app, once:
//! the games start the player's chosen glove when a game begins, and starting the same one again (the next
//! trial, the next game) adds nothing.

use crate::sources::{
    ReplayConfig, ReplaySource, SyntheticSources, ThreadedSources, VirtualGloveConfig,
};
use crate::{GloveSource, VirtualGloveSource};
use bevy::prelude::*;
use glove_device::{GloveSourceSpec, NetworkConfig, SyntheticSettings};
use thiserror::Error;

/// Why a glove source could not be started.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StartSourceError {
    /// The glove bot needs a character's clip to mimic: a game or a demo starts it ([`crate::BotGloveSource`]).
    #[error(
        "the bot mimics a character's clip: use it with a demo (glove-games demo fox --source bot) or a game (--input bot)"
    )]
    BotNeedsAClip,
    /// This build has no P5 support.
    #[error("this build has no P5 support (feature `hid`)")]
    NoHid,
    /// This build has no serial-glove support.
    #[error("this build has no serial-glove support (feature `serial`)")]
    NoSerial,
    /// The UDP port could not be bound.
    #[error("cannot listen for network glove samples on 127.0.0.1:{port}: {message}")]
    Network {
        /// The port.
        port: u16,
        /// The system's message.
        message: String,
    },
    /// The recording could not be read.
    #[error("{0}")]
    Replay(String),
}

/// The sources started from specs in this app (see [`start_glove_source`]).
#[derive(Resource, Default, Debug, Clone, PartialEq)]
pub struct StartedSources(Vec<GloveSourceSpec>);

impl StartedSources {
    /// Whether `spec` was started.
    pub fn contains(&self, spec: &GloveSourceSpec) -> bool {
        self.0.contains(spec)
    }

    /// Note that `spec` runs (started here or by the plugin's own configuration).
    pub(crate) fn record(&mut self, spec: GloveSourceSpec) {
        if !self.contains(&spec) {
            self.0.push(spec);
        }
    }
}

/// Start the source `spec` names, once: P5 gloves (the background service), a serial glove on a port (its
/// reader; each port its own slot), the virtual glove, a synthetic glove at a cadence, a UDP listener on a
/// port. A second call with the same spec adds nothing (no second
/// service, no second socket). A replay starts over from its first sample each time it is started (a new
/// game replays the recording from the start). The glove [`GloveInputPlugin`](crate::GloveInputPlugin) must
/// be added.
///
/// # Errors
/// The bot (a game starts it with its clip), P5 gloves in a build without `hid`, a port that cannot be bound,
/// a recording that cannot be read.
pub fn start_glove_source(
    world: &mut World,
    spec: &GloveSourceSpec,
) -> Result<(), StartSourceError> {
    let started = world
        .get_resource_or_init::<StartedSources>()
        .contains(spec);
    match spec {
        GloveSourceSpec::Bot => return Err(StartSourceError::BotNeedsAClip),
        GloveSourceSpec::Replay(path) => {
            let source = ReplaySource::load(&ReplayConfig {
                path: path.clone(),
                looping: true,
                real_time: true,
            })
            .map_err(|e| StartSourceError::Replay(e.to_string()))?;
            world.insert_resource(source);
        }
        _ if started => return Ok(()),
        GloveSourceSpec::P5 => start_p5(world)?,
        GloveSourceSpec::Serial { .. } => start_serial(world, spec)?,
        GloveSourceSpec::Virtual => {
            if !world.contains_resource::<VirtualGloveSource>() {
                world.insert_resource(VirtualGloveSource::new(VirtualGloveConfig::default()));
            }
        }
        GloveSourceSpec::Synth(hz) => {
            world
                .get_resource_or_init::<SyntheticSources>()
                .add(SyntheticSettings::walking_at(*hz));
        }
        GloveSourceSpec::Udp(port) => {
            let source = glove_device::NetworkSource::bind(NetworkConfig::loopback(*port))
                .map_err(|e| StartSourceError::Network {
                    port: *port,
                    message: e.to_string(),
                })?;
            info!(
                "listening for network glove samples on {}",
                source.local_addr()
            );
            world
                .get_resource_or_init::<ThreadedSources>()
                .add(GloveSource::Udp, source);
        }
    }
    world.resource_mut::<StartedSources>().record(spec.clone());
    Ok(())
}

/// A serial glove: its own background reader, the next free serial slot, and its force feedback routed.
#[cfg(feature = "serial")]
fn start_serial(world: &mut World, spec: &GloveSourceSpec) -> Result<(), StartSourceError> {
    let slot = world
        .get_resource_or_init::<StartedSources>()
        .0
        .iter()
        .filter(|s| matches!(s, GloveSourceSpec::Serial { .. }))
        .count() as u32;
    let config = glove_device::serial::SerialConfig::from_spec(spec)
        .ok_or(StartSourceError::NoSerial)?
        .with_slot(slot);
    info!("reading a serial glove on {}", config.path.display());
    let service = glove_device::serial::SerialService::spawn(config);
    let id = crate::GloveId {
        source: GloveSource::Serial,
        slot,
    };
    world
        .get_resource_or_init::<crate::ForceFeedbackSinks>()
        .add(id, service.feedback_sender());
    world
        .get_resource_or_init::<ThreadedSources>()
        .add(GloveSource::Serial, service);
    Ok(())
}

#[cfg(not(feature = "serial"))]
fn start_serial(_: &mut World, _: &GloveSourceSpec) -> Result<(), StartSourceError> {
    Err(StartSourceError::NoSerial)
}

#[cfg(feature = "hid")]
fn start_p5(world: &mut World) -> Result<(), StartSourceError> {
    world.get_resource_or_init::<ThreadedSources>().add(
        GloveSource::P5,
        glove_device::spawn_p5_service(glove_device::ServiceConfig::default()),
    );
    Ok(())
}

#[cfg(not(feature = "hid"))]
fn start_p5(_: &mut World) -> Result<(), StartSourceError> {
    Err(StartSourceError::NoHid)
}

/// [`start_glove_source`] as a command, for systems: an error is logged (a game that must show it calls the
/// function with world access instead).
#[derive(Debug, Clone)]
pub struct StartGloveSource(pub GloveSourceSpec);

impl Command for StartGloveSource {
    type Out = ();

    fn apply(self, world: &mut World) {
        if let Err(e) = start_glove_source(world, &self.0) {
            error!("{e}");
        }
    }
}
