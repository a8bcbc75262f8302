//! Corrupt recordings through the whole pipeline: read, calibrate, drive, write the BVH, read it back.
use super::*;
use glove_data::SplitMix64;
use puppetry_core::Calibration;

#[test]
fn corrupt_recordings_never_panic_and_what_is_written_reads_back() {
    let walk = puppetry_core::tools::author::biped_walk(30.0);
    let rec = mimic(&walk, for_seconds(5.0));
    let path = std::env::temp_dir().join(format!("gp-fuzz-rec-{}.csv", std::process::id()));
    rec.save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    let lines: Vec<&str> = text.lines().collect();
    let hostile = [
        "NaN", "inf", "-1", "64", "1e39", "1e300", "", "x", "0", "63", "1e15", "-1e9", "0.5",
    ];
    let mut rng = SplitMix64::new(5);
    let (mut calibrated, mut refused) = (0, 0);
    let cases = 10_000;
    for case in 0..cases {
        let mut rows: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
        for _ in 0..1 + rng.next_u64() % 6 {
            let r = 1 + (rng.next_u64() as usize % (rows.len() - 1));
            let mut cells: Vec<String> = rows[r].split(',').map(str::to_owned).collect();
            let c = rng.next_u64() as usize % cells.len();
            cells[c] = hostile[rng.next_u64() as usize % hostile.len()].to_owned();
            rows[r] = cells.join(",");
        }
        if case % 5 == 0 {
            let keep = 1 + rng.next_u64() as usize % rows.len();
            rows.truncate(keep);
        }
        let t = rows.join("\n");
        let outcome = std::panic::catch_unwind(|| {
            let Ok(rec) = Recording::read(t.as_bytes(), std::path::Path::new("fuzz.csv")) else {
                return false;
            };
            let Ok(cal) = calibrate(&walk, &rec, &Default::default()) else {
                return false;
            };
            cal.validate().unwrap();
            let back = Calibration::from_ron(&cal.to_ron().unwrap(), "fuzz.ron").unwrap();
            let mut ctl = Controller::new(back);
            let mut frames = Vec::new();
            for s in &rec.samples {
                frames.push(ctl.update(s).pose.clone());
            }
            let mut out = Clip {
                name: "fuzz".into(),
                skeleton: cal.skeleton.clone(),
                frame_time: 1.0 / 30.0,
                frames,
                raw_channels: None,
            };
            puppetry_core::bvh::ensure_channels(&mut out);
            let bvh = puppetry_core::write_bvh(&out);
            let read = puppetry_core::parse_bvh(&bvh, "fuzz.bvh", Default::default()).unwrap();
            assert_eq!(read.frames.len(), out.frames.len());
            true
        });
        match outcome {
            Ok(true) => calibrated += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!("case {case} panicked on:\n{t}"),
        }
    }
    eprintln!(
        "{cases} corrupt recordings: {calibrated} calibrated and read back, {refused} refused"
    );
    assert!(calibrated > 0 && refused > 0);
}
