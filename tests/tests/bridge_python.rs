//! Issue 14's bridge end to end on one host: a service-mode arm (`armloop up`), `armloop
//! bridge` on a loopback TCP port with `--telemetry-hz all`, and the Python subscriber
//! (`tools/zenoh_subscriber.py`, `eclipse-zenoh` from PyPI, written from the README alone).
//! Every telemetry row the subscriber decoded equals the row of the same cycle in the run's
//! own `telemetry.csv`, exactly, and the operator's stop sent with `armloop ctl` arrives as a
//! decoded event. Bad endpoints, an unreadable config and a port in use stop the bridge at
//! start with one line each.

use armloop_tests::service::{output_text, ArmUp};
use armloop_tests::{armloop, bin, binaries, scratch, serial, tolerant_of_host_stalls};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ARM: &str = "zb1";
const HOST: &str = "bridgetest";
/// Generous for a shared 2-vCPU host: zenoh's session set-up, Python's start, the arm's start.
const TIMEOUT: Duration = Duration::from_secs(60);
/// Rows the subscriber must have decoded before the run is stopped: 1.5 s at 1 kHz.
const MIN_ROWS: usize = 1500;

/// A process the test started: SIGTERMed, then SIGKILLed after 10 s, and reaped when dropped.
struct Proc(Child);

impl Proc {
    fn pid(&self) -> u32 {
        self.0.id()
    }

    /// SIGTERM, then waits up to 10 s for the exit code.
    fn terminate(&mut self) -> Option<i32> {
        armloop_tests::kill(self.pid(), libc::SIGTERM);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(s)) = self.0.try_wait() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
        None
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            self.terminate();
        }
    }
}

/// A loopback TCP port nobody listens on now.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind a free port");
    l.local_addr().expect("local address").port()
}

fn bridge(args: &[&str], log: &Path) -> Proc {
    let log = std::fs::File::create(log).expect("bridge log");
    Proc(
        Command::new(bin("armloop"))
            .arg("bridge")
            .args(args)
            .env("ARMLOOP_BIN_DIR", binaries())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("cannot start armloop bridge"),
    )
}

