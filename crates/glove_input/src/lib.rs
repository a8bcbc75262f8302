//! Sensing gloves for [Bevy]: each glove is an entity with a filtered [`GloveState`], kept across
//! disconnects; messages announce connections, samples and button presses.
//!
//! Two layers, as `bevy_gilrs` over `bevy_input`:
//! 1. [`GloveInputSystems::Backend`] (in `PreUpdate`, after Bevy's `InputSystems`) drains every source —
//!    real P5 gloves and serial (LucidGloves/OpenGloves) gloves read on background threads, a UDP network
//!    source, replay files, synthetic gloves and the keyboard/mouse [virtual glove](VirtualGloveConfig) — and
//!    writes [`RawGloveEvent`]s.
//! 2. [`GloveInputSystems::Process`] turns raw events into entities and state: bend calibration, the 1€
//!    filter, [`GloveConnectionEvent`], [`GloveSampleEvent`] and [`GloveButtonEvent`].
//!
//! A sample that reaches a source's channel before a frame's `PreUpdate` is in that frame's [`GloveState`].
//! No glove plugged in is a normal state, not an error.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use glove_input::prelude::*;
//!
//! fn main() {
//!     App::new()
//!         .add_plugins(MinimalPlugins)
//!         .add_plugins(GloveInputPlugin::default().with_virtual_glove(VirtualGloveConfig::default()))
//!         .add_systems(Update, show)
//!         .run();
//! }
//!
//! fn show(gloves: Query<(&Glove, &GloveState), With<GloveConnected>>) {
//!     for (glove, state) in &gloves {
//!         info!("{glove}: index bend {:.2}", state.sample.bend(Finger::Index));
//!     }
//! }
//! ```
//!
//! | feature | default | what it adds |
//! |---|---|---|
//! | `hid` | yes | real P5 gloves through hidapi ([`GloveInputPlugin::p5`]) |
//! | `serial` | yes | serial gloves (`--source serial:PATH`, [`start_glove_source`]) with force feedback ([`GloveForceFeedback`]); pure Rust |
//! | `gamepad` | no | gamepad triggers as fingers ([`GloveInputPlugin::gamepad`]); needs `libudev-dev` and `pkg-config` on Linux |
//!
//! [Bevy]: https://bevy.org

mod components;
mod feedback;
#[cfg(feature = "gamepad")]
mod gamepad;
mod messages;
pub mod mock;
mod processing;
mod sources;
mod start;

pub use components::*;
pub use feedback::ForceFeedbackSinks;
pub use glove_device;
pub use messages::*;
pub use sources::*;
pub use start::{StartGloveSource, StartSourceError, StartedSources, start_glove_source};

use bevy::prelude::*;
use glove_device::FilterSettings;

/// Common imports.
pub mod prelude {
    pub use crate::{
        Glove, GloveButtonEvent, GloveConnected, GloveConnectionEvent, GloveForceFeedback, GloveId,
        GloveInputPlugin, GloveInputSystems, GloveSampleEvent, GloveSettings, GloveSource,
        GloveState, RawGloveEvent, ReplayConfig, VirtualGloveConfig, VirtualKeys,
    };
    pub use glove_device::{Buttons, Finger, GloveSample, Hand};
}

/// The plugin's system sets, in `PreUpdate`, chained, after Bevy's input systems.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GloveInputSystems {
    /// Drain the sources and write [`RawGloveEvent`]s.
    Backend,
    /// Update glove entities and write the public messages.
    Process,
}

/// Adds sensing-glove input. Configure the sources with the builder methods; by default it reads real P5
/// gloves (feature `hid`) and nothing else.
#[derive(Clone, Debug)]
pub struct GloveInputPlugin {
    /// Read real P5 gloves through hidapi (feature `hid`).
    pub p5: bool,
    /// Listen for UDP JSON samples (see `glove_device::network`).
    pub network: Option<glove_device::NetworkConfig>,
    /// Replay a recording as a glove.
    pub replay: Option<ReplayConfig>,
    /// Synthetic gloves, one per entry.
    pub synthetic: Vec<glove_device::SyntheticSettings>,
    /// The keyboard/mouse glove.
    pub virtual_glove: Option<VirtualGloveConfig>,
    /// Gamepad triggers as fingers (feature `gamepad`).
    pub gamepad: bool,
    /// Filter settings given to each new glove entity (change them per glove in [`GloveSettings`]).
    pub filter: FilterSettings,
    /// Sources named by `--source` specs, started once when the plugin is built ([`Self::with_source`]).
    pub sources: Vec<glove_device::GloveSourceSpec>,
}

#[allow(
    clippy::derivable_impls,
    reason = "derivable only when the `hid` and `gamepad` features are both off"
)]
impl Default for GloveInputPlugin {
    fn default() -> Self {
        GloveInputPlugin {
            p5: cfg!(feature = "hid"),
            network: None,
            replay: None,
            synthetic: Vec::new(),
            virtual_glove: None,
            gamepad: cfg!(feature = "gamepad"),
            filter: FilterSettings::default(),
            sources: Vec::new(),
        }
    }
}

