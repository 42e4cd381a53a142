//! File output that never leaves a partial file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why an output could not be written. Nothing is left half written.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum WriteError {
    /// A name that cannot be the stem of a file inside its folder.
    #[error("{what} '{name}' cannot name a file inside the output folder: use 1 to 100 letters, digits, '.', '_', '+' or '-', not starting with '.' or '-'")]
    BadName {
        /// Where the name came from (a flag, a column, "the fit's name").
        what: String,
        /// The name as given.
        name: String,
    },
    /// The file exists and replacing it was not asked for.
    #[error("{} exists and replacing it was not asked for", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// The path exists and is a folder, a device or a pipe.
    #[error("{} exists and is not a regular file (a folder, device or pipe); penfit writes only regular files", path.display())]
    NotRegular {
        /// The path.
        path: PathBuf,
    },
    /// The operating system refused the write.
    #[error("cannot write {}: {message}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The content cannot be written in this form (for example a shot whose
    /// nose a shots table cannot hold), or encoding it failed.
    #[error("{0}")]
    Content(String),
}

impl WriteError {
    /// The path of an output that exists and was not to be replaced.
    pub fn existing(&self) -> Option<&Path> {
        match self {
            WriteError::Exists { path } => Some(path),
            _ => None,
        }
    }
}

/// Checks that `name` can be the stem of a file inside the folder it is
/// written to: 1 to 100 letters, digits, '.', '_', '+' or '-', not starting
/// with '.' or '-'. So a name never reaches another folder (`../x`, `/x`),
/// never makes a hidden file, and is never empty.
///
/// # Errors
/// [`WriteError::BadName`], with `what` saying where the name came from (a
/// flag, a column).
pub fn check_file_stem(what: &str, name: &str) -> Result<(), WriteError> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && !name.starts_with(['.', '-'])
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-'));
    if ok {
        Ok(())
    } else {
        Err(WriteError::BadName {
            what: what.to_string(),
            name: name.to_string(),
        })
    }
}

/// Checks, before any work, that [`atomic_write`] could write `path`: it
/// does not exist, or it is a regular file and `overwrite` is set.
///
/// # Errors
/// [`WriteError::Exists`] or [`WriteError::NotRegular`], as [`atomic_write`]
/// would give them.
pub fn check_output(path: &Path, overwrite: bool) -> Result<(), WriteError> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(WriteError::NotRegular {
            path: path.to_path_buf(),
        }),
        Ok(_) if !overwrite => Err(WriteError::Exists {
            path: path.to_path_buf(),
        }),
        _ => Ok(()),
    }
}

/// Writes `bytes` to `path` atomically: to a temporary file in the same folder,
/// flushed, then renamed over the target. Refuses to replace an existing file
/// unless `overwrite` is set.
///
/// # Errors
/// [`WriteError::Exists`] when the path exists and `overwrite` is false,
/// [`WriteError::NotRegular`] when it exists and is not a regular file
/// (whatever `overwrite` says), [`WriteError::Io`] when the write fails; the
/// target is then untouched.
pub fn atomic_write(path: &Path, bytes: &[u8], overwrite: bool) -> Result<(), WriteError> {
    atomic_write_with(path, overwrite, |f| f.write_all(bytes))
}

/// As [`atomic_write`], the temporary file's content written by `fill`: the
/// seam where a test makes a write fail part-way.
fn atomic_write_with(
    path: &Path,
    overwrite: bool,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    if let Ok(meta) = std::fs::metadata(path) {
        // Renaming over a folder, a device or a pipe would replace it with a
        // file: only regular files are ever replaced.
        if !meta.is_file() {
            return Err(WriteError::NotRegular {
                path: path.to_path_buf(),
            });
        }
    }
    if !overwrite && path.exists() {
        return Err(WriteError::Exists {
            path: path.to_path_buf(),
        });
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        fill(&mut f)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        WriteError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    })
}

