//! Issue 14's two hosts, made by the test itself: two network namespaces joined by a veth
//! pair (10.77.0.1 and 10.77.0.2, inside those namespaces only), each process of a "host" also
//! in a mount and UTS namespace of its own (`unshare -m -u`, a private tmpfs on `/dev/shm`
//! and `/tmp`, its own host name). So host B cannot reach host A's shared memory (its own
//! `armloop status` sees no arm) and the two publish under different names. Host A runs a
//! service-mode arm and `armloop bridge` at 100 Hz; host B runs `armloop status --zenoh`,
//! `armloop monitor --zenoh --once --json` and the Python subscriber, and sees the arm, its
//! state, its telemetry at the configured rate, and the event of a fault injected on A
//! (A's plant killed) within 1 s of the kill.
//!
//! Needs root (network and mount namespaces; ignored for a normal user), `ip` (installed from
//! Debian's iproute2 when missing), `unshare` and `nsenter`; every wait has a deadline and
//! every process is ended, and the namespaces removed, however the test ends.

use armloop_tests::service::output_text;
use armloop_tests::{bin, binaries, kill, scratch, serial, tolerant_of_host_stalls};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ARM: &str = "xh1";
const ADDR_A: &str = "10.77.0.1";
const ADDR_B: &str = "10.77.0.2";
const PORT: u16 = 7447;
/// The bridge's telemetry rate in this test (frames a second).
const RATE_HZ: f64 = 100.0;
/// Generous for a 2-vCPU host: zenoh's session set-up, the arm's start, Python's start.
const TIMEOUT: Duration = Duration::from_secs(60);
/// The bound from the kill of A's plant to its event on B.
const EVENT_WITHIN: Duration = Duration::from_secs(1);

/// Mounts the host's private tmpfs on /dev/shm and /tmp (sticky and world-writable, as the
/// iceoryx2 root's checks expect of a /tmp-like folder), sets its host name ($0), then runs
/// the body with the remaining arguments.
const PRELUDE: &str = "set -e
mount -t tmpfs -o mode=1777 armloop-shm /dev/shm
mount -t tmpfs -o mode=1777 armloop-tmp /tmp
hostname \"$0\"
";

fn sh(args: &[&str]) -> Output {
    Command::new(args[0])
        .args(&args[1..])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {args:?}: {e}"))
}

fn must(args: &[&str]) {
    let out = sh(args);
    assert!(out.status.success(), "{args:?}: {}", output_text(&out));
}

/// The two network namespaces and their veth pair; deleted when dropped.
struct Hosts {
    a: String,
    b: String,
    name_a: String,
    name_b: String,
}

impl Hosts {
    fn create() -> Self {
        let pid = std::process::id();
        let h = Self {
            a: format!("alh{pid}a"),
            b: format!("alh{pid}b"),
            name_a: format!("hosta-{pid}"),
            name_b: format!("hostb-{pid}"),
        };
        for ns in [&h.a, &h.b] {
            let _ = sh(&["ip", "netns", "del", ns]);
            must(&["ip", "netns", "add", ns]);
        }
        let (va, vb) = (format!("{}0", h.a), format!("{}0", h.b));
        must(&[
            "ip", "link", "add", &va, "netns", &h.a, "type", "veth", "peer", "name", &vb, "netns",
            &h.b,
        ]);
        for (ns, dev, addr) in [(&h.a, &va, ADDR_A), (&h.b, &vb, ADDR_B)] {
            must(&[
                "ip",
                "-n",
                ns,
                "addr",
                "add",
                &format!("{addr}/24"),
                "dev",
                dev,
            ]);
            must(&["ip", "-n", ns, "link", "set", dev, "up"]);
            must(&["ip", "-n", ns, "link", "set", "lo", "up"]);
        }
        h
    }

