//! The same scenario run through the real daemons (controller and plant-emulator as separate
//! processes over iceoryx2, `tools::launcher::run`) and offline (`armloop simulate`'s
//! lockstep) gives the same tracking: median HIL means within 0.1 mm of the offline means and
//! median HIL standard deviations within 10 % (five HIL runs). A HIL run is retried only when
//! its own timing shows a host stall; a run that faulted for any other reason, or crashed,
//! fails the test (finding 16: `judge` and its `f16_*` tests).
//!
//! The daemons are built and found by `armloop_tests::binaries()`. The run uses the arm name
//! `h3hil`, never `arm0`.

use scenarios::Scenario;
use tools::reproduce::rows::{self, mean_std, window};

/// Complete HIL runs whose median is compared with the offline run.
const RUNS: usize = 5;
/// HIL runs tried at most (host stalls only are retried).
const MAX_ATTEMPTS: usize = 7;
/// Largest difference between the median HIL mean tip error and the offline one (m), per axis.
const MEAN_TOLERANCE_M: f64 = 0.1e-3;

/// Tip error over the ellipse (after the 1 s hold): ((x_mean, y_mean), (x_std, y_std)) in m,
/// and the number of rows.
fn stats(dir: &std::path::Path) -> ([f64; 2], [f64; 2], usize) {
    let r = rows::read(dir).unwrap();
    let w: Vec<_> = window(&r, 1.0, 1.0 + core::f64::consts::TAU + 1e-6).collect();
    let (mx, sx) = mean_std(w.iter().map(|r| r.tip_error()[0]));
    let (my, sy) = mean_std(w.iter().map(|r| r.tip_error()[1]));
    ([mx, my], [sx, sy], w.len())
}

/// What one HIL attempt gave, as far as `judge` needs it.
struct Attempt {
    /// The launcher's own error (it could not run the daemons at all).
    launch_error: Option<String>,
    /// The launcher's failure sentence (a daemon's exit code, an early end).
    failure: Option<String>,
    /// `summary.json` as JSON (None: the controller wrote no report, e.g. it crashed).
    summary: Option<serde_json::Value>,
    /// Rows of the ellipse window the run covered, and the offline run's count.
    covered: usize,
    offline: usize,
}

/// What to do with one attempt.
#[derive(Debug, PartialEq)]
enum Verdict {
    /// A complete run: compare it.
    Use,
    /// The host stalled the run (its own timing says so): try again.
    Retry(String),
    /// A fault, an early end or a crash with no host stall behind it: the test fails.
    Fail(String),
}

/// Evidence in a summary that the host stopped a daemon (20 ms or more of its own wake-up
/// latency, `armloop_tests::host_stall`), or None; a summary without both sides' timing (a
/// daemon died before reporting) shows none.
fn stall(summary: &serde_json::Value) -> Option<String> {
    let timing = &summary["timing"];
    if timing["wakeup_latency_us"]["max"].is_number()
        && timing["plant_tick_latency_us"]["max"].is_number()
    {
        armloop_tests::host_stall(summary)
    } else {
        None
    }
}

/// Judges one HIL attempt: only a run whose own timing shows a host stall is retried; a crash
/// (a daemon's exit code other than 0, or the controller's 3 for a latched fault) or a fault,
/// failure or short run with no stall behind it fails the test.
fn judge(a: &Attempt) -> Verdict {
    if let Some(e) = &a.launch_error {
        return Verdict::Fail(format!("the launcher failed: {e}"));
    }
    let Some(summary) = a.summary.as_ref() else {
        return Verdict::Fail(format!(
            "the HIL run wrote no summary (crashed?): {:?}",
            a.failure
        ));
    };
    for (name, allowed) in [("controller", &[0, 3][..]), ("plant-emulator", &[0][..])] {
        let code = summary["processes"][name]["exit_code"].as_i64();
        if !code.is_some_and(|c| allowed.contains(&(c as i32))) {
            return Verdict::Fail(format!(
                "{name} crashed (exit code {code:?}): {:?}",
                a.failure
            ));
        }
    }
    let fault = summary["safety"]["fault"].as_str();
    let problem = if fault.is_some() || a.failure.is_some() {
        Some(format!("fault {fault:?}, failure {:?}", a.failure))
    } else if a.covered * 100 < a.offline * 95 {
        Some(format!(
            "covered {} cycles of the ellipse, offline {}",
            a.covered, a.offline
        ))
    } else {
        None
    };
    match (problem, stall(summary)) {
        (None, _) => Verdict::Use,
        (Some(p), Some(s)) => Verdict::Retry(format!("{p}; {s}")),
        (Some(p), None) => Verdict::Fail(p),
    }
}

