//! Issue 14's first "Must show": two hosts made by this test, a service-mode arm and
//! `armloop bridge` on host A, and on host B `armloop status --zenoh` and `armloop monitor
//! --zenoh --once --json`, which see the arm, its state, its telemetry at the bridge's
//! configured rate, and the event of a fault injected on A (A's plant killed) within 1 s.
//!
//! A "host" is a network namespace (the two joined by a veth pair, addresses that exist only
//! inside them) whose processes also share a mount and a UTS namespace of their own: a
//! private tmpfs on /dev/shm and /tmp (so B cannot reach A's iceoryx2 files or shared memory,
//! which `armloop status` on B shows) and its own host name (so the bridge publishes under
//! A's). One long-lived `sleep` holds each host's namespaces; every command on a host is
//! `nsenter` into them. The namespaces are named after this process and torn down however
//! the test ends (the guard's `Drop`, panics included).
//!
//! Timing: both hosts share the machine's CLOCK_MONOTONIC (no time namespace), so the
//! event's `t_s` (A's controller), the monitor's `received_t_s` (B's monitor, when its
//! subscriber's callback ran) and the test's own clock before the kill are on one clock.

use armloop_tests::{binaries, monotonic_ns, scratch, serial, tolerant_of_host_stalls};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ARM: &str = "zb1";
/// The bridge's telemetry rate in this test (not the default 100 Hz, to show the rate is the
/// configured one); the loop runs at 1 kHz.
const RATE_HZ: f64 = 50.0;
const LOOP_HZ: f64 = 1000.0;
const ADDR_A: &str = "10.77.0.1";
const ADDR_B: &str = "10.77.0.2";
/// The bound from the kill on A to the event on B.
const EVENT_WITHIN_S: f64 = 1.0;
/// Generous waits for things that take milliseconds (this VM stalls for tens of ms).
const WAIT: Duration = Duration::from_secs(20);

fn run(cmd: &mut Command) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn ip(args: &[&str]) {
    run(Command::new("ip").args(args));
}

/// The two network namespaces and the veth pair: removed when dropped (dropped last).
struct Net {
    netns: Vec<String>,
    veth: String,
}

impl Drop for Net {
    fn drop(&mut self) {
        for ns in &self.netns {
            // Whatever still runs in the namespace is this test's.
            if let Ok(out) = Command::new("ip").args(["netns", "pids", ns]).output() {
                for pid in String::from_utf8_lossy(&out.stdout).split_whitespace() {
                    if let Ok(pid) = pid.parse::<u32>() {
                        armloop_tests::kill(pid, libc::SIGKILL);
                    }
                }
            }
            // Deleting a namespace removes the veth end inside it, and with it the pair.
            let _ = Command::new("ip").args(["netns", "del", ns]).status();
        }
        // A pair not yet moved into the namespaces.
        let _ = Command::new("ip")
            .args(["link", "del", &self.veth])
            .stderr(Stdio::null())
            .status();
    }
}

/// One host: the `sleep` that holds its network, mount and UTS namespaces (killed when
/// dropped; the mount namespace and its tmpfs go with its last process).
struct Host {
    name: String,
    holder: Child,
}

impl Drop for Host {
    fn drop(&mut self) {
        let _ = self.holder.kill();
        let _ = self.holder.wait();
    }
}

impl Host {
    /// Enters the network namespace, then a new mount and UTS namespace with private tmpfs
    /// on /dev/shm and /tmp and the host name `name`; returns once that is done.
    fn start(netns: &str, name: &str) -> Self {
        let script = format!(
            "mount -t tmpfs -o mode=1777 armloop-{name}-shm /dev/shm && \
             mount -t tmpfs -o mode=1777 armloop-{name}-tmp /tmp && \
             hostname {name} && echo ready && exec sleep 100000"
        );
        let holder = Command::new("ip")
            .args([
                "netns",
                "exec",
                netns,
                "unshare",
                "-m",
                "-u",
                "--propagation",
                "private",
            ])
            .args(["sh", "-c", &script])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("cannot start a host's namespace holder");
        let mut host = Self {
            name: name.to_string(),
            holder,
        };
        let mut line = String::new();
        BufReader::new(host.holder.stdout.take().expect("stdout"))
            .read_line(&mut line)
            .expect("read the holder's line");
        if line.trim() != "ready" {
            let mut err = String::new();
            let _ = host
                .holder
                .stderr
                .take()
                .map(|mut e| e.read_to_string(&mut err));
            panic!("host {name} could not be set up: {line}{err}");
        }
        host
    }

    /// A command run on this host (in its namespaces), with the armloop binaries' folder.
    fn cmd(&self, program: &Path) -> Command {
        let mut c = Command::new("nsenter");
        c.args(["-t", &self.holder.id().to_string(), "-m", "-u", "-n", "--"])
            .arg(program)
            .env("ARMLOOP_BIN_DIR", binaries())
            // The default root, /tmp/armloop-ipc/, in this host's private /tmp.
            .env_remove("ARMLOOP_IPC_ROOT");
        c
    }

