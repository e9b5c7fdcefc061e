//! Helpers for the integration tests in `tests/tests/`: build and locate the real binaries,
//! run the tests one at a time (they share the host's two CPUs), give each test its own
//! iceoryx2 root (`ARMLOOP_IPC_ROOT`, so that tests never meet each other or a running arm),
//! scratch folders and JSON reading.

use std::fs::File;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use armloop_testenv::target_dir;

pub mod exit_witness;
pub mod service;
pub mod stall_witness;
pub use armloop_testenv::workspace_root;

/// Builds the workspace's binaries (`armloop`, `controller`, `plant-emulator`, `hw-driver`) in
/// release mode once per test process and returns the folder holding them. Release, because
/// these tests run the real-time loops. `--workspace --bins --tests` resolves the same features
/// as the README's `cargo test --workspace --release` (dev-dependencies' features included),
/// so under that command this build finds everything fresh; a narrower `-p` build resolved
/// fewer features and compiled the workspace's crates a second time, once per CI run and
/// after every source change.
pub fn binaries() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut build = Command::new(cargo);
        // The variables cargo sets for a test process are not the outer build's: build
        // scripts watch some of them (ring's `rerun-if-env-changed` names CARGO_MANIFEST_DIR,
        // CARGO_PKG_NAME, OUT_DIR, ...), so passed on they made this build rerun ring's and
        // recompile everything above it (zenoh, the workspace, every test binary) once per
        // test run, and the next outer build do it again.
        for (name, _) in std::env::vars_os() {
            let n = name.to_string_lossy();
            if TEST_RUN_VARS.contains(&n.as_ref())
                || TEST_RUN_PREFIXES.iter().any(|p| n.starts_with(p))
            {
                build.env_remove(&name);
            }
        }
        let status = build
            .current_dir(workspace_root())
            .args([
                "build",
                "--release",
                "--quiet",
                "--workspace",
                "--bins",
                "--tests",
            ])
            .status()
            .expect("cannot run cargo to build the binaries");
        assert!(status.success(), "building the binaries failed: {status}");
        target_dir().join("release")
    })
}

/// Variables cargo sets for the test process it runs (the Cargo Book, "Environment variables
/// Cargo sets for crates" and "... for build scripts"), removed from the nested build's
/// environment so that it is the one an outer `cargo build` or `cargo test` sees.
const TEST_RUN_VARS: [&str; 8] = [
    "CARGO_MANIFEST_DIR",
    "CARGO_MANIFEST_PATH",
    "CARGO_MANIFEST_LINKS",
    "CARGO_CRATE_NAME",
    "CARGO_BIN_NAME",
    "CARGO_PRIMARY_PACKAGE",
    "CARGO_TARGET_TMPDIR",
    "OUT_DIR",
];
const TEST_RUN_PREFIXES: [&str; 3] = ["CARGO_PKG_", "CARGO_CFG_", "CARGO_BIN_EXE_"];

/// Path of one built binary.
pub fn bin(name: &str) -> PathBuf {
    binaries().join(name)
}

/// Holds an exclusive lock so that tests that start daemons run one at a time, across test
/// threads and test processes (cargo test, nextest) alike.
pub struct Serial(#[allow(dead_code)] File);

/// Takes the integration-test lock (blocks until the previous test released it), then points
/// this test process's `ARMLOOP_IPC_ROOT` at a fresh private root named after the test (the
/// libtest thread's name), so that every daemon and tool the test starts inherits it.
pub fn serial() -> Serial {
    let path = target_dir().join("armloop-integration.lock");
    let _ = std::fs::create_dir_all(target_dir());
    let f = File::create(&path).expect("cannot create the test lock file");
    // SAFETY: flock on a file descriptor we own; released when the file is closed.
    let rc = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) };
    assert_eq!(rc, 0, "flock failed");
    let test = std::thread::current().name().unwrap_or("main").to_string();
    let root = private_ipc_root(&format!("{}:{test}", workspace_root().display()));
    // The other test threads of this process wait in `serial` (the lock above) or start no
    // daemon, so none reads the variable while it changes.
    std::env::set_var(IPC_ROOT_ENV, &root);
    Serial(f)
}

/// The environment variable every armloop process reads its iceoryx2 root from.
pub const IPC_ROOT_ENV: &str = "ARMLOOP_IPC_ROOT";