#[cfg(test)]
mod fault_tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    /// A write that fails half-way (a full disk, a lost mount) leaves the old
    /// file as it was and no temporary file behind; the error names the
    /// target.
    #[test]
    fn the_old_file_survives_a_write_that_fails_half_way() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fit.toml");
        std::fs::write(&path, b"old contents\n").unwrap();
        let e = atomic_write_with(&path, true, |f| {
            f.write_all(b"new cont")?;
            Err(std::io::Error::other("no space left on device"))
        })
        .unwrap_err();
        assert!(matches!(&e, WriteError::Io { path: p, .. } if p == &path), "{e:?}");
        assert!(e.to_string().contains("no space left on device"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old contents\n");
        assert!(leftovers(dir.path()).is_empty(), "{:?}", leftovers(dir.path()));
        // Where there was no file, none appears.
        let fresh = dir.path().join("fresh.toml");
        assert!(atomic_write_with(&fresh, false, |_| Err(std::io::Error::other("fails"))).is_err());
        assert!(!fresh.exists() && leftovers(dir.path()).is_empty());
        // A write that completes replaces the file whole.
        atomic_write(&path, b"new contents\n", true).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new contents\n");
        assert!(leftovers(dir.path()).is_empty());
    }

    /// Until the rename, readers see the old file: the new content is only
    /// ever in the temporary file.
    #[test]
    fn the_target_keeps_its_old_content_until_the_rename() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, b"a,b\n1,2\n").unwrap();
        atomic_write_with(&path, true, |f| {
            f.write_all(b"a,b\n3,")?;
            assert_eq!(
                std::fs::read(&path)?,
                b"a,b\n1,2\n",
                "mid-write, the target is the old file"
            );
            f.write_all(b"4\n")
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"a,b\n3,4\n");
    }
}

#[cfg(test)]
mod stem_tests {
    use super::check_file_stem;

    #[test]
    fn a_name_stays_inside_its_folder() {
        for good in ["forrestal", "al1-1000", "cu_v2.5", "fit+a0", "A"] {
            assert!(check_file_stem("--name", good).is_ok(), "{good}");
        }
        let long = "x".repeat(101);
        for bad in [
            "",
            "../evil",
            "/x/evil",
            "a/b",
            "a\\b",
            ".hidden",
            "-f",
            "..",
            "sp ace",
            "é",
            long.as_str(),
        ] {
            let e = check_file_stem("--name", bad).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--name '{bad}' cannot name a file")),
                "{bad}: {e}"
            );
        }
    }
}

#[cfg(test)]
mod write_tests {
    use super::atomic_write;

    #[test]
    fn only_regular_files_are_replaced_even_when_forced() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("a-folder");
        std::fs::create_dir(&folder).unwrap();
        let e = atomic_write(&folder, b"x", true).unwrap_err();
        assert_eq!(e, super::WriteError::NotRegular { path: folder.clone() });
        assert!(e.to_string().contains("is not a regular file"), "{e}");
        assert!(folder.is_dir());
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            let fifo = dir.path().join("a-pipe");
            let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
            // SAFETY: mkfifo reads a valid NUL-terminated path.
            assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
            let e = atomic_write(&fifo, b"x", true).unwrap_err();
            assert_eq!(e, super::WriteError::NotRegular { path: fifo.clone() });
            assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        }
        // A regular file is replaced when asked, and refused otherwise.
        let file = dir.path().join("f.txt");
        super::check_output(&file, false).unwrap();
        atomic_write(&file, b"old", false).unwrap();
        assert_eq!(
            super::check_output(&file, false).unwrap_err().existing(),
            Some(file.as_path())
        );
        super::check_output(&file, true).unwrap();
        assert!(super::check_output(&folder, true).is_err());
        let e = atomic_write(&file, b"new", false).unwrap_err();
        assert_eq!(e.existing(), Some(file.as_path()));
        assert_eq!(std::fs::read(&file).unwrap(), b"old");
        atomic_write(&file, b"new", true).unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            3,
            "no temporary file left"
        );
    }
}
