//! One console per run database: `feedtrack serve` holds an exclusive lock on a file
//! beside the database for as long as it runs, so a second one on the same file stops at
//! start-up, before it touches the database, instead of closing the first one's live run
//! as `aborted`.
//!
//! The lock is the kernel's (`flock`) on `DATABASE.writer`, held by an open file: it
//! ends with the process however that ends, so a crash leaves no stale lock. The file
//! holds the holder's process id, for the message. Other readers and writers of the
//! database (`feedtrack token`, a backup, the `sqlite3` shell) do not take it: only a
//! second console is refused.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Why the lock was not taken.
#[derive(Debug, thiserror::Error)]
pub enum WriterLockError {
    /// Another process holds it.
    #[error(
        "the run database {database} is in use by another feedtrack serve{holder}: one \
         console per database (stop it, or give this one another --db)"
    )]
    InUse {
        /// The database.
        database: PathBuf,
        /// ` (process N)` when the lock file names it.
        holder: String,
    },
    /// The lock file cannot be created or locked.
    #[error("cannot lock the run database {database} ({lock}): {source}")]
    Io {
        /// The database.
        database: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
}

/// The held lock; dropping it releases it.
#[derive(Debug)]
pub struct WriterLock {
    _file: File,
    path: PathBuf,
}

impl WriterLock {
    /// The lock file of `database`: its name with `.writer` appended.
    pub fn path_for(database: &Path) -> PathBuf {
        let mut name = database.as_os_str().to_owned();
        name.push(".writer");
        PathBuf::from(name)
    }

    /// Takes the lock of `database`, or says who holds it. Never waits.
    pub fn acquire(database: &Path) -> Result<WriterLock, WriterLockError> {
        let path = Self::path_for(database);
        let io = |source| WriterLockError::Io {
            database: database.to_owned(),
            lock: path.clone(),
            source,
        };
        // Not truncated on open: the holder's id must survive a refused second opener.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut text = String::new();
                let _ = file.read_to_string(&mut text);
                let holder = match text.trim().parse::<u32>() {
                    Ok(pid) => format!(" (process {pid})"),
                    Err(_) => String::new(),
                };
                return Err(WriterLockError::InUse {
                    database: database.to_owned(),
                    holder,
                });
            }
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        file.rewind().map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        file.flush().map_err(io)?;
        Ok(WriterLock { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_is_refused_naming_the_first_and_the_lock_ends_with_its_holder() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("runs.db");
        let first = WriterLock::acquire(&db).unwrap();
        assert_eq!(first.path(), dir.path().join("runs.db.writer"));
        // flock locks belong to the open file, so a second open in this process is
        // refused just as another process's would be.
        let err = WriterLock::acquire(&db).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, WriterLockError::InUse { .. }), "{text}");
        assert!(
            text.contains(&format!("(process {})", std::process::id())),
            "{text}"
        );
        drop(first);
        let again = WriterLock::acquire(&db).expect("free once the holder is gone");
        drop(again);
    }

    #[test]
    fn a_lock_file_in_a_missing_folder_is_an_io_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("no-such-folder").join("runs.db");
        let err = WriterLock::acquire(&db).unwrap_err();
        assert!(matches!(err, WriterLockError::Io { .. }), "{err}");
        assert!(err.to_string().contains("runs.db.writer"), "{err}");
    }
}
