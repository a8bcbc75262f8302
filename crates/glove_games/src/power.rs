//! `glove-games power`: how many participants a session needs to detect the difference between its two
//! conditions. A pool of simulated participants ([`crate::participant`]) plays the whole session once; then,
//! for each number of participants, many sessions are drawn from the pool (different participants while the
//! pool has enough, then with replacement: a bootstrap of the simulated population), each analysed as `glove-games report` analyses a
//! real one (per participant, the mean of each measure per condition; the paired t-test and the Wilcoxon
//! signed-rank test, two-sided), and the share of sessions with p < alpha is the power.

use crate::evaluation::ResultRow;
use crate::report::Table;
use glove_device::random::SplitMix64;
use std::fmt::Write as _;

/// The power of one measure at one number of participants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Power {
    /// Share of simulated sessions in which the paired t-test found the difference.
    pub t_test: f64,
    /// Share in which the Wilcoxon signed-rank test did.
    pub wilcoxon: f64,
}

/// The power per measure (rows) and number of participants (columns).
#[derive(Clone, Debug, PartialEq)]
pub struct PowerTable {
    /// The measures (as the report names them).
    pub measures: Vec<String>,
    /// The numbers of participants.
    pub sizes: Vec<usize>,
    /// `power[measure][size]`.
    pub power: Vec<Vec<Power>>,
    /// The pool's participants (with both conditions).
    pub pool: usize,
    /// Sessions drawn per size.
    pub samples: usize,
    /// The significance level.
    pub alpha: f64,
}

/// The power of detecting each measure's paired difference in the pool's `rows` (timed trials of two
/// conditions), for sessions of each of `sizes` participants, `samples` sessions each, deterministic for
/// `seed`.
///
/// # Errors
/// When the pool has not two conditions or fewer than two participants with both.
pub fn power(
    rows: &[ResultRow],
    sizes: &[usize],
    samples: usize,
    seed: u64,
    alpha: f64,
) -> Result<PowerTable, String> {
    let (time, collisions) = crate::report::tables(rows);
    if time.conditions.len() != 2 {
        return Err(format!(
            "the power of a paired comparison needs two conditions; the pool has {:?}",
            time.conditions
        ));
    }
    let measures: Vec<&Table> = vec![&time, &collisions];
    // Per participant of the pool with both conditions, the difference of each measure.
    let diffs: Vec<Vec<f64>> = measures
        .iter()
        .map(|t| t.differences().into_iter().flatten().collect())
        .collect();
    let pool = diffs[0].len();
    if pool < 2 {
        return Err(format!(
            "the pool has {pool} participant(s) with both conditions; at least 2 are needed"
        ));
    }
    let mut rng = SplitMix64::new(seed ^ 0x70e7_5ea5);
    let mut out = vec![
        vec![
            Power {
                t_test: 0.0,
                wilcoxon: 0.0
            };
            sizes.len()
        ];
        measures.len()
    ];
    for (k, &n) in sizes.iter().enumerate() {
        let mut hits = vec![(0usize, 0usize); measures.len()];
        for _ in 0..samples {
            let drawn = draw(&mut rng, n, pool);
            for (m, d) in diffs.iter().enumerate() {
                let sample: Vec<f64> = drawn.iter().map(|&i| d[i]).collect();
                // Differences all alike (sd 0) give no test, as in R: not a detection.
                if let Some(p) = crate::stats::paired(&sample).filter(|p| p.sd > 0.0) {
                    hits[m].0 += usize::from(p.p_t < alpha);
                    hits[m].1 += usize::from(p.p_w < alpha);
                }
            }
        }
        for (m, (t, w)) in hits.into_iter().enumerate() {
            out[m][k] = Power {
                t_test: t as f64 / samples.max(1) as f64,
                wilcoxon: w as f64 / samples.max(1) as f64,
            };
        }
    }
    Ok(PowerTable {
        measures: measures.iter().map(|t| t.measure.clone()).collect(),
        sizes: sizes.to_vec(),
        power: out,
        pool,
        samples,
        alpha,
    })
}

