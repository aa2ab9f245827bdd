//! The one writer of output files: a set of files put in place together.
//!
//! [`write_set`] writes every file of the set to a temporary file in the destination
//! directory (the `tempfile` crate; flushed and synced), and only when all of them were
//! written renames them into place. A rename that fails half-way undoes the ones before it:
//! each file it replaced was first moved aside, and is moved back. So after an error the
//! directory holds the previous set as it was (and no temporary file), and after success
//! the whole new set. Files of the previous set that the new one no longer has (`previous`,
//! e.g. figures of an earlier run when this one draws none) are removed after the new set
//! is in place. Errors name the final path of the file concerned, never a temporary one.
//!
//! ```
//! use redres::output::write_set;
//! let dir = std::env::temp_dir().join(format!("redres-doc-output-{}", std::process::id()));
//! let files = vec![("a.txt".to_string(), b"one".to_vec()), ("b.txt".to_string(), b"two".to_vec())];
//! let written = write_set(&dir, &files, &[]).unwrap();
//! assert_eq!(written, [dir.join("a.txt"), dir.join("b.txt")]);
//! // The next set no longer has b.txt: it was the previous set's, so it goes.
//! write_set(&dir, &files[..1], &["a.txt".to_string(), "b.txt".to_string()]).unwrap();
//! assert!(dir.join("a.txt").is_file() && !dir.join("b.txt").exists());
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use crate::error::{Error, Result};
use rayon::prelude::*;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::{Builder, TempPath};

/// Whether `name` is a plain file name (no directory part, not `.` or `..`).
fn plain_name(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty()
        && p.file_name().is_some_and(|f| f == p.as_os_str())
        && name != "."
        && name != ".."
}