/// Where the tests' private iceoryx2 roots live: short, because iceoryx2 puts unix sockets
/// into the root and their paths must fit 108 bytes.
pub const PRIVATE_ROOTS: &str = "/tmp/armloop-t";

/// A fresh (absent) private iceoryx2 root for `key`: `/tmp/armloop-t/<hash>/`, whose parent
/// exists (root-or-own, mode 0755). A previous root of the same key is removed, with its
/// shared-memory segments.
pub fn private_ipc_root(key: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::create_dir_all(PRIVATE_ROOTS);
    let _ = std::fs::set_permissions(PRIVATE_ROOTS, std::fs::Permissions::from_mode(0o755));
    let root = Path::new(PRIVATE_ROOTS).join(format!("{:08x}", fnv32(key)));
    remove_ipc_root(&root);
    root
}

/// FNV-1a, 32 bit: a short stable name (not a security measure).
fn fnv32(s: &str) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for b in s.bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h
}

/// Removes an iceoryx2 root and the shared-memory segments iceoryx2 made for it.
pub fn remove_ipc_root(root: &Path) {
    let _ = std::fs::remove_dir_all(root);
    let prefix = ipc_types::ipc_prefix(&format!("{}/", root.display()));
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// A fresh, empty scratch folder under the target dir, named after the test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = target_dir().join("armloop-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("cannot create the scratch folder");
    dir
}

/// Runs `armloop` with `args` and returns its output.
pub fn armloop(args: &[&str]) -> Output {
    Command::new(bin("armloop"))
        .args(args)
        .env("ARMLOOP_BIN_DIR", binaries())
        .output()
        .expect("cannot start armloop")
}

/// Reads a JSON file.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// A number at a JSON path like `tracking.rms_error_m`.
pub fn num(v: &serde_json::Value, path: &str) -> f64 {
    let mut cur = v;
    for key in path.split('.') {
        let next = match key.parse::<usize>() {
            Ok(i) if cur.is_array() => cur.get(i),
            _ => cur.get(key),
        };
        cur = next.unwrap_or_else(|| panic!("summary has no `{path}` (missing `{key}`)"));
    }
    cur.as_f64()
        .unwrap_or_else(|| panic!("`{path}` is not a number: {cur}"))
}

/// The built-in default scenario with `arm_name` replaced, written into `dir`.
pub fn default_scenario_with_arm(dir: &Path, arm: &str) -> PathBuf {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/default.toml"))
        .expect("cannot read scenarios/default.toml");
    let text = text.replacen("arm_name = \"arm0\"", &format!("arm_name = \"{arm}\""), 1);
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).expect("cannot write the scenario");
    path
}

/// Writes the default scenario, made [`tolerant_of_host_stalls`] and then edited (each `(from,
/// to)` replaced once, every `from` required), to `dir/<name>.toml` and returns its path.
pub fn default_tolerant_scenario(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = tolerant_of_host_stalls(
        &std::fs::read_to_string(workspace_root().join("scenarios/default.toml"))
            .expect("cannot read scenarios/default.toml"),
        false,
    );
    for (from, to) in edits {
        assert!(
            text.contains(from),
            "scenarios/default.toml has no `{from}`"
        );
        text = text.replacen(from, to, 1);
    }
    let scenario = dir.join(format!("{name}.toml"));
    std::fs::write(&scenario, text).expect("cannot write the scenario");
    scenario
}