/// Simulated participants `S01`..`S<pool>` play the session of `session_file` (its level, conditions,
/// trials and practices) through the session flow ([`crate::headless::rehearse_session`]), without saving
/// their trials; their results go to `keep` (resumed from it when it holds some) or a scratch file removed
/// afterwards. Returns the results.
///
/// # Errors
/// The session or its level cannot be read, `keep` is one of them, or a trial cannot run.
pub fn simulate_pool(
    session_file: &std::path::Path,
    pool: usize,
    character: crate::character::CharacterKind,
    keep: Option<&std::path::Path>,
) -> Result<Vec<ResultRow>, String> {
    let mut s = crate::evaluation::Session::load(session_file).map_err(|e| e.to_string())?;
    let level = s.level_path(session_file);
    let scratch = std::env::temp_dir().join(format!("glove-games-power-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    let results = keep.map_or_else(|| scratch.join("pool.csv"), std::path::Path::to_path_buf);
    glove_device::files::refuse_inputs(&results, &[session_file, level.as_path()])?;
    let width = pool.to_string().len().max(2);
    s.participants = (1..=pool).map(|i| format!("S{i:0width$}")).collect();
    s.save_trials = false;
    s.level = level.display().to_string();
    s.results = results.display().to_string();
    let pool_session = scratch.join("pool.ron");
    let simulated = ron::ser::to_string_pretty(&s, Default::default())
        .map_err(|e| e.to_string())
        .and_then(|text| {
            glove_device::files::write_file(&pool_session, text.as_bytes())
                .map_err(|e| format!("{}: {e}", pool_session.display()))
        })
        .and_then(|()| {
            let total = s.plan().iter().filter(|t| !t.is_practice()).count();
            eprintln!(
                "glove-games: {pool} simulated participants play {:?} ({total} timed trials)",
                s.name
            );
            let mut done = 0;
            crate::headless::rehearse_session(
                &pool_session,
                character,
                crate::choice::InputChoice::ParticipantBot,
                Some(results.clone()),
                |_| {
                    done += 1;
                    if done % 10 == 0 {
                        eprintln!("glove-games: {done} trials simulated");
                    }
                },
            )
        })
        .and_then(|_| {
            crate::evaluation::read_results(&results)
                .map(|r| r.rows)
                .map_err(|e| e.to_string())
        });
    let _ = std::fs::remove_dir_all(&scratch);
    simulated
}

/// `n` participants of a pool of `pool`: different ones while the pool has enough (a session does not test
/// anyone twice), then with replacement.
fn draw(rng: &mut SplitMix64, n: usize, pool: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..pool).collect();
    (0..n)
        .map(|k| {
            if k < pool {
                let j = k + ((rng.uniform() * (pool - k) as f64) as usize).min(pool - k - 1);
                order.swap(k, j);
                order[k]
            } else {
                ((rng.uniform() * pool as f64) as usize).min(pool - 1)
            }
        })
        .collect()
}

impl PowerTable {
    /// The table as text: per number of participants, each measure's power by both tests.
    pub fn render(&self) -> String {
        let mut out = format!(
            "Power at alpha = {}: the share of {} simulated sessions (participants drawn from a pool of {}) in \
             which the paired test finds the difference\n",
            self.alpha, self.samples, self.pool
        );
        let names: Vec<String> = self
            .measures
            .iter()
            .map(|m| {
                m.split(':')
                    .nth(1)
                    .and_then(|m| m.trim().split(',').next())
                    .unwrap_or(m)
                    .trim()
                    .to_owned()
            })
            .collect();
        let _ = write!(out, "{:<14}", "participants");
        for n in &names {
            let _ = write!(out, "{:>22}{:>14}", format!("{n}: t-test"), "Wilcoxon");
        }
        out.push('\n');
        for (k, size) in self.sizes.iter().enumerate() {
            let _ = write!(out, "{size:<14}");
            for m in 0..self.measures.len() {
                let p = self.power[m][k];
                let _ = write!(out, "{:>22.3}{:>14.3}", p.t_test, p.wilcoxon);
            }
            out.push('\n');
        }
        out
    }
}

/// Parse `A..B` (or one number) as the numbers of participants to try: 2 to 200.
///
/// # Errors
/// A message saying what is accepted.
pub fn parse_sizes(text: &str) -> Result<Vec<usize>, String> {
    let bad = || format!("{text:?}: give participants as N or A..B, from 2 to 200 (e.g. 4..24)");
    let (a, b) = match text.split_once("..") {
        Some((a, b)) => (a.trim(), b.trim().trim_start_matches('=')),
        None => (text.trim(), text.trim()),
    };
    let a: usize = a.parse().map_err(|_| bad())?;
    let b: usize = b.parse().map_err(|_| bad())?;
    if !(2..=200).contains(&a) || !(a..=200).contains(&b) {
        return Err(bad());
    }
    Ok((a..=b).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(p: &str, c: &str, time: f64, coll: u32) -> ResultRow {
        let mut r = crate::results::example_row(p, c, 1);
        r.time_s = time;
        r.collisions = coll;
        r
    }

    #[test]
    fn a_clear_difference_has_power_and_none_has_about_alpha() {
        let mut rows = Vec::new();
        for i in 0..12 {
            let p = format!("P{i}");
            let noise = (i as f64 * 1.7).sin();
            rows.push(row(&p, "glove", 40.0 + noise, 5 + (i % 3)));
            // Keyboard: 5 s faster, collisions the same but for noise.
            rows.push(row(
                &p,
                "keyboard",
                35.0 + 1.3 * (i as f64).cos(),
                5 + ((i + 1) % 3),
            ));
        }
        let table = power(&rows, &[3, 8, 12], 400, 7, 0.05).unwrap();
        let time: Vec<f64> = table.power[0].iter().map(|p| p.t_test).collect();
        assert!(time[0] < time[2] && time[2] > 0.95, "{time:?}");
        assert!(table.power[1][2].t_test < 0.5, "{:?}", table.power[1]);
        assert_eq!(
            table,
            power(&rows, &[3, 8, 12], 400, 7, 0.05).unwrap(),
            "deterministic"
        );
        // Another seed draws other sessions: the small sessions' power moves, a whole pool's cannot.
        let other = power(&rows, &[3, 8, 12], 400, 8, 0.05).unwrap();
        assert_ne!(table.power[0][0], other.power[0][0]);
        assert_eq!(table.power[0][2], other.power[0][2]);
        let text = table.render();
        assert!(
            text.contains("time to goal (s): t-test") && !text.contains("NaN"),
            "{text}"
        );
    }

    #[test]
    fn sizes_and_pools_are_checked() {
        assert_eq!(parse_sizes("4..6").unwrap(), vec![4, 5, 6]);
        assert_eq!(parse_sizes("4..=5").unwrap(), vec![4, 5]);
        assert_eq!(parse_sizes("8").unwrap(), vec![8]);
        for bad in ["1..4", "6..4", "a..b", "4..1000", ""] {
            assert!(parse_sizes(bad).is_err(), "{bad}");
        }
        let rows = vec![row("P1", "glove", 1.0, 0), row("P1", "keyboard", 2.0, 0)];
        assert!(
            power(&rows, &[2], 10, 1, 0.05)
                .unwrap_err()
                .contains("at least 2")
        );
    }
}
