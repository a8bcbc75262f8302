//! How the character is driven: a glove through the puppetry plugin, the keyboard (the paper's baseline), or a
//! bot that plays either (for tests, benchmarks and demos), or a recorded glove trial replayed.
//!
//! The character itself (its model, puppet and keyboard-mode playback) is [`crate::character`], keyboard mode
//! [`crate::keyboard`], the bots [`crate::bots`]. The glove bot and a trial's replay are `glove_input` sources
//! ([`glove_input::BotGloveSource`], [`glove_input::ReplaySource`] on the trial's clock).

use crate::bots::BotNav;
use crate::character::{CharacterModel, ClipPlayback, ModelVisuals};
use crate::game::{CharacterInput, GameSystems, PlayerCharacter, Trial, TrialPhase};
use crate::keyboard::{KeyBindings, KeyboardFeel};
use crate::setup::{ControlMode, PlayerSetup};
use bevy::prelude::*;
use glove_device::GloveSample;
use glove_input::{
    BotGloveSource, GloveButtonEvent, GloveId, GloveInputSystems, RawGloveEvent, ReplaySource,
};
use puppetry::prelude::*;

/// Seconds the trial has waited for a keyboard countdown.
#[derive(Resource, Default, Debug)]
pub struct Countdown(pub f32);

/// The glove samples a trial received (trial clock), for saving with the trial.
#[derive(Resource, Default, Debug)]
pub struct GloveLog(pub Vec<GloveSample>);

/// Adds the controls for the [`PlayerSetup`] resource's mode.
pub struct ControlsPlugin;

impl Plugin for ControlsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<KeyBindings>()
            .init_resource::<KeyboardFeel>()
            .init_resource::<Countdown>()
            .init_resource::<GloveLog>()
            .add_systems(
                Update,
                attach_character
                    .after(crate::game::GameSystems::Spawn)
                    .before(GameSystems::Input),
            )
            .add_systems(
                Update,
                (
                    start_when_ready,
                    (
                        crate::keyboard::read_keys,
                        crate::bots::press_bot_keys,
                        crate::participant_bot::press_participant_keys,
                    )
                        .chain(),
                    crate::keyboard::keyboard_control,
                    glove_control,
                )
                    .chain()
                    .in_set(GameSystems::Input),
            )
            .add_systems(
                Update,
                crate::character::play_clips
                    .in_set(GameSystems::Move)
                    .after(crate::game::move_character)
                    .ambiguous_with(GameSystems::Move),
            )
            .add_systems(
                PreUpdate,
                (
                    crate::bots::steer_glove_bot,
                    crate::participant_bot::steer_participant_glove,
                )
                    .chain()
                    .before(GloveInputSystems::Backend),
            )
            .add_systems(
                PreUpdate,
                log_glove_samples
                    .after(GloveInputSystems::Backend)
                    .before(GloveInputSystems::Process),
            );
    }
}