    fn armloop(&self, args: &[&str]) -> Output {
        self.cmd(&binaries().join("armloop"))
            .args(args)
            .output()
            .expect("cannot start armloop on a host")
    }
}

/// Both hosts and the link between them. Dropped: the arm down, the bridge killed, then (the
/// fields in order) the hosts' holders and the namespaces with whatever still runs there.
struct Hosts {
    a: Host,
    b: Host,
    bridge: Option<Child>,
    _net: Net,
}

impl Drop for Hosts {
    fn drop(&mut self) {
        let _ = self.a.armloop(&["down", ARM]);
        if let Some(b) = self.bridge.as_mut() {
            let _ = b.kill();
            let _ = b.wait();
        }
    }
}

fn hosts() -> Hosts {
    let id = std::process::id();
    let (ns_a, ns_b) = (format!("alh{id}a"), format!("alh{id}b"));
    let (veth_a, veth_b) = (format!("alv{id}a"), format!("alv{id}b"));
    let net = Net {
        netns: vec![ns_a.clone(), ns_b.clone()],
        veth: veth_a.clone(),
    };
    // A previous process of this pid that could not clean up (killed with -9).
    for ns in &net.netns {
        let _ = Command::new("ip")
            .args(["netns", "del", ns])
            .stderr(Stdio::null())
            .status();
    }
    ip(&["netns", "add", &ns_a]);
    ip(&["netns", "add", &ns_b]);
    ip(&[
        "link", "add", &veth_a, "type", "veth", "peer", "name", &veth_b,
    ]);
    ip(&["link", "set", &veth_a, "netns", &ns_a]);
    ip(&["link", "set", &veth_b, "netns", &ns_b]);
    for (ns, dev, addr) in [(&ns_a, &veth_a, ADDR_A), (&ns_b, &veth_b, ADDR_B)] {
        ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", dev]);
        ip(&["-n", ns, "link", "set", dev, "up"]);
        ip(&["-n", ns, "link", "set", "lo", "up"]);
    }
    let a = Host::start(&ns_a, &format!("hosta-{id}"));
    let b = Host::start(&ns_b, &format!("hostb-{id}"));
    Hosts {
        a,
        b,
        bridge: None,
        _net: net,
    }
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {v}"))
}

/// The one arm of a snapshot printed by `armloop monitor --once --json`.
fn one_arm(stdout: &[u8]) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(stdout)));
    let arms = v["arms"].as_array().expect("`arms` is an array");
    assert_eq!(arms.len(), 1, "{v}");
    arms[0].clone()
}