#[test]
fn f16_hil_and_offline_tracking_means_and_stds_agree() {
    let _serial = armloop_tests::serial();
    let bins = armloop_tests::binaries().to_path_buf();
    // The launcher finds the daemons through this variable (set before any thread reads it).
    std::env::set_var("ARMLOOP_BIN_DIR", &bins);
    let base = std::env::temp_dir().join(format!("armloop-hil-offline-{}", std::process::id()));
    std::fs::create_dir_all(&base).unwrap();
    let mut s = Scenario::builtin("microbox-method2").unwrap();
    s.arm_name = "h3hil".to_string();
    let input = base.join("scenario.toml");
    std::fs::write(&input, s.to_toml_string().unwrap()).unwrap();

    let offline = base.join("offline");
    std::fs::create_dir_all(&offline).unwrap();
    tools::simulate::simulate_into(&s, "test", &offline).unwrap();
    let (omean, ostd, on) = stats(&offline);

    // A single HIL run differs from the offline one by its noise realization (the plant's
    // seeded stream has run for however many ticks it served before the controller came; the
    // offline run with seeds 1-6 instead of 2002 alone moves y std by -6.6 ... +1.7 %) and by
    // what the host did to its timing (a stall's skipped releases add a transient): single runs
    // scattered by -12.7 ... +6.8 % in y here, +12 % in one CI run. Compare the median of five
    // complete runs.
    let (mut means, mut stds): (Vec<[f64; 2]>, Vec<[f64; 2]>) = (Vec::new(), Vec::new());
    let mut retried = Vec::new();
    for attempt in 1..=MAX_ATTEMPTS {
        if means.len() == RUNS {
            break;
        }
        let dir = base.join(format!("hil-{attempt}"));
        let outcome = tools::launcher::run(&tools::launcher::RunRequest {
            scenario: Some(input.clone()),
            duration_s: None,
            out: Some(dir.clone()),
        });
        let (launch_error, failure, summary) = match outcome {
            Err(e) => (Some(e.to_string()), None, None),
            Ok(o) => (
                None,
                o.failure,
                o.summary.map(|s| serde_json::to_value(s).unwrap()),
            ),
        };
        let covered = if summary.is_some() { stats(&dir).2 } else { 0 };
        let a = Attempt {
            launch_error,
            failure,
            summary,
            covered,
            offline: on,
        };
        match judge(&a) {
            Verdict::Use => {
                let (m, sd, n) = stats(&dir);
                eprintln!(
                    "HIL run {attempt}: mean ({:.6}, {:.6}) m, std ({:.6}, {:.6}) m over {n} of {on} cycles",
                    m[0], m[1], sd[0], sd[1]
                );
                means.push(m);
                stds.push(sd);
            }
            Verdict::Retry(why) => {
                eprintln!("HIL attempt {attempt} retried: {why}");
                retried.push(format!("attempt {attempt}: {why}"));
            }
            Verdict::Fail(why) => panic!(
                "HIL attempt {attempt} failed with no host stall behind it: {why} (run folder {})",
                dir.display()
            ),
        }
    }
    assert_eq!(
        means.len(),
        RUNS,
        "no {RUNS} complete HIL runs in {MAX_ATTEMPTS}; retried: {retried:?}"
    );
    for axis in 0..2 {
        let name = ["x", "y"][axis];
        let hm = median(&mut means.iter().map(|m| m[axis]).collect::<Vec<_>>());
        let hs = median(&mut stds.iter().map(|s| s[axis]).collect::<Vec<_>>());
        eprintln!(
            "{name}: offline mean {:.6} m std {:.6} m; median HIL mean {hm:.6} m std {hs:.6} m",
            omean[axis], ostd[axis]
        );
        assert!(
            (hm - omean[axis]).abs() <= MEAN_TOLERANCE_M,
            "{name} mean: median HIL {hm} m vs offline {} m (tolerance {MEAN_TOLERANCE_M} m)",
            omean[axis]
        );
        assert!(
            (hs - ostd[axis]).abs() <= 0.10 * ostd[axis],
            "{name} std: median HIL {hs} m vs offline {} m",
            ostd[axis]
        );
    }
    std::fs::remove_dir_all(&base).ok();
}