#[expect(clippy::too_many_arguments, reason = "a Bevy system's parameters")]
fn attach_character(
    mut commands: Commands,
    setup: Res<PlayerSetup>,
    players: Query<Entity, Added<PlayerCharacter>>,
    mut calibrations: ResMut<Assets<CalibrationAsset>>,
    assets: Option<Res<AssetServer>>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut materials: Option<ResMut<Assets<StandardMaterial>>>,
    mut log: ResMut<GloveLog>,
    mut countdown: ResMut<Countdown>,
    trial_glove: Option<Res<TrialGlove>>,
    level: Res<crate::game::ActiveLevel>,
) {
    for player in &players {
        if let Some(TrialGlove(id)) = trial_glove.as_deref()
            && Some(*id) != setup.mode.glove()
        {
            // A real player takes over from a bot or a replay: its glove goes away.
            // glove_input disconnects a source's glove when its resource is removed.
            if *id == BotGloveSource::ID {
                commands.remove_resource::<BotGloveSource>();
            } else {
                commands.remove_resource::<ReplaySource>();
            }
            commands.remove_resource::<TrialGlove>();
        }
        log.0.clear();
        countdown.0 = 0.0;
        let visuals = match (
            assets.as_deref(),
            meshes.as_deref_mut(),
            materials.as_deref_mut(),
        ) {
            (Some(assets), Some(meshes), Some(materials)) => Some(ModelVisuals {
                assets,
                meshes,
                materials,
            }),
            _ => None,
        };
        let holder = crate::character::spawn_model(
            &mut commands,
            setup.character,
            &setup.clip,
            player,
            visuals,
        );
        if setup.mode.uses_glove() {
            let mut puppet = crate::character::puppet_of(&setup.clips, setup.character);
            puppet.profile.clone_from(&setup.profile);
            if let Some(profile) = &setup.calibration {
                puppet.calibration =
                    Some(calibrations.add(CalibrationAsset::from_profile((**profile).clone())));
            }
            if let Some(id) = setup.mode.glove() {
                puppet.glove = PuppetGlove::Id(id);
            }
            commands.entity(holder).insert(puppet);
        } else {
            commands.entity(holder).insert(ClipPlayback::new(
                setup.clip.clone(),
                setup.character.scale(),
            ));
        }
        commands
            .entity(player)
            .insert((BotNav::default(), crate::keyboard::KeyState::default()));
        if let Some(t) = setup.mode.participant() {
            let condition = if setup.mode.is_keyboard() {
                crate::evaluation::Condition::Keyboard
            } else {
                crate::evaluation::Condition::Glove
            };
            commands
                .entity(player)
                .insert(crate::participant_bot::ParticipantMind::new(
                    t.clone(),
                    condition,
                    &level.0,
                ));
        }
        // The trial's own glove starts its clock with the trial.
        if let Some(bot) = crate::bots::bot_glove_source(&setup) {
            commands.insert_resource(bot);
            commands.insert_resource(TrialGlove(BotGloveSource::ID));
        }
        if let ControlMode::Replay(rec) = &setup.mode {
            commands.insert_resource(
                ReplaySource::from_recording((**rec).clone(), false, true)
                    .on_recorded_clock()
                    .staying_connected(),
            );
            commands.insert_resource(TrialGlove(ReplaySource::ID));
        }
    }
}

/// The glove source the controls started for the trial (the bot's or the replay's).
#[derive(Resource, Debug, Clone, Copy)]
struct TrialGlove(GloveId);

fn start_when_ready(
    time: Res<Time>,
    setup: Res<PlayerSetup>,
    mut trial: ResMut<Trial>,
    mut countdown: ResMut<Countdown>,
    puppets: Query<&PuppetMode, With<CharacterModel>>,
) {
    if trial.phase != TrialPhase::Waiting {
        return;
    }
    let ready = if setup.mode.uses_glove() {
        puppets
            .iter()
            .any(|m| matches!(m, PuppetMode::Controlling(_)))
    } else {
        countdown.0 += time.delta_secs();
        countdown.0 >= setup.countdown
    };
    if ready {
        trial.phase = TrialPhase::Running;
        trial.message = None;
    }
}

fn glove_control(
    setup: Res<PlayerSetup>,
    level: Res<crate::game::ActiveLevel>,
    puppets: Query<(&LocomotionIntent, &ChildOf), With<CharacterModel>>,
    mut characters: Query<&mut CharacterInput, With<PlayerCharacter>>,
    mut buttons: MessageReader<GloveButtonEvent>,
    mut trial: ResMut<Trial>,
) {
    if !setup.mode.uses_glove() {
        buttons.clear();
        trial.input_lost = false;
        return;
    }
    // A glove without a tracked wrist hops on its hop buttons: those do not also fire.
    let hop_buttons = if setup.wrist {
        0
    } else {
        setup.walk_calibration().map_or_else(
            || puppetry_core::calibration::ControlSettings::default().hop_buttons,
            |c| c.settings.hop_buttons,
        )
    };
    let fire = buttons
        .read()
        .any(|b| b.pressed && b.button & hop_buttons == 0);
    for (intent, parent) in &puppets {
        if trial.phase == TrialPhase::Running {
            trial.input_lost = !intent.glove_active;
        }
        if let Ok(mut input) = characters.get_mut(parent.parent()) {
            *input = CharacterInput {
                speed: intent.speed,
                turn_rate: intent.turn_rate,
                hop_height: intent.hop * level.0.hop_gain,
                fire,
            };
        }
    }
}

fn log_glove_samples(
    mut raw: MessageReader<RawGloveEvent>,
    mut log: ResMut<GloveLog>,
    setup: Option<Res<PlayerSetup>>,
    time: Res<Time>,
) {
    // The bot and a replay stamp samples on the trial's clock; real gloves on their own: keep them on the
    // trial's.
    let own_clock = setup.is_some_and(|s| s.mode.glove().is_some());
    for e in raw.read() {
        if let RawGloveEvent::Sample { sample, .. } = e {
            let mut s = *sample;
            if !own_clock {
                s.time = time.elapsed_secs_f64();
            }
            log.0.push(s);
        }
    }
}
