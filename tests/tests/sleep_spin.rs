//! Issue 15: `[timing] wake = "sleep_spin"` in the real daemons. Two short runs of the default
//! scenario, one sleeping and one sleeping then spinning 50 µs before each release: both end
//! normally with no heap allocation in the loop, each report names its wake-up, and the spinning
//! loop's thread spends the margin on its CPU (its `loop_cpu_share` is at least half the
//! nominal 5 % and clearly above the sleeping loop's), so the spin really runs in the loop and
//! costs what the README says. How much it shortens the wake-up is for `armloop bench`.

use armloop_tests::{read_json, run_default_tolerant, scratch, serial};

#[test]
fn a_sleep_then_spin_loop_spends_its_margin_and_allocates_nothing() {
    let _serial = serial();
    let dir = scratch("sleep_spin");
    let summary = |name: &str, edits: &[(&str, &str)]| {
        read_json(&run_default_tolerant(&dir, name, edits, 2).join("summary.json"))
    };
    let sleeping = summary("sleep", &[]);
    let spinning = summary("spin", &[("wake = \"sleep\"", "wake = \"sleep_spin\"")]);
    for (name, s) in [("sleep", &sleeping), ("spin", &spinning)] {
        assert_eq!(s["end_reason"], "completed", "{name}: {}", s["safety"]);
        assert_eq!(
            s["rt"]["allocations_in_loop"], 0,
            "{name}: the loop allocated"
        );
    }
    assert_eq!(sleeping["rt"]["wake"], "sleep");
    assert_eq!(spinning["rt"]["wake"], "sleep_spin 50 us");
    let share = |s: &serde_json::Value| s["rt"]["loop_cpu_share"].as_f64().unwrap();
    let (slept, spun) = (share(&sleeping), share(&spinning));
    // 50 µs of every 1000 µs is 5 % of the core; a host stall that takes the CPU away during
    // a spin, or a release the loop was already late for, spins less: half is the floor.
    assert!(
        spun >= 0.025,
        "the spinning loop used {:.2} % of its core",
        100.0 * spun
    );
    assert!(
        spun >= slept + 0.02,
        "spinning {:.2} % against sleeping {:.2} %: the spin did not run",
        100.0 * spun,
        100.0 * slept
    );
    assert!(slept > 0.0 && slept < 0.5, "the sleeping loop used {slept}");
}
