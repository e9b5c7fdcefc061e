//! `armloop monitor ARM --once --json` against a service-mode arm: the JSON parses, and its
//! values agree with the arm (state and law as its status frame says, cycles growing from one
//! snapshot to the next, q near the plant's own sensor frame, a second of telemetry counted);
//! an arm that is not live is a clear error and a non-zero exit.

mod monitor_common;

use armloop_tests::{armloop, serial};
use monitor_common::{ctl, up, Observer, ARM};

/// A resting arm under the hold law moves by encoder counts; the snapshot's q is the
/// telemetry of up to a second before the sensor frame the test reads after it.
const Q_TOLERANCE_RAD: f64 = 0.005;

fn snapshot(arm: &str) -> serde_json::Value {
    let out = armloop(&["monitor", arm, "--once", "--json"]);
    assert!(
        out.status.success(),
        "armloop monitor --once --json failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)));
    let arms = v["arms"].as_array().expect("`arms` is an array");
    assert_eq!(arms.len(), 1, "{v}");
    arms[0].clone()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {v}"))
}

#[test]
fn once_json_agrees_with_the_arm_and_refuses_an_arm_that_is_not_live() {
    let _serial = serial();
    // Nothing is up under this test's private root yet.
    let out = armloop(&["monitor", ARM, "--once", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a snapshot of no arm succeeded");
    assert!(err.contains("is not live"), "unclear error: {err}");
    assert!(out.stdout.is_empty(), "printed something: {:?}", out.stdout);

    let _up = up("monitor_json");
    let mut obs = Observer::open();
    ctl(&["hold"]);
    obs.wait_state("holding");

    let a = snapshot(ARM);
    let b = snapshot(ARM);
    let status = obs.status_now();
    let plant = obs.sensor_now();
    eprintln!("{}", serde_json::to_string_pretty(&b).unwrap());
    for s in [&a, &b] {
        assert_eq!(s["arm"], ARM);
        assert_eq!(s["state"], "holding", "{s}");
        assert_eq!(s["fault"], "", "{s}");
        assert_eq!(s["law"], status.law.or_empty(), "{s}");
        assert_eq!(s["plant_alive"], true, "{s}");
        assert!((f(s, "period_us") - 1000.0).abs() < 1e-6, "{s}");
        // A second of telemetry: about 1000 frames at 1 kHz, whatever the host did.
        let seen = s["telemetry"]["seen"].as_f64().unwrap();
        let missed = s["telemetry"]["missed"].as_f64().unwrap();
        assert!(seen + missed >= 900.0, "less than a second collected: {s}");
        assert!(f(&s["latency"], "window_s") >= 0.99, "{s}");
        for m in ["wakeup_us", "execution_us"] {
            let p = &s["latency"][m];
            assert!(f(p, "count") >= 500.0, "{m}: {p}");
            assert!(f(p, "p50") > 0.0 && f(p, "p50") <= f(p, "p99"), "{m}: {p}");
            assert!(f(p, "p99") <= f(p, "max"), "{m}: {p}");
        }
    }
    assert!(
        f(&b, "cycles") > f(&a, "cycles") + 500.0,
        "cycles did not grow by a second between two snapshots: {} then {}",
        a["cycles"],
        b["cycles"]
    );
    assert!(f(&b, "cycle") > f(&a, "cycle"));
    for j in 0..2 {
        let q = b["q"][j].as_f64().unwrap();
        assert!(
            (q - plant.q[j]).abs() <= Q_TOLERANCE_RAD,
            "q{} {q} in the snapshot, {} in the plant's sensor frame",
            j + 1,
            plant.q[j]
        );
    }
    let e = b["tracking_error_m"].as_f64().unwrap();
    assert!(e.is_finite() && e >= 0.0, "{b}");
}
