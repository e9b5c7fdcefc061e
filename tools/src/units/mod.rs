//! `armloop install-units`: writes the systemd template units of the three daemons
//! (`armloop-plant@.service`, `armloop-driver@.service`, `armloop-controller@.service`) and the
//! host's `armloop-bridge.service` into DIR (default `/etc/systemd/system`), and for each `--scenario FILE` installs the scenario as
//! `<config-dir>/<arm>.toml` and the drop-in that binds that arm's controller to the backend
//! the scenario names. Everything is checked first (user, binaries, scenarios) and written all
//! or nothing (`write`). Conventions and directives: README, Running under systemd.

mod error;
pub mod templates;
mod write;

pub use error::UnitsError;
pub use templates::Backend;

use std::collections::BTreeMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use templates::{Common, CONTROLLER_TEMPLATE, DROPIN_FILE};
use write::Planned;

/// The system's unit folder for units an administrator installs.
pub const DEFAULT_UNIT_DIR: &str = "/etc/systemd/system";
/// Where the per-arm scenarios go by default.
pub const DEFAULT_CONFIG_DIR: &str = "/etc/armloop";
/// The programs the units start.
const BINARIES: [&str; 4] = ["controller", "plant-emulator", "hw-driver", "armloop"];

/// What `armloop install-units` was asked.
#[derive(Debug, Clone, Default)]
pub struct InstallRequest {
    /// `User=` (default: the user running the command).
    pub user: Option<String>,
    /// Unit folder (default [`DEFAULT_UNIT_DIR`]).
    pub dir: Option<PathBuf>,
    /// Scenario folder (default [`DEFAULT_CONFIG_DIR`]).
    pub config_dir: Option<PathBuf>,
    /// Folder of the daemon binaries (default: `ARMLOOP_BIN_DIR`, else beside `armloop`).
    pub bin_dir: Option<PathBuf>,
    /// One scenario per arm to install.
    pub scenarios: Vec<PathBuf>,
}

/// One arm an installation set up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InstalledArm {
    pub arm: String,
    pub backend: Backend,
}

/// What was written.
#[derive(Debug, Clone)]
pub struct Installed {
    pub files: Vec<PathBuf>,
    /// The scenario folder (where the bridge's `bridge.json5` belongs).
    pub config_dir: PathBuf,
    pub arms: Vec<InstalledArm>,
}

fn user_exists(name: &str) -> bool {
    let Ok(c) = CString::new(name) else {
        return false;
    };
    // SAFETY: getpwnam reads a NUL-terminated string we own; we only test the result for null
    // (this single-threaded command keeps no pointer into its static buffer).
    !unsafe { libc::getpwnam(c.as_ptr()) }.is_null()
}

fn current_user() -> Result<String, UnitsError> {
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    // SAFETY: getpwuid returns null or a pointer to a static entry, read at once and copied.
    let pw = unsafe { libc::getpwuid(uid) };
    if pw.is_null() {
        return Err(UnitsError::NoCurrentUser { uid });
    }
    // SAFETY: pw_name of a non-null entry is a NUL-terminated string.
    let name = unsafe { std::ffi::CStr::from_ptr((*pw).pw_name) };
    Ok(name.to_string_lossy().to_string())
}

fn absolute(flag: &'static str, p: &Path) -> Result<String, UnitsError> {
    if p.is_absolute() {
        Ok(p.display().to_string())
    } else {
        Err(UnitsError::RelativePath {
            flag,
            path: p.display().to_string(),
        })
    }
}

