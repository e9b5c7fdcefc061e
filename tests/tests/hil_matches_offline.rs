//! The same scenario run through the real daemons (controller and plant-emulator as separate
//! processes over iceoryx2, `tools::launcher::run`) and offline (`armloop simulate`'s
//! lockstep) gives tracking standard deviations within 10 % of each other (median of five HIL
//! runs): an offline result and a HIL result differ only by timing and noise realization.
//!
//! The daemons are built and found by `armloop_tests::binaries()`. The run uses the arm name
//! `h3hil`, never `arm0`.

use scenarios::Scenario;
use tools::reproduce::rows::{self, mean_std, window};

/// Complete HIL runs whose median is compared with the offline run.
const RUNS: usize = 5;

/// (x_std, y_std) of the tip error over the ellipse (after the 1 s hold), m.
fn stds(dir: &std::path::Path) -> (f64, f64, usize) {
    let r = rows::read(dir).unwrap();
    let w: Vec<_> = window(&r, 1.0, 1.0 + core::f64::consts::TAU + 1e-6).collect();
    let (_, sx) = mean_std(w.iter().map(|r| r.tip_error()[0]));
    let (_, sy) = mean_std(w.iter().map(|r| r.tip_error()[1]));
    (sx, sy, w.len())
}

#[test]
fn hil_and_offline_tracking_std_agree_within_10_percent() {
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
    let (ox, oy, on) = stds(&offline);

    // A single HIL run differs from the offline one by its noise realization (the plant's
    // seeded stream has run for however many ticks it served before the controller came; the
    // offline run with seeds 1-6 instead of 2002 alone moves y std by -6.6 ... +1.7 %) and by
    // what the host did to its timing (a stall's skipped releases add a transient): single runs
    // scattered by -12.7 ... +6.8 % in y here, +12 % in one CI run. Compare the median of five
    // complete runs. A run the controller's deadline watchdog cut short, or that skipped more
    // than 5 % of its releases (host stalls; 30-130 of 6283 are common on bad minutes), says
    // nothing about tracking: try again, at most 7 runs.
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut last = String::new();
    for attempt in 1..=7 {
        if xs.len() == RUNS {
            break;
        }
        let dir = base.join(format!("hil-{attempt}"));
        let outcome = tools::launcher::run(&tools::launcher::RunRequest {
            scenario: Some(input.clone()),
            duration_s: None,
            out: Some(dir.clone()),
        })
        .unwrap();
        let summary = outcome.summary.expect("the HIL run wrote no summary");
        assert_eq!(summary.mode, "hil");
        if summary.safety.fault.is_some() || outcome.failure.is_some() {
            last = format!(
                "attempt {attempt}: fault {:?}, failure {:?}",
                summary.safety.fault, outcome.failure
            );
            eprintln!("{last}");
            continue;
        }
        let (hx, hy, hn) = stds(&dir);
        if hn * 100 < on * 95 {
            // More than 5 % of the releases skipped: the host stopped the loop for over 300 ms
            // in all (README, Timing); that is not the same experiment any more.
            last = format!("attempt {attempt}: covered {hn} cycles of the ellipse, offline {on}");
            eprintln!("{last}");
            continue;
        }
        eprintln!("HIL run {attempt}: std ({hx:.6}, {hy:.6}) m over {hn} of {on} cycles");
        xs.push(hx);
        ys.push(hy);
    }
    assert_eq!(
        xs.len(),
        RUNS,
        "no {RUNS} complete HIL runs in 7; last: {last}"
    );
    let (hx, hy) = (median(&mut xs), median(&mut ys));
    eprintln!("offline std ({ox:.6}, {oy:.6}) m, median HIL std ({hx:.6}, {hy:.6}) m");
    assert!(
        (hx - ox).abs() <= 0.10 * ox,
        "x std: median HIL {hx} vs offline {ox}"
    );
    assert!(
        (hy - oy).abs() <= 0.10 * oy,
        "y std: median HIL {hy} vs offline {oy}"
    );
    std::fs::remove_dir_all(&base).ok();
}

/// The median of three or more values.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