impl GloveInputPlugin {
    /// No sources at all: for tests that push samples through [`mock`] or their own [`ThreadedSources`].
    #[must_use]
    pub fn empty() -> Self {
        GloveInputPlugin {
            p5: false,
            gamepad: false,
            ..Default::default()
        }
    }

    /// Read real P5 gloves (or not).
    #[must_use]
    pub fn with_p5(mut self, on: bool) -> Self {
        self.p5 = on;
        self
    }

    /// Listen for network samples.
    #[must_use]
    pub fn with_network(mut self, config: glove_device::NetworkConfig) -> Self {
        self.network = Some(config);
        self
    }

    /// Replay a recording as a glove.
    #[must_use]
    pub fn with_replay(mut self, config: ReplayConfig) -> Self {
        self.replay = Some(config);
        self
    }

    /// Add a synthetic glove.
    #[must_use]
    pub fn with_synthetic(mut self, settings: glove_device::SyntheticSettings) -> Self {
        self.synthetic.push(settings);
        self
    }

    /// Add the keyboard/mouse glove.
    #[must_use]
    pub fn with_virtual_glove(mut self, config: VirtualGloveConfig) -> Self {
        self.virtual_glove = Some(config);
        self
    }

    /// Start the source a `--source` spec names when the plugin is built ([`start_glove_source`]; a source
    /// that cannot start is logged, as a network port that cannot be bound is).
    ///
    /// # Errors
    /// The bot, which needs a character's clip: a game or a demo starts it.
    pub fn with_source(
        mut self,
        spec: &glove_device::GloveSourceSpec,
    ) -> Result<Self, StartSourceError> {
        if *spec == glove_device::GloveSourceSpec::Bot {
            return Err(StartSourceError::BotNeedsAClip);
        }
        self.sources.push(spec.clone());
        Ok(self)
    }

    /// Set the default filter settings.
    #[must_use]
    pub fn with_filter(mut self, filter: FilterSettings) -> Self {
        self.filter = filter;
        self
    }
}

impl Plugin for GloveInputPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<RawGloveEvent>()
            .add_message::<GloveConnectionEvent>()
            .add_message::<GloveSampleEvent>()
            .add_message::<GloveButtonEvent>()
            .add_message::<GloveForceFeedback>()
            .init_resource::<ForceFeedbackSinks>()
            .init_resource::<GloveRegistry>()
            .insert_resource(DefaultGloveSettings(GloveSettings {
                filter: self.filter,
                ..Default::default()
            }))
            .configure_sets(
                PreUpdate,
                (GloveInputSystems::Backend, GloveInputSystems::Process)
                    .chain()
                    .after(bevy::input::InputSystems),
            )
            .add_systems(
                PreUpdate,
                (
                    sources::drain_threaded_sources,
                    sources::tick_replay,
                    sources::tick_bot,
                    sources::tick_synthetic,
                    sources::tick_virtual_glove,
                )
                    .chain()
                    .in_set(GloveInputSystems::Backend),
            )
            .add_systems(
                PreUpdate,
                (processing::handle_connections, processing::process_samples)
                    .chain()
                    .in_set(GloveInputSystems::Process),
            )
            // After the game's systems have written this frame's feedback.
            .add_systems(PostUpdate, feedback::send_force_feedback);

        let mut threaded = ThreadedSources::default();
        let mut started = StartedSources::default();
        if let Some(config) = self.network {
            match glove_device::NetworkSource::bind(config) {
                Ok(source) => {
                    info!(
                        "listening for network glove samples on {}",
                        source.local_addr()
                    );
                    threaded.add(GloveSource::Udp, source);
                    // The loopback listener a `udp:PORT` spec names: starting that spec later adds nothing.
                    if config == glove_device::NetworkConfig::loopback(config.bind.port()) {
                        started.record(glove_device::GloveSourceSpec::Udp(config.bind.port()));
                    }
                }
                Err(e) => error!(
                    "cannot listen for network glove samples on {}: {e}; network gloves are off",
                    config.bind
                ),
            }
        }
        app.insert_resource(threaded).insert_resource(started);
        // Through the one start-up of a spec'd source, so that starting `p5` again later adds no second service.
        #[cfg(feature = "hid")]
        if self.p5
            && let Err(e) = start_glove_source(app.world_mut(), &glove_device::GloveSourceSpec::P5)
        {
            error!("{e}");
        }
        if let Some(replay) = &self.replay {
            match ReplaySource::load(replay) {
                Ok(source) => {
                    app.insert_resource(source);
                }
                Err(e) => error!("cannot replay {}: {e}", replay.path.display()),
            }
        }
        app.insert_resource(SyntheticSources::new(&self.synthetic));
        if let Some(config) = &self.virtual_glove {
            app.insert_resource(VirtualGloveSource::new(config.clone()));
        }
        for spec in &self.sources {
            if let Err(e) = start_glove_source(app.world_mut(), spec) {
                error!("{e}");
            }
        }
        #[cfg(feature = "gamepad")]
        if self.gamepad {
            app.add_systems(
                PreUpdate,
                gamepad::gamepad_gloves.in_set(GloveInputSystems::Backend),
            );
        }
    }
}
