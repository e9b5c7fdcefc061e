//! Issue 15: `[timing] wake = "sleep_spin"` in the real daemons. Two short runs of the default
//! scenario, one sleeping and one sleeping then spinning the largest margin, 100 µs, before each
//! release: both end normally with no heap allocation in the loop, each report names its
//! wake-up, and the spinning loop's thread spends the margin on its CPU (its `loop_cpu_share`
//! clearly above the sleeping loop's), so the spin really runs in the loop and costs what the
//! README says. How much it shortens the wake-up is for `armloop bench`.

use armloop_tests::{read_json, run_default_tolerant, scratch, serial};

#[test]
fn a_sleep_then_spin_loop_spends_its_margin_and_allocates_nothing() {
    let _serial = serial();
    let dir = scratch("sleep_spin");
    let summary = |name: &str, edits: &[(&str, &str)]| {
        read_json(&run_default_tolerant(&dir, name, edits, 2).join("summary.json"))
    };
    let sleeping = summary("sleep", &[]);
    let spinning = summary(
        "spin",
        &[
            ("wake = \"sleep\"", "wake = \"sleep_spin\""),
            ("spin_us = 50", "spin_us = 100"),
        ],
    );
    for (name, s) in [("sleep", &sleeping), ("spin", &spinning)] {
        assert_eq!(s["end_reason"], "completed", "{name}: {}", s["safety"]);
        assert_eq!(
            s["rt"]["allocations_in_loop"], 0,
            "{name}: the loop allocated"
        );
    }
    assert_eq!(sleeping["rt"]["wake"], "sleep");
    assert_eq!(spinning["rt"]["wake"], "sleep_spin 100 us");
    let share = |s: &serde_json::Value| s["rt"]["loop_cpu_share"].as_f64().unwrap();
    let (slept, spun) = (share(&sleeping), share(&spinning));
    // 100 µs of every 1000 µs is 10 % of the core, less however late each sleep wakes (the
    // VM's wake-up path takes 20-30 µs at p50, and the kernel's part of it is the thread's CPU
    // time in both runs; with a 50 µs margin one run here spun only 1.5 points more than the
    // sleeping loop). A host stall that takes the CPU away during a spin, or a release the loop
    // was already late for, spins less: 3 points above the sleeping loop is the floor.
    assert!(
        spun >= slept + 0.03,
        "spinning {:.2} % against sleeping {:.2} %: the spin did not run",
        100.0 * spun,
        100.0 * slept
    );
    assert!(slept > 0.0 && slept < 0.5, "the sleeping loop used {slept}");
}
