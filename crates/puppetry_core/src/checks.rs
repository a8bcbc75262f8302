//! The two checks every file type's validation is made of, with messages that name the field.

/// `v` is a finite number, else a message naming `field`.
pub(crate) fn finite(v: f64, field: &str) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{field} is {v}, not a finite number"))
    }
}

/// `v` lies in `lo..=hi` (so it is finite), else a message naming `field`.
pub(crate) fn within(v: f64, lo: f64, hi: f64, field: &str) -> Result<(), String> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!("{field} is {v:.6}, not between {lo} and {hi}"))
    }
}

/// Prefix a field path to a nested type's message (`skeleton` + `joints[3] ...` = `skeleton.joints[3] ...`).
pub(crate) fn inside(prefix: &str) -> impl Fn(String) -> String + '_ {
    move |m| format!("{prefix}.{m}")
}
