//! `armloop run`: checks the scenario, prepares the run folder, cleans dead iceoryx2 nodes,
//! starts plant-emulator then controller as two child processes, forwards SIGINT/SIGTERM,
//! reaps both, and merges their reports into `summary.json`.
//!
//! Signals (finding 11): each daemon runs in a process group of its own, so a Ctrl-C at the
//! terminal (SIGINT to the foreground group) reaches only the launcher, which stops the
//! controller first (it brakes the arm and writes its report while the plant still serves)
//! and the plant once the controller is gone. Each daemon also asks the kernel for SIGTERM
//! when the launcher dies (`PR_SET_PDEATHSIG`), so a launcher killed with SIGKILL takes them
//! down. Then both get SIGTERM at once and "controller first" cannot hold; that is safe: the
//! plant's SIGTERM path safe-stops (brakes) its hardware whatever the controller still sends,
//! and the controller, itself stopping, does not count the plant's end as a fault.
//! PR_SET_PDEATHSIG fires when the launcher's *thread* that spawned the daemons ends; `run`
//! spawns and supervises on one thread and returns only after both were reaped.

use crate::daemons::daemon_dir;
use crate::error::ToolError;
use crate::run_dir;
use crate::summary::{self, ProcessInfo, Summary};
use controller::ControllerReport;
use plant_emulator::report::PlantReport;
use scenarios::Scenario;
use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// What `armloop run` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    pub scenario: Option<PathBuf>,
    pub duration_s: Option<f64>,
    pub out: Option<PathBuf>,
}

/// The outcome of a run.
#[derive(Debug)]
pub struct RunOutcome {
    pub dir: PathBuf,
    pub summary: Option<Summary>,
    pub ok: bool,
    pub failure: Option<String>,
}

/// Loads the scenario the request names (or the built-in default), applies `--duration`, and
/// checks everything the daemons would check, so that a bad scenario starts nothing.
pub fn resolve_scenario(req: &RunRequest) -> Result<(Scenario, String), ToolError> {
    let (mut s, file) = match &req.scenario {
        Some(p) => (Scenario::load(p)?, p.display().to_string()),
        None => (
            Scenario::builtin(scenarios::DEFAULT_SCENARIO)?,
            format!("builtin:{}", scenarios::DEFAULT_SCENARIO),
        ),
    };
    if let Some(d) = req.duration_s {
        s.timing.duration_s = Some(d);
    }
    s.validate(&file)?;
    plant_emulator::registry::validate(&s, &file)?;
    controller::runtime::check_scenario(&s, &file)?;
    Ok((s, file))
}

