//! Corrupt glTF characters through import and analysis: no panic, no hang, no runaway allocation.
use super::*;
use glove_data::SplitMix64;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Panics raised inside the gltf crate, counted by a hook this test installs (the importer installs none;
/// it catches them and reports a corrupt file). Other panics go to the hook that was there.
static GLTF_PANICS: AtomicUsize = AtomicUsize::new(0);

fn count_gltf_reader_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_gltf = info
                .location()
                .is_some_and(|l| l.file().replace('\\', "/").contains("/gltf-"));
            if in_gltf {
                GLTF_PANICS.fetch_add(1, Ordering::Relaxed);
            } else {
                previous(info);
            }
        }));
    });
}

fn gltf_reader_panics() -> usize {
    GLTF_PANICS.load(Ordering::Relaxed)
}

#[test]
fn corrupt_gltf_files_never_panic_or_hang() {
    count_gltf_reader_panics();
    let Some(path) = mocap("Fox.glb") else { return };
    let bytes = std::fs::read(&path).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = 20..20 + json_len;
    let bin = 20 + json_len + 8..bytes.len();
    let digits: Vec<usize> = json
        .clone()
        .filter(|&i| bytes[i].is_ascii_digit())
        .collect();
    let dir = std::env::temp_dir().join(format!("gp-fuzz-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fox.glb");
    let mut rng = SplitMix64::new(9);
    let (mut loaded, mut refused) = (0, 0);
    let cases = 10_000;
    for case in 0..cases {
        let mut b = bytes.clone();
        for _ in 0..1 + rng.next_u64() % 4 {
            if case % 2 == 0 {
                // A digit of the JSON changed (indices, counts, offsets): same length, valid chunk sizes.
                let i = digits[rng.next_u64() as usize % digits.len()];
                b[i] = b'0' + (rng.next_u64() % 10) as u8;
            } else {
                // Bytes of the binary chunk (keyframe times, values) changed.
                let i = bin.start + rng.next_u64() as usize % (bin.end - bin.start);
                b[i] = rng.next_u64() as u8;
            }
        }
        std::fs::write(&file, &b).unwrap();
        let started = std::time::Instant::now();
        let outcome = std::panic::catch_unwind(|| {
            let Ok(clip) = load_gltf_clip(&file, &ClipSelector::parse("Walk"), 60.0) else {
                return false;
            };
            assert!(clip.frames.len() <= 60 * 600 + 1);
            for f in &clip.frames {
                for (t, r) in f.translations.iter().zip(&f.rotations) {
                    assert!(t.iter().all(|v| v.is_finite()), "non-finite translation");
                    assert!([r.w, r.x, r.y, r.z].iter().all(|v| v.is_finite()));
                }
            }
            let _ = puppetry_core::prepare_reference(clip, Default::default(), &Default::default());
            true
        });
        match outcome {
            Ok(true) => loaded += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!("case {case} panicked"),
        }
        assert!(
            started.elapsed().as_secs_f64() < 5.0,
            "case {case} took {:?}",
            started.elapsed()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    let caught = gltf_reader_panics();
    eprintln!(
        "{cases} corrupt glTF files: {loaded} imported, {refused} refused, {caught} reader panics caught"
    );
    assert!(loaded > 0 && refused > 0);
    // Every item the importer reads was checked first: the gltf crate was never left to panic.
    assert_eq!(caught, 0, "the glTF reader panicked on {caught} files");
}