/// Runs [`default_tolerant_scenario`] with `armloop run --duration duration_s` into
/// `dir/<name>/` (its scenario beside it as `dir/<name>.toml`); asserts the run succeeded and
/// returns its run folder.
pub fn run_default_tolerant(
    dir: &Path,
    name: &str,
    edits: &[(&str, &str)],
    duration_s: u32,
) -> PathBuf {
    let scenario = default_tolerant_scenario(dir, name, edits);
    let run = dir.join(name);
    let out = armloop(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--duration",
        &duration_s.to_string(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "armloop run ({name}) failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    run
}

/// Edits a copy of the default scenario so that the test host's stalls cannot end the run with a
/// fault of their own, and a fault-injection test sees only the fault it injects: the sensor
/// stale limit 1 s, the command timeout 1 s (unless `keep_command_timeout`, for a test of that
/// timeout), no tracking limit to speak of (1 m) and a deadline watchdog that latches only on
/// 1 s late in a row or 0.999 s in its 1 s window. On bad minutes the hypervisor stops one vCPU
/// for up to ~100 ms (README, Timing), which trips the 50 ms defaults (a correct fault for an
/// arm) and the 20 mm tracking limit. A peer's
/// death is still seen at once (pidfd), and the injected faults latch as they would by default.
pub fn tolerant_of_host_stalls(text: &str, keep_command_timeout: bool) -> String {
    let mut edits = vec![
        ("[safety]\n", "[safety]\nsensor_stale_s = 1.0\n"),
        ("tracking_error_max_m = 0.02", "tracking_error_max_m = 1.0"),
        ("max_late_s = 0.05 ", "max_late_s = 1.0 "),
        (
            "max_late_in_window_s = 0.25 ",
            "max_late_in_window_s = 0.999 ",
        ),
    ];
    if !keep_command_timeout {
        edits.push(("[plant]\n", "[plant]\ncommand_timeout_s = 1.0\n"));
    }
    let mut out = text.to_string();
    for (from, to) in edits {
        assert!(
            out.contains(from),
            "scenarios/default.toml changed: `{}` not found",
            from.trim()
        );
        out = out.replacen(from, to, 1);
    }
    out
}

/// Edits a shipped XM430 scenario (`scenarios/xm430-ellipse-*.toml`) so that this VM's host
/// stalls cannot end a run with a watchdog fault of their own: after a stall the stiff
/// computed-torque law (w_n = 100 rad/s) answers stale data with a torque spike, which the
/// shipped limits rightly stop (seen here: 2.4 N m against tau_max 1.78 N m; 4.15 rad/s
/// against the driver's 4 rad/s fence). So: sensor stale 1 s, lateness 1 s, the controller's
/// joint speed and torque limits 50, tracking limit 1 m, the driver's speed fence 8 rad/s. The
/// drive still clamps every command to its current limit.
pub fn xm430_tolerant_of_host_stalls(text: &str) -> String {
    let mut out = text.to_string();
    for (from, to) in [
        ("[safety]\n", "[safety]\nsensor_stale_s = 1.0\n"),
        ("max_late_s = 0.05", "max_late_s = 1.0"),
        (
            "max_late_in_window_s = 0.25",
            "max_late_in_window_s = 0.999",
        ),
        ("dq_max = [3.5, 3.5]", "dq_max = [50.0, 50.0]"),
        ("tau_max = [1.78, 1.78]", "tau_max = [50.0, 50.0]"),
        ("tracking_error_max_m = 0.02", "tracking_error_max_m = 1.0"),
    ] {
        assert!(
            out.contains(from),
            "the XM430 scenario changed: `{}` not found",
            from.trim()
        );
        out = out.replacen(from, to, 1);
    }
    // Both joints' fences of [[hardware.joint]].
    assert_eq!(
        out.matches("\ndq_max = 4.0").count(),
        2,
        "the XM430 scenario's fence changed"
    );
    out.replace("\ndq_max = 4.0", "\ndq_max = 8.0")
}

/// Evidence in a run's `summary.json` that the host stopped one of the daemons for 20 ms or
/// more (its own wake-up latency), as a sentence; `None` if neither side saw such a stall. The
/// rule is the launcher's own (`tools::summary::host_stall`).
pub fn host_stall(summary: &serde_json::Value) -> Option<String> {
    tools::summary::host_stall(
        num(summary, "timing.wakeup_latency_us.max"),
        num(summary, "timing.plant_tick_latency_us.max"),
    )
}

/// CLOCK_MONOTONIC now (ns), the clock every event's `t_ns` is on.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Live children of `pid` as (comm, pid), from /proc.
pub fn children(pid: u32) -> Vec<(String, u32)> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in entries.flatten() {
        let Some(child) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let stat = std::fs::read_to_string(e.path().join("stat")).unwrap_or_default();
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let mut rest = stat[close + 2..].split_whitespace();
        let state = rest.next().unwrap_or("");
        let ppid: u32 = rest.next().and_then(|s| s.parse().ok()).unwrap_or(0);
        if ppid == pid && state != "Z" {
            out.push((stat[open + 1..close].to_string(), child));
        }
    }
    out
}

/// Waits until `parent` has a live child named `name` that has run for a while; its pid.
pub fn wait_for_child(parent: u32, name: &str, timeout: std::time::Duration) -> u32 {
    let start = std::time::Instant::now();
    while start.elapsed() < timeout {
        if let Some((_, pid)) = children(parent).into_iter().find(|(n, _)| n == name) {
            return pid;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("no child `{name}` of {parent} within {timeout:?}");
}

/// Sends `sig` to `pid`.
pub fn kill(pid: u32, sig: libc::c_int) {
    // SAFETY: kill(2) on a pid the test started (through armloop).
    unsafe {
        libc::kill(pid as libc::pid_t, sig);
    }
}

/// The events of a report (`safety.events` or `driver.events`) as (t_ns, kind, reason).
pub fn events(report: &serde_json::Value, path: &str) -> Vec<(u64, String, String)> {
    let mut cur = report;
    for k in path.split('.') {
        cur = &cur[k];
    }
    cur.as_array()
        .map(|a| {
            a.iter()
                .map(|e| {
                    (
                        e["t_ns"].as_u64().unwrap_or(0),
                        e["kind"].as_str().unwrap_or("").to_string(),
                        e["reason"].as_str().unwrap_or("").to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The real plant daemon serving `scenario`, its report in `out`, with `extra` arguments
/// (e.g. a hidden injection flag); its stderr is discarded.
pub fn plant_daemon(scenario: &str, out: &str, extra: &[&str]) -> Daemon {
    Daemon(
        Command::new(bin("plant-emulator"))
            .args(["run", "--scenario", scenario, "--out", out])
            .args(extra)
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("cannot start plant-emulator"),
    )
}

/// A daemon started by a test: SIGTERMed (then SIGKILLed) and reaped when dropped, so that a
/// failing test leaves no process behind to disturb the next one.
pub struct Daemon(pub std::process::Child);

impl Daemon {
    /// Its pid.
    pub fn id(&self) -> u32 {
        self.0.id()
    }

    /// SIGTERM, wait up to 5 s, SIGKILL if needed; returns the exit code.
    pub fn stop(&mut self) -> Option<i32> {
        kill(self.0.id(), libc::SIGTERM);
        let start = std::time::Instant::now();
        loop {
            if let Ok(Some(st)) = self.0.try_wait() {
                return st.code();
            }
            if start.elapsed() > std::time::Duration::from_secs(5) {
                kill(self.0.id(), libc::SIGKILL);
                return self.0.wait().ok().and_then(|s| s.code());
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            self.stop();
        }
    }
}

/// `plant-emulator run` of `scenario` into `out` (not yet started; stderr piped).
pub fn plant_command(scenario: &Path, out: &Path) -> Command {
    std::fs::create_dir_all(out).expect("cannot create the plant's out folder");
    let mut c = Command::new(bin("plant-emulator"));
    c.arg("run")
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    c
}

/// `controller` of `scenario` into `out` (not yet started; stderr piped).
pub fn controller_command(scenario: &Path, out: &Path) -> Command {
    std::fs::create_dir_all(out).expect("cannot create the controller's out folder");
    let mut c = Command::new(bin("controller"));
    c.arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    c
}

/// Starts `cmd` and expects it to refuse to start: `Ok(stderr)` if it exited non-zero within
/// `within`; `Err(what happened)` if it exited 0 or was still running (then it is killed).
pub fn refused_at_start(mut cmd: Command, within: std::time::Duration) -> Result<String, String> {
    use std::io::Read;
    let mut child = cmd.spawn().expect("cannot start the daemon");
    let start = std::time::Instant::now();
    let status = loop {
        if let Ok(Some(st)) = child.try_wait() {
            break Some(st);
        }
        if start.elapsed() > within {
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    if status.is_none() {
        kill(child.id(), libc::SIGTERM);
        std::thread::sleep(std::time::Duration::from_millis(500));
        kill(child.id(), libc::SIGKILL);
        let _ = child.wait();
    }
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut stderr);
    }
    match status {
        Some(st) if !st.success() => Ok(stderr),
        Some(st) => Err(format!("it exited with {st}; stderr:\n{stderr}")),
        None => Err(format!(
            "it was still running after {within:?} (it started); stderr:\n{stderr}"
        )),
    }
}

/// The iceoryx2 configuration armloop's processes use (the current root), for a test's own ports.
pub fn armloop_ipc_config() -> ipc_types::iceoryx2::config::Config {
    ipc_types::armloop_config().expect("the test's iceoryx2 root setting is usable")
}

/// The file-name prefix of iceoryx2's files for `root` (with its trailing `/`).
pub fn ipc_prefix_of(root: &str) -> String {
    ipc_types::ipc_prefix(root)
}