fn spawn(bin: &Path, args: &[&str], log: &Path) -> Result<Child, ToolError> {
    let name = bin
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let log_file = std::fs::File::create(log).map_err(|e| ToolError::File {
        file: log.display().to_string(),
        reason: e.to_string(),
    })?;
    let launcher = std::process::id() as libc::pid_t;
    let mut cmd = Command::new(bin);
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(log_file))
        // Its own process group: a terminal's Ctrl-C reaches the launcher only.
        .process_group(0);
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid, kill).
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGTERM as libc::c_ulong,
                0,
                0,
                0,
            ) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            // The launcher may have died between fork and prctl: then no signal would come,
            // so do not start at all (SIGTERM to ourselves would only meet the launcher's
            // inherited handler here, before exec).
            if libc::getppid() != launcher {
                return Err(std::io::Error::other(
                    "the launcher died while starting a daemon",
                ));
            }
            Ok(())
        });
    }
    cmd.spawn().map_err(|e| ToolError::Spawn {
        name,
        reason: e.to_string(),
    })
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) on our own child's pid; a child already reaped makes it a no-op error.
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// Waits up to `timeout` for `child`, then SIGKILLs it. Always reaps it.
fn reap(child: &mut Child, timeout: Duration) -> Option<ExitStatus> {
    let start = Instant::now();
    loop {
        if let Ok(Some(st)) = child.try_wait() {
            return Some(st);
        }
        if start.elapsed() > timeout {
            signal(child, libc::SIGKILL);
            return child.wait().ok();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn exit_code(st: Option<ExitStatus>) -> Option<i32> {
    use std::os::unix::process::ExitStatusExt;
    st.and_then(|s| s.code().or_else(|| s.signal().map(|sig| 128 + sig)))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(12)..].join("\n")
}

/// Runs the scenario through the two daemons.
pub fn run(req: &RunRequest) -> Result<RunOutcome, ToolError> {
    let (scenario, _file) = resolve_scenario(req)?;
    let bins = daemon_dir()?;
    let stop = armloop_rt::install_termination_flag()?;

    // A live controller or plant for this arm would be refused by iceoryx2 anyway; say who it is.
    let busy: Vec<String> = ipc_types::list_nodes()
        .into_iter()
        .filter(|p| p.alive && p.arm() == scenario.arm_name)
        .map(|p| format!("{} (pid {})", p.name, p.pid))
        .collect();
    let (cleaned, _) = ipc_types::cleanup_dead_nodes();
    if !busy.is_empty() {
        return Err(ToolError::ArmBusy {
            arm: scenario.arm_name.clone(),
            who: busy.join(", "),
        });
    }

    let dir = run_dir::create(req.out.as_deref())?;
    let scenario_text = scenario.to_toml_string()?;
    let scenario_path = run_dir::write(&dir, "scenario.toml", &scenario_text)?;
    let scenario_arg = scenario_path.display().to_string();
    let dir_arg = dir.display().to_string();
    if cleaned > 0 {
        eprintln!("armloop: cleaned the resources of {cleaned} dead iceoryx2 node(s)");
    }

    let plant_log = dir.join("plant-emulator.log");
    let controller_log = dir.join("controller.log");
    let mut plant = spawn(
        &bins.join("plant-emulator"),
        &["run", "--scenario", &scenario_arg, "--out", &dir_arg],
        &plant_log,
    )?;
    let mut ctl = match spawn(
        &bins.join("controller"),
        &["--scenario", &scenario_arg, "--out", &dir_arg],
        &controller_log,
    ) {
        Ok(c) => c,
        Err(e) => {
            signal(&plant, libc::SIGTERM);
            reap(&mut plant, Duration::from_secs(5));
            return Err(e);
        }
    };

    // Supervise: forward signals; the run ends when the controller ends.
    let mut forwarded = false;
    let mut forwarded_at: Option<Instant> = None;
    let mut plant_status: Option<ExitStatus> = None;
    let ctl_status = loop {
        if stop.is_raised() && !forwarded {
            // The controller first: it brakes the arm and writes its report while the plant
            // still serves; the plant is stopped once the controller is gone (below).
            forwarded = true;
            forwarded_at = Some(Instant::now());
            signal(&ctl, libc::SIGTERM);
        }
        if forwarded_at.is_some_and(|t| t.elapsed() > Duration::from_secs(5)) {
            // A controller that does not end within 5 s of SIGTERM is killed; the plant's
            // command timeout brakes the arm.
            signal(&ctl, libc::SIGKILL);
        }
        if let Ok(Some(st)) = ctl.try_wait() {
            break Some(st);
        }
        if plant_status.is_none() {
            if let Ok(Some(st)) = plant.try_wait() {
                // The plant died under a running controller: its watchdog will fault shortly.
                plant_status = Some(st);
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    if plant_status.is_none() {
        // Controller first, whichever way it ended: let the plant's own watchdog latch its
        // brake on the controller's exit and record it (its pidfd sees the exit at once)
        // before it is asked to stop, so the plant's report shows the order.
        std::thread::sleep(Duration::from_millis(100));
        signal(&plant, libc::SIGTERM);
        plant_status = reap(&mut plant, Duration::from_secs(5));
    }

    let creport: Option<ControllerReport> = read_json(&dir.join("controller-report.json"));
    let preport: Option<PlantReport> = read_json(&dir.join("plant-report.json"));
    let mut processes = BTreeMap::new();
    processes.insert(
        "controller".to_string(),
        ProcessInfo {
            pid: Some(ctl.id()),
            exit_code: exit_code(ctl_status),
        },
    );
    processes.insert(
        "plant-emulator".to_string(),
        ProcessInfo {
            pid: Some(plant.id()),
            exit_code: exit_code(plant_status),
        },
    );

    let ctl_ok = ctl_status.map(|s| s.success()).unwrap_or(false);
    let plant_ok = plant_status.map(|s| s.success()).unwrap_or(false);
    let mut failure = None;
    if !ctl_ok {
        failure = Some(format!(
            "controller exited with {:?}; its log ({}):\n{}",
            exit_code(ctl_status),
            controller_log.display(),
            log_tail(&controller_log)
        ));
    } else if !plant_ok {
        failure = Some(format!(
            "plant-emulator exited with {:?}; its log ({}):\n{}",
            exit_code(plant_status),
            plant_log.display(),
            log_tail(&plant_log)
        ));
    } else if forwarded {
        failure = Some("interrupted by a signal".to_string());
    } else if let Some(c) = creport.as_ref().filter(|c| c.end_reason != "completed") {
        failure = Some(format!(
            "the controller ended before the run completed ({}) after {} cycles",
            c.end_reason, c.cycles
        ));
    }

    let summary = creport.map(|c| summary::build(&c, preport.as_ref(), "hil", processes));
    if let Some(s) = &summary {
        let text = serde_json::to_string_pretty(s).map_err(|e| ToolError::File {
            file: "summary.json".to_string(),
            reason: e.to_string(),
        })?;
        run_dir::write(&dir, "summary.json", &text)?;
        // The latency plots of `armloop report` (issue 6); a failure here only warns.
        if let Err(e) = crate::report::build(&dir) {
            eprintln!("armloop: no timing plots for {}: {e}", dir.display());
        }
    }
    Ok(RunOutcome {
        dir,
        ok: failure.is_none() && summary.is_some(),
        summary,
        failure,
    })
}
