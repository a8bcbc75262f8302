//! Writing files without losing one: every writer of the project's tools goes through [`write_file`].
//!
//! - The bytes go to a temporary file in the target's folder, are synced, and the temporary file is renamed over
//!   the target: a crash or a full disk leaves the old file or the new one, never a partial one.
//! - A symlink is followed: its target is written, and the link stays a link.
//! - A path that exists and is not a regular file (a folder, a device, a FIFO) is refused.
//! - The temporary file is removed when anything fails.
//! - [`refuse_inputs`] refuses an output path that names one of the command's inputs.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The file a write to `path` lands in: `path`, or the file its symlinks lead to.
///
/// # Errors
/// When the path (or what it links to) exists and is not a regular file, or a link cannot be read.
pub fn resolve_target(path: &Path) -> io::Result<PathBuf> {
    let mut target = path.to_path_buf();
    for _ in 0..32 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)?;
                target = match target.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_file() => return Ok(target),
            Ok(_) => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "{} exists and is not a regular file; give the path of a file to write",
                        target.display()
                    ),
                ));
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(target),
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{}: too many levels of symbolic links", path.display()),
    ))
}

/// Write a file through `fill`, atomically (see the module docs).
///
/// # Errors
/// I/O errors, and a target that is not a regular file; the message names the path.
pub fn write_file_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let named = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let target = resolve_target(path).map_err(named)?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let (tmp, file) = create_temporary(&dir, &name).map_err(named)?;
    let result = (|| {
        let mut w = io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &target)?;
        // The rename is durable once the folder is synced (best effort: not every platform allows it).
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(named)
}

/// Write `bytes` to a file atomically (see the module docs).
///
/// # Errors
/// As [`write_file_with`].
pub fn write_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_file_with(path, |w| w.write_all(bytes))
}

/// A new temporary file beside the target, never one that exists.
fn create_temporary(dir: &Path, name: &str) -> io::Result<(PathBuf, std::fs::File)> {
    let pid = std::process::id();
    for k in 0..1000u32 {
        let tmp = dir.join(format!(".{name}.{pid}.{k}.tmp"));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        "no free temporary file name",
    ))
}

/// Whether two paths name the same file (after following links); `false` when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuse an output path that names one of the inputs: writing it would destroy the input.
///
/// # Errors
/// A message naming both.
pub fn refuse_inputs(output: &Path, inputs: &[&Path]) -> Result<(), String> {
    for input in inputs {
        if same_file(output, input) {
            return Err(format!(
                "the output {} is the input {}: writing it would destroy the input; choose another output path",
                output.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gp-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(d: &Path) -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn writes_replace_whole_files_and_leave_nothing_behind() {
        let d = dir("replace");
        let p = d.join("take.csv");
        write_file(&p, b"old").unwrap();
        write_file(&p, b"new contents").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        assert!(leftovers(&d).is_empty());
        // A failing writer leaves the old file and no temporary file.
        let err = write_file_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("take.csv"), "{err}");
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        assert!(leftovers(&d).is_empty());
        std::fs::remove_dir_all(&d).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_is_followed_and_stays_a_link() {
        let d = dir("link");
        let real = d.join("real.csv");
        write_file(&real, b"a").unwrap();
        let link = d.join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        write_file(&link, b"through the link").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"through the link");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn folders_and_devices_are_refused_and_inputs_are_protected() {
        let d = dir("refuse");
        let err = write_file(&d, b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        #[cfg(unix)]
        {
            let err = write_file(Path::new("/dev/null"), b"x").unwrap_err();
            assert!(err.to_string().contains("not a regular file"), "{err}");
        }
        let input = d.join("in.bvh");
        write_file(&input, b"HIERARCHY").unwrap();
        let same = d.join(".").join("in.bvh");
        let msg = refuse_inputs(&same, &[Path::new("other"), &input]).unwrap_err();
        assert!(msg.contains("destroy the input"), "{msg}");
        assert!(refuse_inputs(&d.join("out.bvh"), &[&input]).is_ok());
        std::fs::remove_dir_all(&d).ok();
    }
}
