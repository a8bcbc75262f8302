//! Helpers for the project's tests (not published, not part of any crate's API): locating the shared motion capture (`../shared/data/mocap/` beside the
//! repository), finding the numbers of a text file to corrupt in the fuzz tests, and running a command-line tool
//! under a time limit.

use std::io::Write;
use std::path::PathBuf;

/// The path of a shared mocap file, or `None` when it is missing outside CI. The reason is written straight
/// to the terminal's stderr, past the test harness's output capture, so a skip is never silent (the build
/// script warns too).
///
/// # Panics
/// When `CI` is set and the file is missing: tests that need real data must fail, not skip, in CI.
pub fn mocap(name: &str) -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mocap");
    let path = root.join(name);
    if path.is_file() {
        return Some(path);
    }
    skip(&format!("shared mocap file {} is missing", path.display()));
    None
}

/// Say that a test skips, and why, where the person running the tests sees it: straight to the terminal's
/// stderr, past the test harness's output capture, as a line `skipping a test: REASON` that `.ci/run` counts
/// into its summary (`N skipped`).
///
/// # Panics
/// When `CI` is set: in CI a test that needs something fails rather than skips.
pub fn skip(reason: &str) {
    assert!(
        std::env::var_os("CI").is_none(),
        "{reason} (CI is set, so this test fails rather than skips)"
    );
    // `eprintln!` would be captured by the test harness and shown only for a failing test.
    let _ = writeln!(std::io::stderr(), "skipping a test: {reason}");
}

/// Positions and lengths (in bytes) of the numbers in a text (RON, CSV, JSON): a run of digits, signs, points
/// and exponents that starts with a digit or a minus not preceded by a letter, digit or underscore. The fuzz
/// tests replace them with hostile values.
pub fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"-+.eE".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i - s));
        } else {
            i += 1;
        }
    }
    out
}

/// Run the program `exe` with `args`, killed after `limit_s` seconds: the exit code and what it wrote to
/// stderr. A run past the limit fails the test (a hang is a bug) rather than stalling the test run.
///
/// # Panics
/// When the program cannot be started or runs past the limit.
pub fn run_within(exe: &str, args: &[&str], limit_s: f64) -> (i32, String) {
    use std::io::Read;
    let mut child = std::process::Command::new(exe)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{exe}: {e}"));
    // Read stderr on its own thread, so that a chatty program never blocks on a full pipe.
    let mut stderr = child.stderr.take().expect("stderr is piped");
    let reader = std::thread::spawn(move || {
        let mut err = String::new();
        stderr.read_to_string(&mut err).ok();
        err
    });
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("waiting on the program") {
            let err = reader.join().unwrap_or_default();
            return (status.code().unwrap_or(-1), err);
        }
        if start.elapsed().as_secs_f64() > limit_s {
            child.kill().ok();
            child.wait().ok();
            panic!("{exe} {args:?} still ran after {limit_s} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_numbers_but_not_names() {
        let text = "(a1: -2.5e3, b: [7, x_9], c: 0.1)";
        let found: Vec<&str> = super::number_spans(text)
            .into_iter()
            .map(|(s, n)| &text[s..s + n])
            .collect();
        assert_eq!(found, ["-2.5e3", "7", "0.1"]);
    }
}
