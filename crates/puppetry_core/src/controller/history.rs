//! The drivers' recent values: a fixed-capacity ring buffer that phase-shifted joints read from the past,
//! with lookups that follow the clock.

/// Samples of driver history kept for phase-shifted joints (at 240 Hz, about 4 s).
const HISTORY: usize = 1024;

/// A fixed-capacity ring buffer of (time, value), addressed by sample number (the count of pushes before it).
#[derive(Clone, Debug)]
pub(super) struct History {
    times: Box<[f64; HISTORY]>,
    values: Box<[f64; HISTORY]>,
    /// Samples pushed so far; the newest is number `count - 1`.
    count: usize,
    len: usize,
}

/// How far a hinted lookup walks before it falls back to a binary search.
const WALK: usize = 8;

impl History {
    pub(super) fn new() -> Self {
        History {
            times: Box::new([0.0; HISTORY]),
            values: Box::new([0.0; HISTORY]),
            count: 0,
            len: 0,
        }
    }

    pub(super) fn push(&mut self, t: f64, v: f64) {
        let slot = self.count % HISTORY;
        self.times[slot] = t;
        self.values[slot] = v;
        self.count += 1;
        self.len = (self.len + 1).min(HISTORY);
    }

    #[inline]
    fn time(&self, n: usize) -> f64 {
        self.times[n % HISTORY]
    }

    /// The value at time `t`, linearly interpolated; the oldest value before the history starts.
    pub(super) fn value_at(&self, t: f64) -> f64 {
        let mut hint = usize::MAX;
        self.value_at_hinted(t, &mut hint)
    }

    /// [`Self::value_at`], starting from the sample a previous lookup ended on (`hint`, updated). A lookup that moves
    /// with the clock finds its samples in a step or two and touches one or two cache lines instead of a
    /// binary search's ten.
    pub(super) fn value_at_hinted(&self, t: f64, hint: &mut usize) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let (first, last) = (self.count - self.len, self.count - 1);
        if t <= self.time(first) {
            *hint = first;
            return self.values[first % HISTORY];
        }
        if t >= self.time(last) {
            *hint = last;
            return self.values[last % HISTORY];
        }
        // Find `lo` with time(lo) <= t < time(lo + 1): here first <= lo < last.
        let mut lo = None;
        if (first..last).contains(hint) {
            let mut n = *hint;
            for _ in 0..WALK {
                if self.time(n) > t {
                    n -= 1; // time(first) < t, so n > first here
                } else if self.time(n + 1) <= t {
                    n += 1; // time(last) > t, so n + 1 < last here
                } else {
                    lo = Some(n);
                    break;
                }
            }
        }
        let lo = lo.unwrap_or_else(|| {
            let (mut lo, mut hi) = (first, last);
            while hi - lo > 1 {
                let m = lo + (hi - lo) / 2;
                if self.time(m) <= t {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            lo
        });
        *hint = lo;
        let (ta, tb) = (self.time(lo), self.time(lo + 1));
        let (va, vb) = (self.values[lo % HISTORY], self.values[(lo + 1) % HISTORY]);
        if tb > ta {
            va + (vb - va) * (t - ta) / (tb - ta)
        } else {
            vb
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hinted_history_lookups_match_the_binary_search() {
        let mut rng = glove_data::SplitMix64::new(9);
        let mut h = History::new();
        let mut t = 0.0;
        let mut hints = [usize::MAX; 3];
        // Three times round the ring, with jittered steps, repeated timestamps and lookups that move with the
        // clock, jump back, and fall before or after the history.
        for step in 0..3 * HISTORY {
            t += if step % 97 == 0 {
                0.0
            } else {
                0.004 * (0.5 + rng.uniform())
            };
            h.push(t, (t * 7.0).sin() + rng.normal() * 0.01);
            let queries = [t - 0.3, t - 0.3 + 0.02, t - 0.3 - 0.02];
            for (q, hint) in queries.into_iter().zip(&mut hints) {
                let q = if step % 211 == 0 { q - 2.0 } else { q };
                let binary = h.value_at(q);
                assert_eq!(h.value_at_hinted(q, hint), binary, "step {step}, t {q}");
            }
            let far = [t - 10.0, t + 1.0, t];
            for q in far {
                let mut hint = rng.next_u64() as usize % (h.count + 2);
                assert_eq!(
                    h.value_at_hinted(q, &mut hint),
                    h.value_at(q),
                    "step {step}, t {q}"
                );
            }
        }
    }
}
