//! `armloop up [--scenario FILE] [--arm NAME] [--out DIR]`: starts one arm's daemons detached
//! (each in a process group of its own, no parent-death signal: they outlive the command), the
//! plant (or driver) and the controller in service mode, with their pid files and logs in the
//! run folder; refuses an arm that is already up; returns once the control service answers.
//! Several arms share a host: each `up` names its own arm (the scenario's `arm_name`, or
//! `--arm`), and only that arm's nodes are looked at (dead nodes of any arm are cleaned).

use super::ctl;
use crate::daemons::daemon_dir_with;
use crate::error::ToolError;
use crate::launcher::{plan, resolve_scenario, Driver, LaunchOptions, RunRequest};
use crate::run_dir;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What `up` started.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Up {
    pub arm: String,
    pub dir: PathBuf,
    pub controller_pid: u32,
    pub plant_pid: u32,
    pub plant: &'static str,
}

/// Starts the daemons of the scenario `scenario` (default: the built-in default).
pub fn up(scenario: Option<PathBuf>, out: Option<PathBuf>) -> Result<Up, ToolError> {
    up_arm(scenario, None, out)
}

/// As [`up`], the scenario's `arm_name` replaced by `arm` when given (one scenario file for
/// several arms). The default run folder is `runs/<UTC timestamp>-<arm>`.
pub fn up_arm(
    scenario: Option<PathBuf>,
    arm: Option<&str>,
    out: Option<PathBuf>,
) -> Result<Up, ToolError> {
    let req = RunRequest {
        scenario,
        duration_s: None,
        out,
    };
    let (mut s, file) = resolve_scenario(&req)?;
    if let Some(a) = arm {
        ipc_types::validate_arm_name(a)?;
        s.arm_name = a.to_string();
        s.validate(&format!("{file} (--arm {a})"))?;
    }
    let plan = plan(&s, &file, &LaunchOptions::default())?;
    let bins = daemon_dir_with(&plan.binaries())?;
    let busy: Vec<String> = ipc_types::list_nodes()
        .into_iter()
        // A daemon of this arm makes it busy; an operator's tool on its channels (`armloop
        // ctl`, a monitor, the bench's collector, a test's observer) does not.
        .filter(|p| p.alive && p.arm() == s.arm_name)
        .filter(|p| !p.role().starts_with("armloop-") && !p.role().starts_with("test-"))
        .map(|p| format!("{} (pid {})", p.name, p.pid))
        .collect();
    if !busy.is_empty() {
        return Err(ToolError::ArmBusy {
            arm: s.arm_name.clone(),
            who: busy.join(", "),
        });
    }
    let _ = ipc_types::cleanup_dead_nodes();
    let out = req.out.clone().unwrap_or_else(|| default_dir(&s.arm_name));
    let dir = run_dir::create(Some(&out))?;
    let scenario_path = run_dir::write(&dir, "scenario.toml", &s.to_toml_string()?)?;
    let sc = scenario_path.display().to_string();
    let d = dir.display().to_string();
    let (plant, plant_args): (&'static str, Vec<&str>) = match plan.driver {
        Driver::PlantEmulator => (
            "plant-emulator",
            vec!["run", "--service", "--scenario", &sc, "--out", &d],
        ),
        Driver::HwDriver(_) => (
            "hw-driver",
            vec!["run", "--service", "--scenario", &sc, "--out", &d],
        ),
    };
    let controller_args = ["--service", "--scenario", &sc, "--out", &d];
    // As `armloop run`: the emulator brakes physically until the first command, so it starts
    // first; a limp Dynamixel arm is served by a controller that is already waiting.
    let (controller_pid, plant_pid) = if plan.driver == Driver::PlantEmulator {
        let p = detach(plant, &bins.join(plant), &plant_args, &dir)?;
        (
            detach(
                "controller",
                &bins.join("controller"),
                &controller_args,
                &dir,
            )?,
            p,
        )
    } else {
        let c = detach(
            "controller",
            &bins.join("controller"),
            &controller_args,
            &dir,
        )?;
        (c, detach(plant, &bins.join(plant), &plant_args, &dir)?)
    };
    // Up once the controller answers; a daemon that ended first is the failure.
    let deadline = Instant::now() + Duration::from_secs_f64(s.timing.start_timeout_s + 5.0);
    loop {
        if !alive(controller_pid) {
            return Err(service_error(&dir, "controller", controller_pid));
        }
        if !alive(plant_pid) {
            return Err(service_error(&dir, plant, plant_pid));
        }
        if ctl::request(&s.arm_name, "status", None, None).is_ok() {
            break;
        }
        if Instant::now() > deadline {
            return Err(ToolError::Service {
                what: format!("armloop up {}", s.arm_name),
                reason: format!(
                    "the controller (pid {controller_pid}) did not answer on {} in time; see {}",
                    ipc_types::control_service_name(&s.arm_name),
                    dir.join("controller.log").display()
                ),
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(Up {
        arm: s.arm_name.clone(),
        dir,
        controller_pid,
        plant_pid,
        plant,
    })
}

/// `runs/<UTC timestamp>-<arm>`, with a suffix if taken (two arms started within the same
/// second get folders of their own).
fn default_dir(arm: &str) -> PathBuf {
    let base = PathBuf::from("runs").join(format!("{}-{arm}", run_dir::utc_timestamp()));
    let mut dir = base.clone();
    let mut n = 1;
    while dir.exists() {
        dir = PathBuf::from(format!("{}-{n}", base.display()));
        n += 1;
    }
    dir
}

/// Starts `bin args` detached: stdin null, stdout and stderr into `<dir>/<name>.log`, its pid
/// into `<dir>/<name>.pid`.
fn detach(name: &str, bin: &Path, args: &[&str], dir: &Path) -> Result<u32, ToolError> {
    let spawn_err = |reason: String| ToolError::Spawn {
        name: name.to_string(),
        reason,
    };
    let log_path = dir.join(format!("{name}.log"));
    let log = std::fs::File::create(&log_path)
        .map_err(|e| spawn_err(format!("{}: {e}", log_path.display())))?;
    let log2 = log
        .try_clone()
        .map_err(|e| spawn_err(format!("{}: {e}", log_path.display())))?;
    let child = Command::new(bin)
        .args(args)
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2)
        .process_group(0)
        .spawn()
        .map_err(|e| spawn_err(format!("{}: {e}", bin.display())))?;
    let pid = child.id();
    run_dir::write(dir, &format!("{name}.pid"), &format!("{pid}\n"))?;
    Ok(pid)
}

/// True while process `pid` runs (a zombie, exited but not yet reaped, has ended).
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the parenthesised command name.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

fn service_error(dir: &Path, name: &str, pid: u32) -> ToolError {
    let log = dir.join(format!("{name}.log"));
    ToolError::Service {
        what: format!("{name} (pid {pid})"),
        reason: format!(
            "ended during start-up; {}: {}",
            log.display(),
            last_line(&log)
        ),
    }
}

/// The last non-empty line of a log (what a daemon said as it failed).
fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .map(str::to_string)
        })
        .unwrap_or_else(|| "(empty log)".to_string())
}

/// `armloop up`: prints what started; exit 1 on failure.
pub fn command(
    scenario: Option<PathBuf>,
    arm: Option<&str>,
    out: Option<PathBuf>,
) -> std::process::ExitCode {
    match up_arm(scenario, arm, out) {
        Ok(u) => {
            println!(
                "{} up: controller pid {}, {} pid {}, run folder {} (braked until `armloop ctl {} start ...` or `hold`)",
                u.arm,
                u.controller_pid,
                u.plant,
                u.plant_pid,
                u.dir.display(),
                u.arm
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop up: {e}");
            std::process::ExitCode::from(1)
        }
    }
}
