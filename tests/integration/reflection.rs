//! The plugins' public components, resources and messages are `Reflect` and registered, so inspectors and
//! scenes see them, down to the glove's data.

use bevy::prelude::*;
use bevy::reflect::{GetPath, TypeRegistry};
use glove_input::{
    DefaultGloveSettings, Glove, GloveButtonEvent, GloveConnected, GloveConnectionEvent,
    GloveInputPlugin, GloveRegistry, GloveSampleEvent, GloveSettings, GloveState, RawGloveEvent,
    mock,
};
use puppetry::prelude::*;
use puppetry::{PuppetJoints, StageStep};
use std::any::TypeId;

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .add_plugins(GloveInputPlugin::empty())
        .add_plugins(PuppetryPlugin::default());
    crate::deny_ambiguities(&mut app);
    app.finish();
    app
}

#[test]
fn public_types_are_registered() {
    let app = app();
    let registry = app.world().resource::<AppTypeRegistry>().read();
    let registered = |registry: &TypeRegistry, id: TypeId| registry.get(id).is_some();
    for (name, id) in [
        ("Glove", TypeId::of::<Glove>()),
        ("GloveConnected", TypeId::of::<GloveConnected>()),
        ("GloveState", TypeId::of::<GloveState>()),
        ("GloveSettings", TypeId::of::<GloveSettings>()),
        ("DefaultGloveSettings", TypeId::of::<DefaultGloveSettings>()),
        ("GloveRegistry", TypeId::of::<GloveRegistry>()),
        ("RawGloveEvent", TypeId::of::<RawGloveEvent>()),
        ("GloveConnectionEvent", TypeId::of::<GloveConnectionEvent>()),
        ("GloveSampleEvent", TypeId::of::<GloveSampleEvent>()),
        ("GloveButtonEvent", TypeId::of::<GloveButtonEvent>()),
        ("Puppet", TypeId::of::<Puppet>()),
        ("PuppetMode", TypeId::of::<PuppetMode>()),
        ("LocomotionIntent", TypeId::of::<LocomotionIntent>()),
        ("PuppetJoints", TypeId::of::<PuppetJoints>()),
        ("PuppetrySettings", TypeId::of::<PuppetrySettings>()),
        ("StageStep", TypeId::of::<StageStep>()),
        ("CalibrationStarted", TypeId::of::<CalibrationStarted>()),
        ("CalibrationFinished", TypeId::of::<CalibrationFinished>()),
        ("CalibrationFailed", TypeId::of::<CalibrationFailed>()),
        ("PuppetCommand", TypeId::of::<PuppetCommand>()),
        ("GloveSample", TypeId::of::<glove_device::GloveSample>()),
        (
            "ThreadedSources",
            TypeId::of::<glove_input::ThreadedSources>(),
        ),
        ("ReplaySource", TypeId::of::<glove_input::ReplaySource>()),
        (
            "SyntheticSources",
            TypeId::of::<glove_input::SyntheticSources>(),
        ),
        (
            "VirtualGloveSource",
            TypeId::of::<glove_input::VirtualGloveSource>(),
        ),
    ] {
        assert!(
            registered(&registry, id),
            "{name} is not in the type registry"
        );
    }
}

#[test]
fn a_gloves_bends_are_reachable_by_reflection() {
    let mut app = app();
    mock::connect(app.world_mut(), 0);
    mock::push_bends(app.world_mut(), 0, [0.1, 0.8, 0.3, 0.5, 0.5]);
    app.update();
    app.update();
    let entity = mock::entity(app.world(), 0).unwrap();
    let state = app.world().get::<GloveState>(entity).unwrap();
    let index = *state.path::<f32>("sample.bends[1]").unwrap();
    assert!((index - 0.8).abs() < 0.05, "{index}");
    let intent = LocomotionIntent::default();
    assert!(!*intent.path::<bool>("moving").unwrap());
}