    /// `body` (a shell script) on the host of namespace `ns` named `name`, $1... = `args`.
    fn command(&self, ns: &str, name: &str, body: &str, args: &[&str]) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns, "unshare", "-m", "-u", "--", "sh", "-c"])
            .arg(format!("{PRELUDE}{body}"))
            .arg(name)
            .args(args)
            .env("ARMLOOP_BIN_DIR", binaries())
            // Each host's default iceoryx2 root, in its private /tmp.
            .env_remove(armloop_tests::IPC_ROOT_ENV);
        c
    }

    /// `armloop args...` on host B, ended after `within` if it has not ended by then.
    fn on_b(&self, args: &[&str], within: Duration) -> Output {
        let mut all = vec![bin("armloop").display().to_string()];
        all.extend(args.iter().map(|s| s.to_string()));
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        let child = self
            .command(&self.b, &self.name_b, "exec \"$@\"", &all)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("cannot start a command on host B");
        finish_within(child, within, &format!("armloop {args:?} on host B"))
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in [&self.a, &self.b] {
            let _ = sh(&["ip", "netns", "del", ns]);
        }
    }
}

/// Waits for `child`'s output; SIGKILLs it and panics after `within`.
fn finish_within(mut child: Child, within: Duration, what: &str) -> Output {
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => return child.wait_with_output().expect("output"),
            Ok(None) if start.elapsed() > within => {
                let _ = child.kill();
                let out = child.wait_with_output().expect("output");
                panic!(
                    "{what} did not end within {within:?}: {}",
                    output_text(&out)
                );
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("{what}: {e}"),
        }
    }
}

/// Host A: its arm and its bridge (the shell that started the arm became the bridge).
struct HostA {
    bridge: Child,
    run_dir: PathBuf,
}

impl HostA {
    /// Takes the arm down in A's namespaces (`nsenter` into the bridge's), then ends the
    /// bridge; SIGKILLs whatever the pid files still name.
    fn end(&mut self) -> Option<i32> {
        let pid = self.bridge.id().to_string();
        if let Ok(None) = self.bridge.try_wait() {
            let down = Command::new("nsenter")
                .args(["-t", &pid, "-m", "-u", "-n", "--"])
                .arg(bin("armloop"))
                .args(["down", ARM])
                .env("ARMLOOP_BIN_DIR", binaries())
                .env_remove(armloop_tests::IPC_ROOT_ENV)
                .output();
            if let Ok(o) = down {
                if !o.status.success() {
                    eprintln!("armloop down on host A: {}", output_text(&o));
                }
            }
        }
        for name in ["controller", "plant-emulator"] {
            if let Ok(p) = std::fs::read_to_string(self.run_dir.join(format!("{name}.pid"))) {
                if let Ok(p) = p.trim().parse::<u32>() {
                    kill(p, libc::SIGKILL);
                }
            }
        }
        kill(self.bridge.id(), libc::SIGTERM);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(s)) = self.bridge.try_wait() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.bridge.kill();
        let _ = self.bridge.wait();
        None
    }
}

impl Drop for HostA {
    fn drop(&mut self) {
        if let Ok(None) = self.bridge.try_wait() {
            self.end();
        }
    }
}

/// A process on host B ended when dropped.
struct OnB(Child);