/// The median of three or more values.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A summary as the launcher writes it, with the given fault, exit codes and host latencies.
fn summary(
    fault: Option<&str>,
    ctl_exit: i32,
    plant_exit: i32,
    wakeup_max_us: f64,
) -> serde_json::Value {
    serde_json::json!({
        "safety": { "fault": fault },
        "timing": {
            "wakeup_latency_us": { "max": wakeup_max_us },
            "plant_tick_latency_us": { "max": 80.0 },
        },
        "processes": {
            "controller": { "pid": 1, "exit_code": ctl_exit },
            "plant-emulator": { "pid": 2, "exit_code": plant_exit },
        },
    })
}

fn attempt(failure: Option<&str>, summary: Option<serde_json::Value>, covered: usize) -> Attempt {
    Attempt {
        launch_error: None,
        failure: failure.map(str::to_string),
        summary,
        covered,
        offline: 6283,
    }
}

#[test]
fn f16_a_faulted_run_without_a_host_stall_fails_the_test() {
    let a = attempt(
        Some("controller exited with Some(3)"),
        Some(summary(Some("limit_exceeded"), 3, 0, 150.0)),
        6283,
    );
    assert!(
        matches!(judge(&a), Verdict::Fail(_)),
        "a fault with no stall behind it was {:?}",
        judge(&a)
    );
}

#[test]
fn f16_a_crashed_daemon_fails_the_test() {
    // The plant crashed (SIGSEGV: 128 + 11); the controller latched sensor_stale on its death.
    let a = attempt(
        Some("plant-emulator exited with Some(139)"),
        Some(summary(Some("sensor_stale"), 3, 139, 150.0)),
        4000,
    );
    assert!(
        matches!(judge(&a), Verdict::Fail(_)),
        "a crash was {:?}",
        judge(&a)
    );
    // Even when the host also stalled: a crash is never the host's doing.
    let a = attempt(
        Some("plant-emulator exited with Some(139)"),
        Some(summary(Some("sensor_stale"), 3, 139, 90_000.0)),
        4000,
    );
    assert!(
        matches!(judge(&a), Verdict::Fail(_)),
        "a crash during a stall was {:?}",
        judge(&a)
    );
}

#[test]
fn f16_a_short_run_without_a_host_stall_fails_and_a_stalled_one_is_retried() {
    let short = attempt(None, Some(summary(None, 0, 0, 150.0)), 5000);
    assert!(
        matches!(judge(&short), Verdict::Fail(_)),
        "{:?}",
        judge(&short)
    );
    let stalled = attempt(
        Some("controller exited with Some(3)"),
        Some(summary(Some("deadline_fault"), 3, 0, 95_000.0)),
        3000,
    );
    assert!(
        matches!(judge(&stalled), Verdict::Retry(ref why) if why.contains("host stall")),
        "{:?}",
        judge(&stalled)
    );
    let good = attempt(None, Some(summary(None, 0, 0, 150.0)), 6283);
    assert_eq!(judge(&good), Verdict::Use);
}
