//! Atomic file replacement, for every file Tactus writes: the content goes to a hidden file
//! beside the target, is flushed to disk (`fsync`), and is then renamed over the target. A
//! reader (a browser refreshing the report, a resumed collection, a second run) never sees half
//! a file, and a kill or a power cut leaves either the old file or the new one.
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::IoError;

/// A hidden temporary path in the same directory as `target` (a rename across file systems
/// would not be atomic), ending in `suffix` (some writers pick their format by extension). The
/// process id keeps concurrent runs apart.
pub fn temp_sibling(target: &Path, suffix: &str) -> Result<PathBuf, IoError> {
    let name = target.file_name().ok_or_else(|| {
        IoError::io(
            target,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"),
        )
    })?;
    let tmp = format!(
        ".{}.{}.tmp{suffix}",
        name.to_string_lossy(),
        std::process::id()
    );
    Ok(target.with_file_name(tmp))
}

/// Flushes the finished temporary file `tmp` to disk and moves it over `target`; on failure the
/// temporary file is removed.
pub fn commit(tmp: &Path, target: &Path) -> Result<(), IoError> {
    let synced = File::open(tmp).and_then(|f| f.sync_all());
    let done = synced
        .map_err(|e| IoError::io(tmp, e))
        .and_then(|()| std::fs::rename(tmp, target).map_err(|e| IoError::io(target, e)));
    if done.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    done
}

/// Writes `bytes` to `target` atomically.
pub fn write(target: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_with(target, |mut file| {
        file.write_all(bytes)?;
        Ok(file)
    })
}

/// Writes `target` atomically through `fill`, which writes the content into the temporary
/// file it is given and hands the file back (writers that take ownership of their file, as
/// Parquet's does, return it when closed). An error of `fill` removes the temporary file and
/// leaves `target` as it was.
pub fn write_with<F>(target: &Path, fill: F) -> Result<(), IoError>
where
    F: FnOnce(File) -> Result<File, FillError>,
{
    let tmp = temp_sibling(target, "")?;
    let file = File::create(&tmp).map_err(|e| IoError::io(&tmp, e))?;
    match fill(file) {
        Ok(file) => {
            drop(file);
            commit(&tmp, target)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(match e {
                FillError::Io(e) => IoError::io(target, e),
                FillError::File(e) => e,
            })
        }
    }
}

/// Why a [`write_with`] filler failed: an I/O error (reported against the target), or an error
/// that already says what and where.
#[derive(Debug)]
pub enum FillError {
    Io(std::io::Error),
    File(IoError),
}

impl From<std::io::Error> for FillError {
    fn from(e: std::io::Error) -> Self {
        FillError::Io(e)
    }
}

impl From<IoError> for FillError {
    fn from(e: IoError) -> Self {
        FillError::File(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("model.json");
        write(&target, b"old").unwrap();
        let e = write_with(&target, |mut f| {
            f.write_all(b"half")?;
            Err(FillError::Io(std::io::Error::other("disk full")))
        })
        .unwrap_err();
        assert!(e.to_string().contains("disk full"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "the temporary file was left behind");
        write(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
    }

    #[test]
    fn a_target_without_a_file_name_is_refused() {
        assert!(write(Path::new("/"), b"x").is_err());
    }
}
