//! Writes a set of files all or nothing: the folders first (remembering those it created),
//! then every file as a hidden temporary beside its final name, then the renames. A failure
//! before the renames removes the temporaries and the folders it created, so an error leaves
//! the target folders as they were.

use super::error::UnitsError;
use std::path::{Path, PathBuf};

/// One file to write: where, and its whole text.
#[derive(Debug, Clone)]
pub struct Planned {
    pub path: PathBuf,
    pub text: String,
}

fn unwritable(dir: &Path, e: impl ToString) -> UnitsError {
    UnitsError::Unwritable {
        dir: dir.display().to_string(),
        reason: e.to_string(),
    }
}

fn temp_of(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.armloop-tmp"))
}

/// Creates `dir` and its missing parents; returns those it created, deepest last.
fn create_dirs(dir: &Path, created: &mut Vec<PathBuf>) -> Result<(), UnitsError> {
    let mut missing = Vec::new();
    let mut cur = Some(dir);
    while let Some(d) = cur {
        if d.exists() {
            break;
        }
        missing.push(d.to_path_buf());
        cur = d.parent();
    }
    for d in missing.into_iter().rev() {
        std::fs::create_dir(&d).map_err(|e| unwritable(&d, e))?;
        created.push(d);
    }
    if !dir.is_dir() {
        return Err(unwritable(dir, "it is not a folder"));
    }
    Ok(())
}

fn undo(temps: &[PathBuf], created: &[PathBuf]) {
    for t in temps {
        let _ = std::fs::remove_file(t);
    }
    for d in created.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
}

/// Writes every planned file, or none (see the module documentation).
pub fn write_all(files: &[Planned]) -> Result<(), UnitsError> {
    let mut created = Vec::new();
    let mut temps = Vec::new();
    let staged = (|| {
        for f in files {
            let dir = f.path.parent().unwrap_or(Path::new("/"));
            create_dirs(dir, &mut created)?;
        }
        for f in files {
            let dir = f.path.parent().unwrap_or(Path::new("/"));
            let temp = temp_of(&f.path);
            std::fs::write(&temp, &f.text).map_err(|e| unwritable(dir, e))?;
            temps.push(temp);
        }
        Ok(())
    })();
    if let Err(e) = staged {
        undo(&temps, &created);
        return Err(e);
    }
    for (f, temp) in files.iter().zip(&temps) {
        if let Err(e) = std::fs::rename(temp, &f.path) {
            // Same folder, so a rename fails only if the folder changed under us.
            undo(&temps, &[]);
            return Err(unwritable(f.path.parent().unwrap_or(Path::new("/")), e));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("armloop-units-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("scratch");
        d
    }

    #[test]
    fn a_failure_leaves_nothing_behind() {
        let d = scratch("fail");
        let blocker = d.join("file");
        std::fs::write(&blocker, "x").expect("blocker");
        let files = [
            Planned {
                path: d.join("new/a.service"),
                text: "a".into(),
            },
            Planned {
                path: blocker.join("b.service"),
                text: "b".into(),
            },
        ];
        let e = write_all(&files).expect_err("a file as a folder");
        assert!(matches!(e, UnitsError::Unwritable { .. }), "{e}");
        let left: Vec<_> = std::fs::read_dir(&d)
            .expect("read")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("file")]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn writes_every_file() {
        let d = scratch("ok");
        let files = [
            Planned {
                path: d.join("x/a.service"),
                text: "a".into(),
            },
            Planned {
                path: d.join("b.conf"),
                text: "b".into(),
            },
        ];
        write_all(&files).expect("written");
        assert_eq!(
            std::fs::read_to_string(d.join("x/a.service")).expect("a"),
            "a"
        );
        assert_eq!(std::fs::read_to_string(d.join("b.conf")).expect("b"), "b");
        assert!(!d.join("x/.a.service.armloop-tmp").exists());
        let _ = std::fs::remove_dir_all(&d);
    }
}