fn bin_dir(req: &InstallRequest) -> Result<String, UnitsError> {
    let dir = match (&req.bin_dir, std::env::var_os("ARMLOOP_BIN_DIR")) {
        (Some(d), _) => d.clone(),
        (None, Some(d)) => PathBuf::from(d),
        (None, None) => {
            let exe = std::env::current_exe().map_err(|e| UnitsError::BinDir {
                dir: "the folder of armloop".to_string(),
                reason: e.to_string(),
            })?;
            exe.parent().map(Path::to_path_buf).unwrap_or_default()
        }
    };
    let dir = dir.canonicalize().map_err(|e| UnitsError::BinDir {
        dir: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    for name in BINARIES {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.join(name);
        let ok = std::fs::metadata(&path)
            .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
            .unwrap_or(false);
        if !ok {
            return Err(UnitsError::MissingBinary {
                path: path.display().to_string(),
            });
        }
    }
    Ok(dir.display().to_string())
}

/// A scenario to install: checked as the controller checks it at start.
struct ArmScenario {
    arm: String,
    backend: Backend,
    file: String,
    text: String,
}

fn check_scenario(path: &Path) -> Result<ArmScenario, UnitsError> {
    let file = path.display().to_string();
    let bad = |reason: String| UnitsError::BadScenario {
        file: file.clone(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let scenario = scenarios::Scenario::load(path).map_err(|e| bad(e.to_string()))?;
    controller::runtime::check_scenario(&scenario, &file).map_err(|e| bad(e.to_string()))?;
    let backend = match scenario.hardware() {
        scenarios::HardwareBackend::Emulator => Backend::Plant,
        _ => Backend::Driver,
    };
    Ok(ArmScenario {
        arm: scenario.arm_name.clone(),
        backend,
        file,
        text,
    })
}

/// Checks everything, then writes the units (and per arm its scenario and drop-in), all or
/// nothing.
pub fn install(req: &InstallRequest) -> Result<Installed, UnitsError> {
    let user = match &req.user {
        Some(u) => u.clone(),
        None => current_user()?,
    };
    if !user_exists(&user) {
        return Err(UnitsError::UnknownUser { user });
    }
    let unit_dir = req
        .dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_UNIT_DIR));
    let config_dir = req
        .config_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_CONFIG_DIR));
    absolute("--dir", &unit_dir)?;
    let common = Common {
        user,
        bin_dir: bin_dir(req)?,
        config_dir: absolute("--config-dir", &config_dir)?,
        ipc_root: ipc_types::ipc_root().map_err(|e| UnitsError::BadScenario {
            file: ipc_types::ROOT_ENV.to_string(),
            reason: e.to_string(),
        })?,
    };
    let mut arms: BTreeMap<String, ArmScenario> = BTreeMap::new();
    for path in &req.scenarios {
        let s = check_scenario(path)?;
        if let Some(first) = arms.get(&s.arm) {
            return Err(UnitsError::DuplicateArm {
                arm: s.arm.clone(),
                first: first.file.clone(),
                second: s.file,
            });
        }
        arms.insert(s.arm.clone(), s);
    }
    let mut files = vec![
        Planned {
            path: unit_dir.join(Backend::Plant.template()),
            text: templates::plant_unit(&common),
        },
        Planned {
            path: unit_dir.join(Backend::Driver.template()),
            text: templates::driver_unit(&common),
        },
        Planned {
            path: unit_dir.join(CONTROLLER_TEMPLATE),
            text: templates::controller_unit(&common),
        },
        Planned {
            path: unit_dir.join(templates::BRIDGE_UNIT),
            text: templates::bridge_unit(&common),
        },
    ];
    for s in arms.values() {
        files.push(Planned {
            path: config_dir.join(format!("{}.toml", s.arm)),
            text: s.text.clone(),
        });
        files.push(Planned {
            path: unit_dir
                .join(templates::controller_dropin_dir(&s.arm))
                .join(DROPIN_FILE),
            text: templates::controller_dropin(&s.arm, s.backend, &s.file),
        });
    }
    write::write_all(&files)?;
    Ok(Installed {
        files: files.into_iter().map(|f| f.path).collect(),
        config_dir,
        arms: arms
            .into_values()
            .map(|s| InstalledArm {
                arm: s.arm,
                backend: s.backend,
            })
            .collect(),
    })
}

/// `armloop install-units`: exit 0 written, 2 nothing written (the error on stderr).
pub fn command(req: &InstallRequest) -> ExitCode {
    match install(req) {
        Ok(done) => {
            for f in &done.files {
                println!("wrote {}", f.display());
            }
            println!("next: systemctl daemon-reload");
            println!(
                "the bridge: write {}/{} (its zenoh endpoints), then systemctl enable --now {}",
                done.config_dir.display(),
                templates::BRIDGE_CONFIG,
                templates::BRIDGE_UNIT
            );
            for a in &done.arms {
                println!(
                    "arm {}: systemctl enable --now armloop-controller@{}.service (starts {} too)",
                    a.arm,
                    a.arm,
                    a.backend.instance(&a.arm)
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop install-units: error: {e}");
            ExitCode::from(2)
        }
    }
}