impl Drop for OnB {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// The JSON lines of the subscriber's events file (a line being written is skipped).
fn parsed(text: &str) -> Vec<serde_json::Value> {
    text.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// Waits until `done` holds; panics with `what` and the logs after TIMEOUT.
fn wait_until(what: &str, logs: &[&Path], mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        if start.elapsed() > TIMEOUT {
            let said: Vec<String> = logs
                .iter()
                .map(|p| format!("{}:\n{}", p.display(), read(p)))
                .collect();
            panic!("{what} within {TIMEOUT:?}\n{}", said.join("\n"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
#[cfg_attr(
    not(armloop_root),
    ignore = "needs root: makes network, mount and UTS namespaces"
)]
fn host_b_sees_host_as_arm_its_telemetry_rate_and_a_fault_within_a_second() {
    let _serial = serial();
    // `ip` (iproute2) is not on every fresh machine; unshare and nsenter are util-linux's.
    armloop_testenv::apt::ensure("the two-host test's network namespaces", "iproute2", || {
        Command::new("ip")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let py = armloop_testenv::require_python();
    let dir = scratch("across_hosts");
    let hosts = Hosts::create();
    let endpoint = format!("tcp/{ADDR_A}:{PORT}");

    // Host A: the arm (service mode), then the bridge in the same namespaces.
    let scenario = dir.join("service.toml");
    let default = read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"));
    std::fs::write(&scenario, tolerant_of_host_stalls(&default, false)).expect("scenario");
    let run_dir = dir.join("run");
    let (up_log, bridge_log) = (dir.join("up.log"), dir.join("bridge.log"));
    let armloop = bin("armloop").display().to_string();
    let rate = format!("{RATE_HZ}");
    let a = hosts
        .command(
            &hosts.a,
            &hosts.name_a,
            "\"$1\" up --scenario \"$2\" --arm \"$3\" --out \"$4\" >\"$5\" 2>&1 || exit 3
exec \"$1\" bridge --listen \"$6\" --telemetry-hz \"$7\"",
            &[
                &armloop,
                scenario.to_str().unwrap(),
                ARM,
                run_dir.to_str().unwrap(),
                up_log.to_str().unwrap(),
                &endpoint,
                &rate,
            ],
        )
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&bridge_log).expect("bridge log"))
        .spawn()
        .expect("cannot start host A");
    let mut host_a = HostA {
        bridge: a,
        run_dir: run_dir.clone(),
    };
    let logs = [up_log.as_path(), bridge_log.as_path()];
    wait_until("host A's bridge did not bridge the arm", &logs, || {
        read(&bridge_log).contains(&format!("arm {ARM} bridged"))
    });
    assert!(
        host_a.bridge.try_wait().expect("wait").is_none(),
        "host A ended: {}",
        read(&up_log)
    );

    // Host B has its own shared memory: its local view finds no arm.
    let local = hosts.on_b(&["status"], TIMEOUT);
    let local_text = output_text(&local);
    assert!(
        !local_text.contains(ARM),
        "host B sees A's arm through shared memory: {local_text}"
    );

    // Host B through the bridge: the arm under A's host name, braked (service mode's start).
    let status = hosts.on_b(&["status", "--zenoh", &endpoint], TIMEOUT);
    let status_text = output_text(&status);
    assert!(status.status.success(), "status --zenoh: {status_text}");
    let id = format!("{}/{ARM}", hosts.name_a);
    assert!(status_text.contains(&id), "{id} not in: {status_text}");
    assert!(
        status_text.contains("state braked"),
        "no state in: {status_text}"
    );
    assert!(
        !status_text.contains(&hosts.name_b),
        "host B publishes nothing: {status_text}"
    );

    // Telemetry at the configured rate: a second's snapshot holds about RATE_HZ frames.
    let snap = hosts.on_b(
        &["monitor", "--zenoh", &endpoint, "--once", "--json"],
        TIMEOUT,
    );
    assert!(
        snap.status.success(),
        "monitor --once: {}",
        output_text(&snap)
    );
    let doc: serde_json::Value =
        serde_json::from_slice(&snap.stdout).expect("the snapshot is JSON");
    let arm = doc["arms"]
        .as_array()
        .and_then(|a| a.iter().find(|x| x["arm"] == ARM))
        .unwrap_or_else(|| panic!("{ARM} not in the snapshot: {doc}"));
    assert_eq!(arm["host"], hosts.name_a.as_str(), "{arm}");
    assert_eq!(arm["state"], "braked", "{arm}");
    let seen = arm["telemetry"]["seen"].as_f64().expect("telemetry.seen");
    let window = arm["latency"]["window_s"]
        .as_f64()
        .expect("latency.window_s");
    let hz = seen / window;
    // 100 Hz from a 1 kHz loop: every 10th frame; a host stall on either side may cost a few.
    assert!(
        (0.8 * RATE_HZ..=1.1 * RATE_HZ).contains(&hz),
        "{seen} frames in {window} s is {hz:.1} Hz, not {RATE_HZ} Hz: {arm}"
    );
    assert!(
        arm["telemetry"]["not_sent"].as_u64().is_some_and(|n| n > 0),
        "the decimation's frames not sent are reported: {arm}"
    );

    // The fault on A (its plant killed) reaches B as an event within EVENT_WITHIN.
    let events = dir.join("events-on-b.jsonl");
    let sub_log = dir.join("subscriber.log");
    let py_cmd = [
        py.to_str().unwrap(),
        armloop_tests::workspace_root()
            .join("tools/zenoh_subscriber.py")
            .to_str()
            .unwrap(),
        "--connect",
        &endpoint,
        "--arm",
        ARM,
        "--host",
        &hosts.name_a,
        "--telemetry",
        "/dev/null",
        "--events",
        events.to_str().unwrap(),
    ]
    .map(str::to_string);
    let py_args: Vec<&str> = py_cmd.iter().map(String::as_str).collect();
    let _sub = OnB(hosts
        .command(&hosts.b, &hosts.name_b, "exec \"$@\"", &py_args)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&sub_log).expect("log"))
        .spawn()
        .expect("cannot start the subscriber on host B"));
    // The subscriber is connected once the state events of a hold reach it.
    let ctl = |req: &str| {
        Command::new("nsenter")
            .args([
                "-t",
                &host_a.bridge.id().to_string(),
                "-m",
                "-u",
                "-n",
                "--",
            ])
            .arg(bin("armloop"))
            .args(["ctl", ARM, req])
            .env("ARMLOOP_BIN_DIR", binaries())
            // Host A's default root, as its arm's (`Hosts::command`).
            .env_remove(armloop_tests::IPC_ROOT_ENV)
            .output()
            .expect("nsenter")
    };
    let logs = [bridge_log.as_path(), sub_log.as_path()];
    let events_text = || read(&events);
    let mut asked = Instant::now() - Duration::from_secs(10);
    wait_until("host B's subscriber saw no event of a hold", &logs, || {
        if asked.elapsed() > Duration::from_secs(3) {
            // hold, then stop and rearm would change the state: hold is repeatable.
            let o = ctl("hold");
            assert!(o.status.success(), "ctl hold on A: {}", output_text(&o));
            asked = Instant::now();
        }
        parsed(&events_text()).iter().any(|e| e["kind"] == "hold")
    });
    let before = parsed(&events_text()).len();
    let plant: u32 = read(&run_dir.join("plant-emulator.pid"))
        .trim()
        .parse()
        .expect("plant-emulator.pid");
    let killed = Instant::now();
    kill(plant, libc::SIGKILL);
    // The controller's own fault event (a dead plant is a stale sensor) or its state change.
    let fault_seen = || {
        parsed(&events_text()).into_iter().skip(before).find(|e| {
            e["kind"] == "sensor_stale"
                || (e["kind"] == "state"
                    && e["reason"]
                        .as_str()
                        .is_some_and(|r| r.contains("sensor_stale")))
        })
    };
    let mut seen_at = None;
    while killed.elapsed() < TIMEOUT {
        if let Some(e) = fault_seen() {
            seen_at = Some((killed.elapsed(), e));
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let (after, event) =
        seen_at.unwrap_or_else(|| panic!("no fault event on B: {}", events_text()));
    eprintln!("host B saw `{event}` {after:?} after A's plant was killed");
    assert_eq!(event["host"], hosts.name_a.as_str(), "{event}");
    assert!(
        after <= EVENT_WITHIN,
        "the fault's event reached host B after {after:?}, not within {EVENT_WITHIN:?}: {event}"
    );

    let code = host_a.end();
    assert_eq!(
        code,
        Some(0),
        "A's bridge did not end cleanly: {}",
        read(&bridge_log)
    );
}