/// Polls `armloop status --zenoh` on B until its listing contains `want`.
fn remote_status_until(h: &Hosts, endpoint: &str, want: &str) -> String {
    let deadline = Instant::now() + WAIT;
    loop {
        let out = h.b.armloop(&["status", "--zenoh", endpoint]);
        let t = text(&out);
        if out.status.success() && t.contains(want) {
            return t;
        }
        assert!(Instant::now() < deadline, "B never listed `{want}`: {t}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn host_b_sees_host_as_arm_its_telemetry_and_its_fault_through_the_bridge() {
    let _serial = serial();
    let mut h = hosts();
    let endpoint = format!("tcp/{ADDR_A}:7447");
    let host_a = h.a.name.clone();
    let label = format!("{host_a}/{ARM}");

    // Nothing listens yet: a clear error, not a hang.
    let out = h.b.armloop(&["status", "--zenoh", &endpoint]);
    assert!(
        !out.status.success(),
        "status of nothing succeeded: {}",
        text(&out)
    );
    assert!(
        text(&out).contains(&format!("cannot reach {endpoint}")),
        "unclear error: {}",
        text(&out)
    );

    // Host A: a service-mode arm, holding.
    let dir = scratch("across_hosts");
    let default = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let sc = dir.join("service.toml");
    std::fs::write(&sc, tolerant_of_host_stalls(&default, false)).expect("write scenario");
    let run_a = dir.join("run-a");
    let up = h.a.armloop(&[
        "up",
        "--scenario",
        sc.to_str().unwrap(),
        "--arm",
        ARM,
        "--out",
        run_a.to_str().unwrap(),
    ]);
    assert!(up.status.success(), "armloop up on A: {}", text(&up));
    let hold = h.a.armloop(&["ctl", ARM, "hold"]);
    assert!(hold.status.success(), "ctl hold on A: {}", text(&hold));

    // The hosts are apart: A lists its arm, B (its own /tmp and /dev/shm) has none.
    assert!(text(&h.a.armloop(&["status"])).contains(&format!("{ARM}: ")));
    let local_b = h.b.armloop(&["status"]);
    assert_eq!(
        text(&local_b).trim(),
        "no arm is up",
        "B reaches A's iceoryx2"
    );

    // Host A: the bridge, listening on A's address only.
    let bridge_log = std::fs::File::create(dir.join("bridge.log")).expect("bridge log");
    h.bridge = Some(
        h.a.cmd(&binaries().join("armloop"))
            .args(["bridge", "--listen", &endpoint, "--telemetry-hz"])
            .arg(format!("{RATE_HZ}"))
            .stdout(Stdio::null())
            .stderr(bridge_log)
            .spawn()
            .expect("start the bridge on A"),
    );

    // B: the fleet listing, with the columns of the local `armloop status`.
    let listing = remote_status_until(&h, &endpoint, "state holding");
    eprintln!("B: armloop status --zenoh {endpoint}\n{listing}");
    assert!(
        listing.contains(&format!("{label}: controller-service pid")),
        "{listing}"
    );
    assert!(listing.contains("plant alive"), "{listing}");
    assert!(listing.contains("period 1000 us"), "{listing}");

    // B: one snapshot, the arm, its state, telemetry at the configured rate.
    let out =
        h.b.armloop(&["monitor", "--zenoh", &endpoint, ARM, "--once", "--json"]);
    assert!(out.status.success(), "monitor on B: {}", text(&out));
    let s = one_arm(&out.stdout);
    eprintln!(
        "B: monitor --once --json\n{}",
        serde_json::to_string_pretty(&s).unwrap()
    );
    assert_eq!(s["arm"], ARM, "{s}");
    assert_eq!(s["host"], host_a.as_str(), "{s}");
    assert_eq!(s["state"], "holding", "{s}");
    assert_eq!(s["fault"], "", "{s}");
    assert_eq!(s["plant_alive"], true, "{s}");
    let window = f(&s["latency"], "window_s");
    assert!(window >= 0.99, "less than a second collected: {s}");
    let t = &s["telemetry"];
    let (seen, missed, not_sent) = (f(t, "seen"), f(t, "missed"), f(t, "not_sent"));
    // Frames over the collected span, by the arm's own release times: the bridge picks one
    // every 1/RATE_HZ of them (decimation by release time), whatever the host did.
    let span_frames = seen + missed + not_sent;
    let sent_share = seen / span_frames;
    assert!(
        (sent_share - RATE_HZ / LOOP_HZ).abs() < 0.2 * RATE_HZ / LOOP_HZ,
        "the bridge sent {seen} of {span_frames} frames, not {RATE_HZ} Hz of {LOOP_HZ} Hz: {s}"
    );
    let count = f(&s["latency"]["wakeup_us"], "count");
    assert!(
        count >= 0.8 * RATE_HZ * 0.9 && count <= 1.2 * RATE_HZ,
        "{count} frames in the last second, not about {RATE_HZ}: {s}"
    );

    // The fault on A while B's monitor collects: once B says it follows the arm (its events
    // are subscribed), kill A's plant and take the time on the machine's one clock.
    let mut mon =
        h.b.cmd(&binaries().join("armloop"))
            .args(["monitor", "--zenoh", &endpoint, &label, "--once", "--json"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the monitor on B");
    let mut err = BufReader::new(mon.stderr.take().expect("stderr"));
    let mut line = String::new();
    err.read_line(&mut line).expect("read the monitor's line");
    assert!(line.contains("following"), "monitor on B: {line}");
    let plant: u32 = std::fs::read_to_string(run_a.join("plant-emulator.pid"))
        .expect("plant pid file")
        .trim()
        .parse()
        .expect("a pid");
    let t_kill_s = monotonic_ns() as f64 * 1e-9;
    armloop_tests::kill(plant, libc::SIGKILL);
    let mut stdout = Vec::new();
    mon.stdout
        .take()
        .expect("stdout")
        .read_to_end(&mut stdout)
        .expect("read the snapshot");
    let mut rest = String::new();
    let _ = err.read_to_string(&mut rest);
    assert!(
        mon.wait().expect("wait").success(),
        "monitor on B: {line}{rest}"
    );
    let s = one_arm(&stdout);
    let events = s["events"].as_array().expect("events").clone();
    let fault = events
        .iter()
        .find(|e| e["source"] == "controller" && e["kind"] == "sensor_stale")
        .unwrap_or_else(|| panic!("B saw no sensor_stale event of A's plant death: {s}"));
    let (t_event, t_received) = (f(fault, "t_s"), f(fault, "received_t_s"));
    eprintln!(
        "kill -> A's controller's event {:.1} ms, event -> B's monitor {:.1} ms, kill -> B {:.1} ms",
        (t_event - t_kill_s) * 1e3,
        (t_received - t_event) * 1e3,
        (t_received - t_kill_s) * 1e3
    );
    assert!(t_event >= t_kill_s, "an event before the kill: {fault}");
    assert!(
        t_received - t_kill_s < EVENT_WITHIN_S,
        "B received the fault {:.3} s after the kill: {fault}",
        t_received - t_kill_s
    );
    assert!(
        fault["reason"]
            .as_str()
            .unwrap_or("")
            .contains("plant process"),
        "{fault}"
    );

    // And the fleet listing says so.
    let listing = remote_status_until(&h, &endpoint, "state faulted (sensor_stale)");
    assert!(listing.contains("plant dead"), "{listing}");
    eprintln!("B: armloop status --zenoh {endpoint}\n{listing}");
}
