//! The output directory of one optimisation run, made safe to share: a lock keeps a
//! second run out while one runs, an earlier run is not overwritten unless asked, every
//! file is written whole, and a directory that cannot be written is found before the
//! first analysis rather than after the first iteration.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::OptimizationError;
use crate::files;

/// The checkpoint's file name in the output directory.
pub(super) const CHECKPOINT: &str = "checkpoint.json";

/// The lock's file name inside the output directory.
const LOCK: &str = ".lock";

/// A file [`OutDir::prepare`] writes (through [`files::write_atomic`], so a rename
/// too) and removes to learn that the directory can be written.
const PROBE: &str = ".rotoropt-probe";

/// The files whose presence marks an earlier run: its checkpoint, or its optimum.
const RUN_MARKERS: [&str; 2] = ["checkpoint.json", "optimum.json"];

/// How a run treats what an earlier run left in the directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Start {
    /// Refuse a directory that holds an earlier run.
    Fresh,
    /// Continue the earlier run from its checkpoint.
    Resume,
    /// Remove the earlier run's files and start afresh.
    Overwrite,
}

/// An output directory held by this run (its lock is released when this is dropped,
/// on every way out of the run, a panic included).
pub(super) struct OutDir {
    path: PathBuf,
    _lock: Lock,
}

impl OutDir {
    /// Creates `path` if missing, takes its lock, and checks before any analysis that
    /// the run can write there: none of `written` (this run's file names) is a
    /// directory, a file can be created and renamed, and the directory holds no earlier
    /// run unless `start` says what to do with it. Temporaries left by a killed run are
    /// removed; [`Start::Overwrite`] also removes `every_output` (the names of every
    /// file any run writes), and only those: the user's own files stay.
    pub(super) fn prepare(
        path: &Path,
        start: Start,
        written: &[String],
        every_output: &[String],
    ) -> Result<OutDir, OptimizationError> {
        let shown = path.display().to_string();
        let fail = |message: String| OptimizationError::OutDir {
            path: shown.clone(),
            message,
        };
        std::fs::create_dir_all(path).map_err(|e| {
            fail(format!(
                "cannot create the output directory: {e}; give an --out that can be created"
            ))
        })?;
        let lock = Lock::take(path)?;
        for name in written {
            let file = path.join(name);
            if file.is_dir() {
                return Err(OptimizationError::OutDir {
                    path: file.display().to_string(),
                    message: "is a directory, where the run writes a file; remove it or give another --out".to_string(),
                });
            }
        }
        let probe = path.join(PROBE);
        files::write_atomic(&probe, b"")
            .and_then(|()| std::fs::remove_file(&probe))
            .map_err(|e| {
                fail(format!(
                    "cannot write in the output directory: {e}; give an --out you can write to"
                ))
            })?;
        if start == Start::Fresh {
            let found: Vec<&str> = RUN_MARKERS
                .into_iter()
                .filter(|name| path.join(name).exists())
                .collect();
            if !found.is_empty() {
                return Err(fail(format!(
                    "holds an earlier run ({}); use --resume to continue it or --force to start afresh (which removes the earlier run's files)",
                    found.join(", ")
                )));
            }
        }
        let remove = |file: PathBuf| match std::fs::remove_file(&file) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(OptimizationError::OutDir {
                path: file.display().to_string(),
                message: format!("cannot remove the earlier run's file: {e}"),
            }),
            _ => Ok(()),
        };
        // Under the lock no one else writes here: any temporary of ours is a killed
        // run's, half written.
        let entries = std::fs::read_dir(path)
            .map_err(|e| fail(format!("cannot list the output directory: {e}")))?;
        for entry in entries.flatten() {
            let name = entry.file_name();
            let is_ours = name
                .to_str()
                .and_then(files::temporary_of)
                .is_some_and(|of| of == PROBE || every_output.iter().any(|output| output == of));
            if is_ours && entry.path().is_file() {
                remove(entry.path())?;
            }
        }
        if start == Start::Overwrite {
            for name in every_output {
                let file = path.join(name);
                if file.is_file() {
                    remove(file)?;
                }
            }
        }
        Ok(OutDir {
            path: path.to_path_buf(),
            _lock: lock,
        })
    }

    /// The directory.
    pub(super) fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `text` to the file `name` in the directory, whole.
    pub(super) fn write(&self, name: &str, text: &str) -> Result<(), OptimizationError> {
        let path = self.path.join(name);
        files::write_atomic(&path, text.as_bytes()).map_err(|source| OptimizationError::Output {
            path: path.display().to_string(),
            source,
        })
    }
}