/// Write `files` (name, bytes) into `dir` as one set; remove the files of `previous` (names
/// of the set this one replaces) that are not in `files`. Returns the paths written, in
/// order.
///
/// Errors, each naming the final path: a name that is not a plain file name; `dir` cannot
/// be created; a directory where a file of the set is to go ([`Error::OutputBlocked`],
/// checked before anything is written); a write or rename failure ([`Error::Io`]).
pub fn write_set(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    previous: &[String],
) -> Result<Vec<PathBuf>> {
    for (name, _) in files {
        if !plain_name(name) {
            return Err(Error::io(
                dir.join(name),
                std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "an output name must be a plain file name",
                ),
            ));
        }
    }
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let dests: Vec<PathBuf> = files.iter().map(|(n, _)| dir.join(n)).collect();
    if let Some(d) = dests.iter().find(|d| d.is_dir()) {
        return Err(Error::OutputBlocked { path: d.clone() });
    }
    // The temporary files written and synced in parallel (rayon): each sync waits for the
    // disk, and the syncs of the set overlap instead of queueing (Case 3: three files of
    // 0.6 MB, 0.55 MB and 4 kB, ~15 ms one after another, `strace -T`). The first error in
    // the set's order is the one reported; every temporary file is removed on an error.
    let written: Vec<std::io::Result<TempPath>> = files
        .par_iter()
        .map(|(_, bytes)| write_temp(dir, bytes))
        .collect();
    let temps = written
        .into_iter()
        .zip(&dests)
        .map(|(t, dest)| t.map_err(|e| Error::io(dest, e)))
        .collect::<Result<Vec<TempPath>>>()?;
    place(dir, temps, &dests)?;
    for name in previous {
        if plain_name(name) && !files.iter().any(|(n, _)| n == name) {
            let p = dir.join(name);
            if p.is_file() {
                fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
    }
    Ok(dests)
}

/// `bytes` in a new temporary file of `dir`, synced to disk.
/// Created with mode 0o666 less the umask, as `File::create` would (tempfile's own default
/// is 0o600, which would make every output private to its owner).
fn write_temp(dir: &Path, bytes: &[u8]) -> std::io::Result<TempPath> {
    let mut builder = Builder::new();
    builder.prefix(".redres-new-");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let mut f = builder.tempfile_in(dir)?;
    f.write_all(bytes)?;
    f.as_file().sync_all()?;
    Ok(f.into_temp_path())
}

/// Rename `temps` onto `dests`, all or none: on a failure, put back what was replaced.
fn place(dir: &Path, temps: Vec<TempPath>, dests: &[PathBuf]) -> Result<()> {
    // (destination, the file it held before, moved aside) for each file placed so far.
    let mut placed: Vec<(&PathBuf, Option<TempPath>)> = Vec::with_capacity(dests.len());
    let mut failure = None;
    for (tmp, dest) in temps.into_iter().zip(dests) {
        let backup = match set_aside(dir, dest) {
            Ok(b) => b,
            Err(e) => {
                failure = Some(Error::io(dest, e));
                break;
            }
        };
        if let Err(e) = tmp.persist(dest) {
            if let Some(b) = &backup {
                let _ = fs::rename(b, dest);
            }
            failure = Some(Error::io(dest, e.error));
            break;
        }
        placed.push((dest, backup));
    }
    let Some(err) = failure else {
        return Ok(()); // the backups are deleted as they drop
    };
    for (dest, backup) in placed.into_iter().rev() {
        match backup {
            Some(b) => {
                let _ = fs::rename(&b, dest);
            }
            None => {
                let _ = fs::remove_file(dest);
            }
        }
    }
    Err(err)
}

/// Move an existing `dest` to a temporary name in `dir` (deleted when the returned path
/// drops); `None` when there is nothing at `dest`.
fn set_aside(dir: &Path, dest: &Path) -> std::io::Result<Option<TempPath>> {
    if !dest.exists() {
        return Ok(None);
    }
    let backup = Builder::new()
        .prefix(".redres-old-")
        .tempfile_in(dir)?
        .into_temp_path();
    fs::rename(dest, &backup)?;
    Ok(Some(backup))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("redres-output-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// The set gets the permissions `File::create` gives (0o666 less the umask), not
    /// tempfile's private 0o600.
    #[cfg(unix)]
    #[test]
    fn outputs_have_the_permissions_of_an_ordinary_new_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("mode");
        fs::create_dir_all(&dir).unwrap();
        fs::File::create(dir.join("plain")).unwrap();
        write_set(&dir, &[("a.txt".to_string(), b"a".to_vec())], &[]).unwrap();
        let mode = |n: &str| fs::metadata(dir.join(n)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode("a.txt"), mode("plain"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_blocking_directory_stops_the_whole_set_before_anything_is_written() {
        let dir = scratch("blocked");
        fs::create_dir_all(dir.join("b.txt")).unwrap();
        fs::write(dir.join("a.txt"), b"old").unwrap();
        let files = vec![
            ("a.txt".to_string(), b"new".to_vec()),
            ("b.txt".to_string(), b"new".to_vec()),
        ];
        let e = write_set(&dir, &files, &[]).unwrap_err();
        assert!(
            matches!(&e, Error::OutputBlocked { path } if *path == dir.join("b.txt")),
            "{e}"
        );
        assert_eq!(fs::read(dir.join("a.txt")).unwrap(), b"old");
        assert_eq!(names(&dir), ["a.txt", "b.txt"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_rename_puts_the_previous_set_back() {
        let dir = scratch("rollback");
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("a.txt"), b"old a").unwrap();
        write_set(&dir, &[("a.txt".to_string(), b"new a".to_vec())], &[]).unwrap();
        assert_eq!(fs::read(dir.join("a.txt")).unwrap(), b"new a");
        // The second rename of a set fails (its directory is missing): the first is undone.
        let t1 = write_temp(&dir, b"newer a").unwrap();
        let t2 = write_temp(&dir, b"b").unwrap();
        let dests = [dir.join("a.txt"), dir.join("missing").join("b.txt")];
        let e = place(&dir, vec![t1, t2], &dests).unwrap_err();
        assert!(e.to_string().contains("missing/b.txt"), "{e}");
        assert_eq!(fs::read(dir.join("a.txt")).unwrap(), b"new a");
        assert_eq!(names(&dir), ["a.txt"], "temporary files left behind");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn names_must_be_plain() {
        let dir = scratch("names");
        for bad in ["", "..", "sub/x", "/abs"] {
            let files = vec![(bad.to_string(), Vec::new())];
            assert!(write_set(&dir, &files, &[]).is_err(), "{bad:?}");
        }
        let _ = fs::remove_dir_all(&dir);
    }
}
