//! Writing files without losing one: every writer of the project's tools goes through [`write_file`].
//!
//! - The bytes go to a temporary file in the target's folder, are synced, and the temporary file is renamed over
//!   the target: a crash or a full disk leaves the old file or the new one, never a partial one.
//! - A symlink is followed: its target is written, and the link stays a link ([`write_file_no_follow`], for
//!   files written into a folder by name such as plots, refuses a link instead).
//! - A path that exists and is not a regular file (a folder, a device, a FIFO) is refused.
//! - A replaced file keeps its permissions; a file with other hard links is refused (a rename would detach it
//!   from them silently).
//! - The temporary file is removed when anything fails.
//! - [`refuse_inputs`] refuses an output path that names one of the command's inputs, or a file an input
//!   refers to (a glTF's external buffer), through links and `..`.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The folder a file is in: its parent, or `.` for a bare name.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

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
    let dir = folder_of(&target);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    check_replaceable(&target).map_err(named)?;
    let (tmp, file) = create_temporary(dir, &name).map_err(named)?;
    let result = (|| {
        let mut w = io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        commit(&tmp, &target)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(named)
}

/// Refuse to replace `target` when it has other hard links: the new file would not be seen through them.
///
/// # Errors
/// A message naming the file and its link count.
pub fn check_replaceable(target: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let Ok(m) = std::fs::metadata(target)
            && m.is_file()
            && m.nlink() > 1
        {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} has {} hard links; replacing it would leave the other names with the old content: \
                     write to another path, or remove the other links first",
                    target.display(),
                    m.nlink()
                ),
            ));
        }
    }
    let _ = target;
    Ok(())
}

/// Move a complete, synced temporary file over `target`: the target's permissions are kept when it exists,
/// the rename is atomic, and the folder is synced (best effort: not every platform allows it).
///
/// # Errors
/// I/O errors; the target is then unchanged.
pub fn commit(tmp: &Path, target: &Path) -> io::Result<()> {
    check_replaceable(target)?;
    if let Ok(m) = std::fs::metadata(target) {
        std::fs::set_permissions(tmp, m.permissions())?;
    }
    std::fs::rename(tmp, target)?;
    let dir = folder_of(target);
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// As [`write_file`], but a `path` that is a symbolic link is refused rather than followed: for files a
/// command names itself inside a folder it was given (plots), where a planted link must not redirect the write.
///
/// # Errors
/// As [`write_file`], and a link.
pub fn write_file_no_follow(path: &Path, bytes: &[u8]) -> io::Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} is a symbolic link; it is not followed: remove it, or write to another folder",
                path.display()
            ),
        ));
    }
    write_file(path, bytes)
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

/// The canonical path of a file that may not exist yet: its folder's canonical path joined with its name.
fn canonical_even_if_missing(path: &Path) -> Option<PathBuf> {
    if let Ok(c) = std::fs::canonicalize(path) {
        return Some(c);
    }
    let name = path.file_name()?;
    Some(std::fs::canonicalize(folder_of(path)).ok()?.join(name))
}

/// The largest input file the project's readers take, bytes (1 GiB): a recording, a BVH take, a glTF file or
/// one of its buffers. Checked before reading, so a huge or sparse file is refused at once.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// The largest document the project reads whole as text, bytes (64 MiB): a calibration, a profile, a bend
/// range, a level, a session or a results file (a profile of 16 calibrations is a few MB).
pub const MAX_DOCUMENT_BYTES: u64 = 64 << 20;

/// Open a file to read: a regular file only (a FIFO would block and a device never end; both are refused
/// before opening), of at most `max_bytes`. The message says what is wrong and what to do; the caller names
/// the path (as every reader's error does), and a missing file keeps `NotFound`.
///
/// # Errors
/// A missing or unreadable file, a special file, or one too large.
pub fn open_input(path: &Path, max_bytes: u64) -> io::Result<std::fs::File> {
    let check = |m: &std::fs::Metadata| -> io::Result<()> {
        if !m.is_file() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a regular file (a folder, a device or a FIFO); give the path of a file",
            ));
        }
        if m.len() > max_bytes {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} bytes, more than the {max_bytes} this reader takes; split it or give a smaller file",
                    m.len()
                ),
            ));
        }
        Ok(())
    };
    check(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    // Checked again on the open file: the path may have been replaced in between.
    check(&file.metadata()?)?;
    Ok(file)
}

/// Read a whole input file ([`open_input`]'s checks), never more than `max_bytes`.
///
/// # Errors
/// As [`open_input`], and read errors.
pub fn read_input(path: &Path, max_bytes: u64) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let file = open_input(path, max_bytes)?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("grew past {max_bytes} bytes while it was read"),
        ));
    }
    Ok(bytes)
}

