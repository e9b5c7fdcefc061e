//! The reproduction of papers 002 and 001 on the emulated rigs, offline (`armloop reproduce
//! all`): Table 3's ordering of the standard deviations (Method 3 < Method 2 < Method 1 in x
//! and y), each within a factor of 3 of the paper's; all four XY step targets reached with
//! Method 1 to under 1 mm; Suresh's PID converging to under 1e-3 rad with tau_d in the law and
//! staying bounded without; the Matsuoka S1 oscillator at 1.12 Hz ± 2 %.

use tools::reproduce::{microbox::TABLE3, reproduce, Which};

#[test]
fn papers_002_and_001_are_reproduced_offline() {
    let out = std::env::temp_dir().join(format!("armloop-repro-{}", std::process::id()));
    let r = reproduce(Which::All, &out, false).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reproduction.json")).unwrap())
            .unwrap();
    let golden: serde_json::Value = serde_json::from_str(include_str!("golden/reproduction.json"))
        .expect("golden/reproduction.json parses");
    let mut differences = Vec::new();
    diff("", &golden, &json, &mut differences);
    assert!(
        differences.is_empty(),
        "reproduction.json differs from golden/reproduction.json in {} place(s):\n{}",
        differences.len(),
        differences.join("\n")
    );
    for m in ["1", "2", "3"] {
        for k in ["x_err_m", "y_err_m", "x_std_m", "y_std_m"] {
            assert!(json["microbox"]["methods"][m][k].is_number(), "{m}.{k}");
        }
    }
    assert!(json["suresh"]["matsuoka"]["frequency_hz"].is_number());
    assert!(out.join("microbox/method1/path.png").is_file());
    assert!(out.join("microbox/method3/errors.png").is_file());

    let mb = r.microbox.as_ref().unwrap();
    let m = |i: &str| mb.methods[i];
    let (m1, m2, m3) = (m("1"), m("2"), m("3"));
    assert!(
        m3.x_std_m < m2.x_std_m && m2.x_std_m < m1.x_std_m,
        "x: {m1:?} {m2:?} {m3:?}"
    );
    assert!(
        m3.y_std_m < m2.y_std_m && m2.y_std_m < m1.y_std_m,
        "y: {m1:?} {m2:?} {m3:?}"
    );
    for (i, here) in [m1, m2, m3].iter().enumerate() {
        let paper = TABLE3[i];
        for (h, p) in [(here.x_std_m, paper.2), (here.y_std_m, paper.3)] {
            assert!(
                h > p / 3.0 && h < p * 3.0,
                "method {}: {h} vs paper {p}",
                i + 1
            );
        }
    }
    assert_eq!(mb.steps.len(), 4);
    for st in &mb.steps {
        assert!(st.final_error_m < 1e-3, "{st:?}");
        assert!(st.settling_time_s.is_some(), "{st:?}");
    }

    let su = r.suresh.as_ref().unwrap();
    // SEEDS-SPEC §2.3: the initial error is (-0.469, +0.360) rad.
    assert!(
        (su.pid.initial_error_rad - 0.591).abs() < 0.002,
        "{:?}",
        su.pid
    );
    assert!(su.pid.final_rms_error_rad < 1e-3, "{:?}", su.pid);
    assert!(
        su.pid_nominal.max_error_after_5s_rad < 0.05,
        "{:?}",
        su.pid_nominal
    );
    assert!(
        su.pid_nominal.final_rms_error_rad > 10.0 * su.pid.final_rms_error_rad,
        "{:?}",
        su.pid_nominal
    );
    let f = su.matsuoka.frequency_hz;
    assert!((f - 1.12).abs() < 0.02 * 1.12, "{f} Hz");
    assert!((su.matsuoka.reference_frequency_hz - 1.121).abs() < 0.01);
    std::fs::remove_dir_all(&out).ok();
}

/// Every leaf where `want` and `got` differ, as `path: want != got` (numbers compared exactly:
/// serde_json prints the shortest text that reads back to the same f64).
fn diff(path: &str, want: &serde_json::Value, got: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (want, got) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                match b.get(k) {
                    Some(vb) => diff(&format!("{path}.{k}"), va, vb, out),
                    None => out.push(format!("{path}.{k}: missing")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                out.push(format!("{path}.{k}: not in the golden file"));
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                diff(&format!("{path}[{i}]"), va, vb, out);
            }
        }
        _ if want != got => out.push(format!("{path}: {want} != {got}")),
        _ => {}
    }
}