/// Who holds a lock, as written in it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Holder {
    pid: u32,
    host: String,
    /// UTC, RFC 3339.
    started: String,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pid {} on {}, started at {}",
            self.pid, self.host, self.started
        )
    }
}

impl Holder {
    fn this_process() -> Holder {
        Holder {
            pid: std::process::id(),
            host: host_name(),
            started: utc_now(),
        }
    }

    /// Whether the holder may still be running. Only a process on this host can be
    /// looked for, and only where `/proc` lists the processes (Linux); anywhere else
    /// the lock is taken to be live, so that a running optimisation is never joined.
    fn may_be_running(&self) -> bool {
        let processes = Path::new("/proc");
        self.host != host_name()
            || !processes.join("self").exists()
            || processes.join(self.pid.to_string()).exists()
    }
}

/// `DIR/.lock`, created exclusively and holding its [`Holder`]; removed on drop.
struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Takes the lock of the directory `dir`. A lock whose holder is no longer running
    /// (a killed run's) is taken over with a warning on stderr; a live one refuses.
    /// (Two runs taking over the same stale lock at the same instant could both
    /// succeed: the window is between reading the stale lock and creating the new one.)
    fn take(dir: &Path) -> Result<Lock, OptimizationError> {
        let path = dir.join(LOCK);
        let shown = path.display().to_string();
        let fail = |message: String| OptimizationError::OutDir {
            path: shown.clone(),
            message,
        };
        let me = Holder::this_process();
        let text = serde_json::to_string(&me).expect("lock holders serialise") + "\n";
        // A few rounds: a lock can vanish between finding it and reading it (its run
        // ended), or be taken by another run between removing a stale one and creating.
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut file) => {
                    let lock = Lock { path: path.clone() };
                    file.write_all(text.as_bytes())
                        .and_then(|()| file.sync_all())
                        .map_err(|e| fail(format!("cannot write the lock: {e}")))?;
                    return Ok(lock);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => {
                    return Err(fail(format!(
                        "cannot create the lock: {e}; give an --out you can write to"
                    )));
                }
            }
            let held = match std::fs::read_to_string(&path) {
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(fail(format!("cannot read the lock: {e}"))),
                Ok(held) => held,
            };
            let holder: Holder = serde_json::from_str(&held).map_err(|e| {
                fail(format!(
                    "not a lock rotoropt can read ({e}); if no rotoropt optimize is running on {}, remove {shown}",
                    dir.display()
                ))
            })?;
            if holder.may_be_running() {
                let advice = if holder.host == me.host {
                    "wait for it to end, or give another --out".to_string()
                } else {
                    format!(
                        "it runs on another host, so whether it still runs cannot be told from here: wait for it to end, or, if it no longer runs, remove {shown}"
                    )
                };
                return Err(OptimizationError::Locked {
                    lock: shown.clone(),
                    holder: holder.to_string(),
                    advice,
                });
            }
            eprintln!(
                "warning: {shown}: the rotoropt optimize that held it ({holder}) no longer runs; taking the lock over"
            );
            match std::fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(fail(format!("cannot remove the stale lock: {e}")));
                }
                _ => {}
            }
        }
        Err(fail(
            "other runs keep taking and releasing the lock; try again".to_string(),
        ))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// This machine's name, for the lock (a process can only be looked for on its own host).
fn host_name() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|f| {
            std::fs::read_to_string(f)
                .ok()
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
        })
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "an unknown host".to_string())
}

/// Now, UTC, as RFC 3339 to the second.
fn utc_now() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, second) = (seconds / 86_400, seconds % 86_400);
    let (year, month, day) = civil_from_days(days as i64);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        second / 3600,
        second / 60 % 60,
        second % 60
    )
}

/// The proleptic Gregorian date `days` after 1970-01-01 (Hinnant's `civil_from_days`:
/// eras of 400 years, each year counted from 1 March so that the leap day comes last).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let shifted_month = (5 * day_of_year + 2) / 153;
    let day = (day_of_year - (153 * shifted_month + 2) / 5 + 1) as u32;
    let month = if shifted_month < 10 {
        shifted_month + 3
    } else {
        shifted_month - 9
    } as u32;
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn days_since_the_epoch_are_calendar_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(59), (1970, 3, 1));
        // 2000 was a leap year (divisible by 400), 1900 was not.
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(11_017), (2000, 3, 1));
        assert_eq!(civil_from_days(-25_508), (1900, 3, 1));
        assert_eq!(civil_from_days(19_722), (2023, 12, 31));
    }
}