/// [`read_input`] of a text document of at most [`MAX_DOCUMENT_BYTES`], as UTF-8.
///
/// # Errors
/// As [`read_input`], and text that is not UTF-8 (`InvalidData`).
pub fn read_document(path: &Path) -> io::Result<String> {
    String::from_utf8(read_input(path, MAX_DOCUMENT_BYTES)?).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

/// The file a relative reference inside `base` names (a glTF buffer's URI): only beside `base` or in a folder
/// below it, after following links and `..`; never an absolute path or a URL. The message does not repeat
/// `base`: its caller names it.
///
/// # Errors
/// A reference that leaves `base`'s folder, an absolute one, or one that does not exist.
pub fn resolve_beside(base: &Path, reference: &str) -> Result<PathBuf, String> {
    // The caller names `base` (as the glTF importer's errors do).
    let refused = |why: &str| {
        format!(
            "refers to {reference:?}, {why}; a file it needs must be beside it or in a folder below it"
        )
    };
    if reference.contains("://")
        || Path::new(reference).is_absolute()
        || reference.starts_with('\\')
    {
        return Err(refused("an absolute path or URL"));
    }
    let folder = folder_of(base);
    let folder = std::fs::canonicalize(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let wanted = folder.join(reference);
    let real = std::fs::canonicalize(&wanted).map_err(|e| format!("{}: {e}", wanted.display()))?;
    if !real.starts_with(&folder) {
        return Err(refused("outside its folder"));
    }
    Ok(real)
}

/// Whether two paths name the same file (after following links); `false` when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuse an output path that names one of the inputs (or a file an input refers to, such as a glTF's
/// external buffer): writing it would destroy the input. Paths are compared after following links and `..`;
/// an output that does not exist yet is compared through its folder.
///
/// # Errors
/// A message naming both.
pub fn refuse_inputs(output: &Path, inputs: &[&Path]) -> Result<(), String> {
    let out = resolve_target(output)
        .ok()
        .and_then(|t| canonical_even_if_missing(&t));
    for input in inputs {
        let same = match (&out, std::fs::canonicalize(input)) {
            (Some(o), Ok(i)) => *o == i,
            _ => same_file(output, input),
        };
        if same {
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

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_mode_and_hard_links_are_not_detached() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("mode");
        let p = d.join("take.csv");
        write_file(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_file(&p, b"new").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let other = d.join("other-name.csv");
        std::fs::hard_link(&p, &other).unwrap();
        let err = write_file(&p, b"newer").unwrap_err().to_string();
        assert!(err.contains("2 hard links"), "{err}");
        assert_eq!(std::fs::read(&other).unwrap(), b"new");
        // A plot's name that is a planted link is refused, and its target is untouched.
        let victim = d.join("victim.txt");
        write_file(&victim, b"keep").unwrap();
        let plot = d.join("plot.svg");
        std::os::unix::fs::symlink(&victim, &plot).unwrap();
        let err = write_file_no_follow(&plot, b"<svg/>")
            .unwrap_err()
            .to_string();
        assert!(err.contains("symbolic link"), "{err}");
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
        std::fs::remove_dir_all(&d).ok();
    }

    #[cfg(unix)]
    #[test]
    fn inputs_are_regular_files_of_bounded_size_and_references_stay_below_their_file() {
        let d = dir("inputs");
        let f = d.join("take.csv");
        write_file(&f, b"0123456789").unwrap();
        assert_eq!(read_input(&f, 10).unwrap(), b"0123456789");
        let e = read_input(&f, 9).unwrap_err().to_string();
        assert!(e.contains("more than the 9"), "{e}");
        assert_eq!(read_document(&f).unwrap(), "0123456789");
        let missing = read_document(&d.join("none.ron")).unwrap_err();
        assert_eq!(missing.kind(), io::ErrorKind::NotFound);
        for special in ["/dev/zero", "/dev/null"] {
            let e = read_input(Path::new(special), MAX_INPUT_BYTES)
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a regular file"), "{special}: {e}");
        }
        let fifo = d.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            // Refused before opening: a read would block until a writer came.
            let e = read_input(&fifo, MAX_INPUT_BYTES).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        std::fs::create_dir_all(d.join("sub")).unwrap();
        write_file(&d.join("sub").join("b.bin"), b"x").unwrap();
        let base = d.join("walk.gltf");
        assert!(resolve_beside(&base, "sub/b.bin").is_ok());
        assert!(resolve_beside(&base, "take.csv").is_ok());
        for bad in [
            "../x.bin",
            "/etc/passwd",
            "sub/../../x",
            "http://example.com/b.bin",
        ] {
            assert!(resolve_beside(&base, bad).is_err(), "{bad}");
        }
        std::os::unix::fs::symlink("/etc/hostname", d.join("link.bin")).unwrap();
        let e = resolve_beside(&base, "link.bin").unwrap_err();
        assert!(e.contains("outside its folder"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn an_output_that_does_not_exist_yet_is_still_compared_through_its_folder() {
        let d = dir("missing");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let input = d.join("take.csv");
        write_file(&input, b"x").unwrap();
        let msg = refuse_inputs(&d.join("sub").join("..").join("take.csv"), &[&input]).unwrap_err();
        assert!(msg.contains("destroy the input"), "{msg}");
        assert!(refuse_inputs(&d.join("sub").join("take.csv"), &[&input]).is_ok());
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