/// Waits until `done` holds, panicking with `what` (and the logs) after TIMEOUT.
fn wait_until(what: &str, logs: &[&Path], mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        if start.elapsed() > TIMEOUT {
            let said: Vec<String> = logs
                .iter()
                .map(|p| {
                    format!(
                        "{}:\n{}",
                        p.display(),
                        std::fs::read_to_string(p).unwrap_or_default()
                    )
                })
                .collect();
            panic!("{what} within {TIMEOUT:?}\n{}", said.join("\n"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(str::to_string)
        .collect()
}

/// The columns of `telemetry.csv` (README, The run folder).
const CSV_HEADER: &str = "t_s,cycle,q1,q2,dq1,dq2,q1_ref,q2_ref,x,y,x_ref,y_ref,tau1,tau2,wakeup_latency_us,execution_us,sensor_to_command_us,round_trip_us,sensor_seq,sensor_status,command_flags";

/// `telemetry.csv` rows by cycle (the column after `t_s`), the header checked.
fn rows_by_cycle(path: &Path) -> BTreeMap<u64, Vec<String>> {
    let all = lines(path);
    assert_eq!(
        all.first().map(String::as_str),
        Some(CSV_HEADER),
        "{} has another header",
        path.display()
    );
    all[1..]
        .iter()
        // The subscriber may be ended in the middle of a line.
        .filter(|l| l.split(',').count() == 21)
        .map(|l| {
            let cols: Vec<String> = l.split(',').map(str::to_string).collect();
            let cycle = cols[1].parse().expect("a cycle number");
            (cycle, cols)
        })
        .collect()
}

/// Columns 2..=18 are f64 (and t_s, column 0); the cycle and the last three are integers.
fn is_integer_column(i: usize) -> bool {
    i == 1 || i >= 18
}

#[test]
fn the_python_subscriber_decodes_the_runs_own_telemetry_and_its_events() {
    let _serial = serial();
    let py = armloop_testenv::require_python();
    let dir = scratch("bridge_python");
    let scenario = dir.join("service.toml");
    let default = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    std::fs::write(&scenario, tolerant_of_host_stalls(&default, false)).expect("scenario");
    let run = dir.join("run");
    let out = armloop(&[
        "up",
        "--scenario",
        scenario.to_str().unwrap(),
        "--arm",
        ARM,
        "--out",
        run.to_str().unwrap(),
    ]);
    let up = ArmUp::new(ARM, &run);
    assert!(
        out.status.success(),
        "armloop up failed: {}",
        output_text(&out)
    );

    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let bridge_log = dir.join("bridge.log");
    let mut bridge = bridge(
        &[
            "--listen",
            &endpoint,
            "--telemetry-hz",
            "all",
            "--host",
            HOST,
        ],
        &bridge_log,
    );
    let (csv, events, sub_log) = (
        dir.join("zenoh-telemetry.csv"),
        dir.join("zenoh-events.jsonl"),
        dir.join("subscriber.log"),
    );
    let mut sub = Proc(
        Command::new(py)
            .arg(armloop_tests::workspace_root().join("tools/zenoh_subscriber.py"))
            .args(["--connect", &endpoint, "--arm", ARM])
            .arg("--telemetry")
            .arg(&csv)
            .arg("--events")
            .arg(&events)
            .stderr(std::fs::File::create(&sub_log).expect("log"))
            .spawn()
            .expect("cannot start the Python subscriber"),
    );
    let logs = [bridge_log.as_path(), sub_log.as_path()];
    wait_until(
        &format!("the subscriber did not decode {MIN_ROWS} telemetry rows"),
        &logs,
        || lines(&csv).len() > MIN_ROWS,
    );

    for request in ["hold", "stop"] {
        let out = armloop(&["ctl", ARM, request]);
        assert!(out.status.success(), "ctl {request}: {}", output_text(&out));
    }
    let stop_event = || {
        lines(&events)
            .iter()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .find(|e| e["kind"] == "operator_stop")
    };
    wait_until(
        "no operator_stop event reached the subscriber",
        &logs,
        || stop_event().is_some(),
    );
    let e = stop_event().unwrap();
    assert_eq!(e["version"], 1, "{e}");
    assert_eq!(e["host"], HOST, "{e}");
    assert_eq!(e["arm"], ARM, "{e}");
    assert_eq!(e["source"], "controller", "{e}");
    assert!(e["t_ns"].as_u64().is_some_and(|t| t > 0), "{e}");
    assert!(e["sequence"].as_u64().is_some_and(|s| s > 0), "{e}");
    // The state changes came too, decoded, e.g. `braked -> holding`.
    let all: Vec<serde_json::Value> = lines(&events)
        .iter()
        .map(|l| serde_json::from_str(l).expect("an event line is JSON"))
        .collect();
    assert!(
        all.iter()
            .any(|e| e["kind"] == "state" && e["reason"].as_str().unwrap_or("").contains("holding")),
        "no state event to holding: {all:?}"
    );

    assert_eq!(
        sub.terminate(),
        Some(0),
        "the subscriber did not end cleanly"
    );
    let out = armloop(&["down", ARM]);
    assert!(out.status.success(), "armloop down: {}", output_text(&out));
    drop(up);
    assert_eq!(
        bridge.terminate(),
        Some(0),
        "the bridge did not end cleanly on SIGTERM:\n{}",
        std::fs::read_to_string(&bridge_log).unwrap_or_default()
    );
    let said = std::fs::read_to_string(&bridge_log).unwrap_or_default();
    assert!(said.contains(&format!("arm {ARM} bridged")), "{said}");

    // Every decoded row is the run's own row of that cycle, column for column.
    let own = rows_by_cycle(&run.join("telemetry.csv"));
    let decoded = rows_by_cycle(&csv);
    assert!(
        decoded.len() >= MIN_ROWS,
        "only {} rows decoded",
        decoded.len()
    );
    for (cycle, got) in &decoded {
        let want = own
            .get(cycle)
            .unwrap_or_else(|| panic!("cycle {cycle} decoded but not in telemetry.csv"));
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            if is_integer_column(i) {
                assert_eq!(g, w, "cycle {cycle}, column {i}");
            } else {
                // Exact: both sides print the shortest text that reads back as the same
                // double, and ns / 1000 is one correctly rounded division in both languages.
                let (g, w): (f64, f64) = (g.parse().unwrap(), w.parse().unwrap());
                assert_eq!(
                    g.to_bits(),
                    w.to_bits(),
                    "cycle {cycle}, column {i}: {g} vs {w}"
                );
            }
        }
    }
    eprintln!(
        "{} decoded rows equal telemetry.csv's ({} rows), {} events",
        decoded.len(),
        own.len(),
        all.len()
    );
}

#[test]
fn bad_endpoints_an_unreadable_config_and_a_port_in_use_are_one_line_each() {
    let _serial = serial();
    let dir = scratch("bridge_refusals");
    let start = |args: &[&str]| -> Output {
        let mut all = vec!["bridge"];
        all.extend_from_slice(args);
        armloop(&all)
    };
    let refused = |args: &[&str], needle: &str| {
        let out = start(args);
        let said = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{args:?} not refused: {said}");
        assert_eq!(
            said.trim().lines().count(),
            1,
            "{args:?}: not one line: {said}"
        );
        assert!(said.contains(needle), "{args:?}: `{needle}` not in: {said}");
    };
    refused(
        &["--listen", "udp/127.0.0.1:7447"],
        "protocol `udp` is not built in",
    );
    refused(
        &["--connect", "tcp/127.0.0.1"],
        "bad endpoint `tcp/127.0.0.1`",
    );
    refused(&[], "no endpoint");
    refused(
        &["--listen", "tcp/127.0.0.1:7447", "--host", "a/b"],
        "host name `a/b`",
    );
    let absent = dir.join("absent.json5");
    refused(
        &["--config", absent.to_str().unwrap()],
        "cannot read the zenoh config",
    );
    let bad = dir.join("bad.json5");
    std::fs::write(&bad, "{ mode: ").expect("write");
    refused(&["--config", bad.to_str().unwrap()], "is not valid");
    // A port someone else listens on.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = taken.local_addr().expect("addr").port();
    refused(
        &["--listen", &format!("tcp/127.0.0.1:{port}")],
        "cannot open the zenoh session",
    );
}
