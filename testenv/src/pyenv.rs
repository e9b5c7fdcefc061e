//! The tests' Python: a virtual environment in `<target>/pyenv/` built on first use from the
//! pinned `tools/verify/requirements.txt` (MuJoCo, numpy, hdrhistogram), under a file lock,
//! and reused while a stamp of the requirements and the base interpreter still matches.

use crate::{apt, fnv, lock, root, run, target_dir, workspace_root, ProvisionError};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The interpreter the environment is built from (the first `python3` on PATH).
const BASE: &str = "python3";
/// Written into the environment last, so a half-built one is never reused.
const STAMP: &str = "armloop-stamp";

/// The environment's interpreter, built or checked once per test process.
pub fn python() -> Result<&'static Path, &'static ProvisionError> {
    static PY: OnceLock<Result<PathBuf, ProvisionError>> = OnceLock::new();
    PY.get_or_init(provision).as_ref().map(PathBuf::as_path)
}

/// [`python`], panicking with the provisioning error (for tests, which fail on it).
pub fn require_python() -> &'static Path {
    match python() {
        Ok(p) => p,
        Err(e) => panic!("the tests' Python environment: {e}"),
    }
}

fn provision() -> Result<PathBuf, ProvisionError> {
    let dir = target_dir().join("pyenv");
    let requirements = workspace_root().join("tools/verify/requirements.txt");
    let _lock = lock::exclusive(&target_dir().join("pyenv.lock"))?;

    let identity = base_identity()?;
    let pinned = std::fs::read(&requirements)
        .map_err(|e| ProvisionError::io(format!("cannot read {}", requirements.display()), e))?;
    let stamp = fnv::hex(&[&pinned, identity.as_bytes()]);
    let py = dir.join("bin/python");
    if std::fs::read_to_string(dir.join(STAMP)).ok().as_deref() == Some(stamp.as_str())
        && works(Command::new(&py).args(["-c", "import sys"]))
    {
        return Ok(py);
    }

    eprintln!(
        "armloop-testenv: building {} from {} (once; later runs reuse it)",
        dir.display(),
        requirements.display()
    );
    create_venv(&dir)?;
    let ran = run::run(
        Command::new(&py)
            .args(["-m", "pip", "install", "--disable-pip-version-check"])
            .args(["--no-input", "--retries", "2", "--timeout", "30", "-r"])
            .arg(&requirements),
        "pip install",
    )?;
    if !ran.ok {
        return Err(ProvisionError::PipInstall {
            requirements,
            dir,
            status: ran.status,
            output: ran.tail,
        });
    }
    std::fs::write(dir.join(STAMP), &stamp).map_err(|e| {
        ProvisionError::io(format!("cannot write {}", dir.join(STAMP).display()), e)
    })?;
    Ok(py)
}

/// The base interpreter's version and prefix: the environment is rebuilt when they change.
/// Installs Debian's python3 (as root) when there is none.
fn base_identity() -> Result<String, ProvisionError> {
    let probe = || {
        Command::new(BASE)
            .args([
                "-c",
                "import sys; print(sys.version); print(sys.base_prefix)",
            ])
            .output()
    };
    let first = probe();
    if !matches!(&first, Ok(o) if o.status.success()) {
        let detail = match &first {
            Ok(o) => format!(
                "`{BASE}` exited with {}: {}",
                o.status,
                String::from_utf8_lossy(&o.stderr).trim()
            ),
            Err(e) => e.to_string(),
        };
        apt::ensure("the Python checks", "python3", || {
            works(Command::new(BASE).args(["-c", "import sys"]))
        })
        .map_err(|e| match e {
            ProvisionError::NotRoot { .. } => ProvisionError::PythonAbsent { detail },
            apt => ProvisionError::PythonAbsent {
                detail: format!("{detail}; and, as root: {apt}"),
            },
        })?;
    }
    let out = probe().map_err(|e| ProvisionError::PythonAbsent {
        detail: e.to_string(),
    })?;
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `python3 -m venv dir`, from scratch; as root installs Debian's python3-venv if needed.
fn create_venv(dir: &Path) -> Result<(), ProvisionError> {
    let attempt = || -> Result<run::Ran, ProvisionError> {
        if dir.exists() {
            std::fs::remove_dir_all(dir)
                .map_err(|e| ProvisionError::io(format!("cannot remove {}", dir.display()), e))?;
        }
        run::run(
            Command::new(BASE).args(["-m", "venv"]).arg(dir),
            "python3 -m venv",
        )
    };
    let ran = attempt()?;
    if !ran.ok && root::is_root() {
        // Debian's python3 ships `venv` and `ensurepip` in a separate package.
        return match apt::ensure("python3 -m venv", "python3-venv", || {
            attempt().map(|r| r.ok).unwrap_or(false)
        }) {
            Err(apt @ ProvisionError::AptInstall { .. }) => Err(ProvisionError::VenvModuleAbsent {
                python: BASE.to_string(),
                dir: dir.to_path_buf(),
                output: format!("{}\nand, as root: {apt}", ran.tail),
            }),
            other => other,
        };
    }
    if ran.ok {
        return Ok(());
    }
    Err(ProvisionError::VenvModuleAbsent {
        python: BASE.to_string(),
        dir: dir.to_path_buf(),
        output: ran.tail,
    })
}

fn works(cmd: &mut Command) -> bool {
    cmd.output().map(|o| o.status.success()).unwrap_or(false)
}
