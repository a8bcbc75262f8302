//! Latency from a report entering the transport to the sample being visible in the ECS state: a scripted
//! HID device queues a report, the P5 service's reader thread decodes it onto the channel, and one
//! `app.update()` (headless, `MinimalPlugins`) puts it in the glove's `GloveState`.
#![allow(
    missing_docs,
    reason = "criterion_group! generates undocumented functions"
)]

use bevy::prelude::*;
use criterion::{Criterion, criterion_group, criterion_main};
use glove_device::p5::{LED_SLOTS, encode_input_report};
use glove_device::transport::scripted::{ScriptedHid, Step};
use glove_device::{FilterSettings, P5Service, ServiceConfig};
use glove_input::{
    GloveId, GloveInputPlugin, GloveRegistry, GloveSource, GloveState, ThreadedSources,
};
use std::time::{Duration, Instant};

fn benches(c: &mut Criterion) {
    let bus = ScriptedHid::new();
    bus.plug("glove");
    let b2 = bus.clone();
    let service = P5Service::spawn(
        move || Ok(b2.clone()),
        ServiceConfig {
            scan_interval: Duration::from_millis(5),
            read_timeout: Duration::from_millis(1),
            ..Default::default()
        },
    );
    let probe = service.events().clone();
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(GloveInputPlugin::empty().with_filter(FilterSettings {
            enabled: false,
            ..Default::default()
        }));
    app.world_mut()
        .resource_mut::<ThreadedSources>()
        .add(GloveSource::P5, service);
    let id = GloveId {
        source: GloveSource::P5,
        slot: 0,
    };
    let start = Instant::now();
    while app.world().resource::<GloveRegistry>().entity(id).is_none()
        && start.elapsed() < Duration::from_secs(5)
    {
        app.update();
    }
    let entity = app
        .world()
        .resource::<GloveRegistry>()
        .entity(id)
        .expect("glove connected");
    let mut bend = 0u8;
    c.bench_function("report into transport -> visible in GloveState", |b| {
        b.iter(|| {
            bend = (bend + 1) % 64;
            bus.push(
                "glove",
                [Step::Report(
                    encode_input_report([0, bend, 0, 0, 0], 0, &[None; LED_SLOTS]).to_vec(),
                )],
            );
            while probe.is_empty() {
                std::hint::spin_loop();
            }
            app.update();
            let s = app.world().get::<GloveState>(entity).unwrap();
            assert_eq!(s.sample.raw_bends[1], bend, "not visible in the same frame");
        })
    });
    c.bench_function("app.update() with one idle glove (frame overhead)", |b| {
        b.iter(|| app.update())
    });
}

criterion_group!(group, benches);
criterion_main!(group);
