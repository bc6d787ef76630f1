//! Files written whole: a reader, or a run killed mid-write, sees the old file or the
//! new one, never half of one.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Marks the temporary files of [`write_atomic`]: `.NAME.tmp-PID` beside `NAME`.
const TEMPORARY: &str = ".tmp-";

/// The temporary file [`write_atomic`] writes `path` through in this process: in the
/// same directory, so that the rename is atomic, and named after the process, so that
/// two processes never write the same temporary.
pub(crate) fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}{TEMPORARY}{}", std::process::id()))
}

/// The file `temporary` (a file name) is a temporary of, if it is one of
/// [`write_atomic`]'s (`.NAME.tmp-PID` gives `NAME`).
pub(crate) fn temporary_of(temporary: &str) -> Option<&str> {
    let (target, pid) = temporary.strip_prefix('.')?.rsplit_once(TEMPORARY)?;
    (!target.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
        .then_some(target)
}

/// Writes `contents` to `path` whole: into [`temporary_path`], synced to the disk, then
/// renamed over `path`. On failure the temporary is removed and `path` is as it was.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    let written = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(contents)?;
        // Synced before the rename: otherwise a crash soon after can leave the new name
        // on a file whose data never reached the disk.
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    written?;
    // The rename itself reaches the disk with the directory; a directory that cannot
    // be opened or synced (not every platform allows it) leaves the rename to the system.
    if let Some(directory) = path.parent()
        && let Ok(d) = std::fs::File::open(if directory.as_os_str().is_empty() {
            Path::new(".")
        } else {
            directory
        })
    {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporaries_are_recognised_by_their_target() {
        let t = temporary_path(Path::new("out/checkpoint.json"));
        let name = t.file_name().unwrap().to_str().unwrap();
        assert_eq!(t.parent(), Some(Path::new("out")));
        assert_eq!(temporary_of(name), Some("checkpoint.json"));
        assert_eq!(temporary_of("checkpoint.json"), None);
        assert_eq!(temporary_of(".checkpoint.json.tmp-"), None);
        assert_eq!(temporary_of(".checkpoint.json.tmp-12x"), None);
    }

    #[test]
    fn a_file_is_replaced_whole_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("rotoropt-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.json");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert!(!temporary_path(&path).exists());
        // A directory in the way: the write fails and leaves nothing behind.
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(&blocked).unwrap();
        assert!(write_atomic(&blocked, b"x").is_err());
        assert!(!temporary_path(&blocked).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
