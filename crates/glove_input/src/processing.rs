use crate::components::GloveFilterState;
use crate::{
    DefaultGloveSettings, Glove, GloveButtonEvent, GloveConnected, GloveConnectionEvent,
    GloveRegistry, GloveSampleEvent, GloveSettings, GloveState, RawGloveEvent,
};
use bevy::prelude::*;
use glove_device::{Buttons, GloveFilter};

/// Spawn an entity for each newly seen glove, mark connections, and announce them.
pub(crate) fn handle_connections(
    mut commands: Commands,
    mut raw: MessageReader<RawGloveEvent>,
    mut registry: ResMut<GloveRegistry>,
    defaults: Res<DefaultGloveSettings>,
    mut states: Query<(&mut GloveState, &mut GloveFilterState, &GloveSettings)>,
    mut out: MessageWriter<GloveConnectionEvent>,
) {
    for event in raw.read() {
        let (id, connected, detail) = match event {
            RawGloveEvent::Connected { id, description } => (*id, true, description.clone()),
            RawGloveEvent::Disconnected { id, reason } => (*id, false, reason.clone()),
            RawGloveEvent::Sample { id, .. } if !registry.entities.contains_key(id) => {
                // A source that streams without announcing itself still gets an entity.
                (*id, true, "first sample".to_owned())
            }
            _ => continue,
        };
        let entity = match registry.entities.get(&id) {
            Some(e) => *e,
            None => {
                if !connected {
                    continue;
                }
                let settings = defaults.0.clone();
                let filter = GloveFilterState(GloveFilter::new(settings.filter));
                let state = GloveState {
                    connected: true,
                    connections: 1,
                    ..Default::default()
                };
                let e = commands
                    .spawn((
                        Glove { id },
                        state,
                        settings,
                        filter,
                        GloveConnected,
                        Name::new(id.to_string()),
                    ))
                    .id();
                registry.entities.insert(id, e);
                out.write(GloveConnectionEvent {
                    entity: e,
                    id,
                    connected,
                    detail,
                });
                continue;
            }
        };
        if let Ok((mut state, mut filter, settings)) = states.get_mut(entity) {
            if state.connected == connected {
                continue;
            }
            state.connected = connected;
            if connected {
                state.connections += 1;
                filter.0 = GloveFilter::new(settings.filter);
                commands.entity(entity).insert(GloveConnected);
            } else {
                info!("{id} disconnected: {detail}");
                state.last_disconnect = Some(detail.clone());
                commands.entity(entity).remove::<GloveConnected>();
            }
        }
        out.write(GloveConnectionEvent {
            entity,
            id,
            connected,
            detail,
        });
    }
}

/// Calibrate and filter samples into each glove's state; announce samples and button changes.
///
/// Runs after [`handle_connections`] in a chain, so gloves it spawned this frame are already queryable.
pub(crate) fn process_samples(
    time: Res<Time>,
    mut raw: MessageReader<RawGloveEvent>,
    registry: Res<GloveRegistry>,
    mut gloves: Query<(&mut GloveState, &mut GloveFilterState, &GloveSettings)>,
    mut samples_out: MessageWriter<GloveSampleEvent>,
    mut buttons_out: MessageWriter<GloveButtonEvent>,
) {
    for event in raw.read() {
        let (id, sample) = match event {
            RawGloveEvent::Sample { id, sample } => (*id, Some(sample)),
            RawGloveEvent::BadReport { id, .. } => (*id, None),
            _ => continue,
        };
        let Some(&entity) = registry.entities.get(&id) else {
            continue;
        };
        let Ok((mut state, mut filter, settings)) = gloves.get_mut(entity) else {
            continue;
        };
        let Some(sample) = sample else {
            state.bad_reports += 1;
            continue;
        };
        let mut s = *sample;
        if let Some(cal) = &settings.bend_range {
            cal.apply(&mut s);
        }
        if filter.0.settings() != settings.filter {
            filter.0.set_settings(settings.filter);
        }
        let filtered = filter.0.apply(&s);
        let previous = state.sample.buttons;
        state.raw = *sample;
        state.sample = filtered;
        state.samples += 1;
        state.updated_at = time.elapsed_secs_f64();
        for bit in [Buttons::A, Buttons::B, Buttons::C, Buttons::D] {
            let now = filtered.buttons.0 & bit != 0;
            if now != (previous.0 & bit != 0) {
                buttons_out.write(GloveButtonEvent {
                    entity,
                    button: bit,
                    pressed: now,
                });
            }
        }
        samples_out.write(GloveSampleEvent {
            entity,
            sample: filtered,
        });
    }
}
