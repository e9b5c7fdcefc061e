//! Finding 18: the watchdog's time limits are times. The same host stall is judged the same at
//! 100 Hz and at 10 kHz, and the scenario check refuses a limit out of range, or a key that
//! counts cycles, with one message naming the field and the unit.

use armloop_rt::EventLog;
use controller::ControllerCycle;
use scenarios::Scenario;
use std::path::Path;

/// Built-in `default` at `period_us` (the deadline budget half a period), loaded from text
/// after `edit` (pairs of text to replace).
fn scenario(period_us: u64, edit: &[(&str, &str)]) -> Result<Scenario, String> {
    let mut text = scenarios::builtin_scenario("default")
        .ok_or("no default")?
        .replacen("period_us = 1000 ", &format!("period_us = {period_us} "), 1)
        .replacen(
            "deadline_budget_us = 500 ",
            &format!("deadline_budget_us = {} ", period_us / 2),
            1,
        );
    for (from, to) in edit {
        assert!(text.contains(from), "default.toml has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    Scenario::from_toml_str(&text, "f18.toml", Path::new(".")).map_err(|e| e.to_string())
}

/// Whether the deadline watchdog latches on `slow_s` of late commands in a row (every
/// command late) followed by a stall of `stall_s` (one late cycle, the releases of the stall
/// skipped), at `period_us`.
fn latches(period_us: u64, slow_s: f64, stall_s: f64) -> bool {
    let s = scenario(period_us, &[]).unwrap();
    let mut c = ControllerCycle::from_scenario(&s).unwrap();
    let mut ev = EventLog::with_capacity(64);
    let t = period_us as f64 * 1e-6;
    let mut now = 0;
    for _ in 0..(slow_s / t).round() as u64 {
        now += period_us * 1000;
        c.on_deadline(0, true, now, &mut ev);
    }
    if stall_s > 0.0 {
        now += period_us * 1000;
        c.on_deadline(0, true, now, &mut ev);
        let skipped = (stall_s / t).round() as u64;
        now += skipped * period_us * 1000;
        c.on_deadline(skipped, false, now, &mut ev);
    }
    for _ in 0..3 {
        now += period_us * 1000;
        c.on_deadline(0, false, now, &mut ev);
    }
    ev.events().iter().any(|e| e.kind == "deadline_fault")
}

#[test]
fn f18_the_same_stall_is_judged_the_same_at_100_hz_and_10_khz() {
    for (slow_s, stall_s) in [(0.002, 0.0), (0.0, 0.02), (0.0, 0.2), (0.2, 0.0)] {
        let (at_100_hz, at_10_khz) = (
            latches(10_000, slow_s, stall_s),
            latches(100, slow_s, stall_s),
        );
        assert_eq!(
            at_100_hz, at_10_khz,
            "{slow_s} s of late commands then a {stall_s} s stall: deadline_fault at 100 Hz {at_100_hz}, at 10 kHz {at_10_khz}"
        );
    }
    // A stall longer than the default limit is a fault at any rate; a 20 ms one is not.
    assert!(
        latches(1000, 0.0, 0.2),
        "a 0.2 s stall must latch deadline_fault"
    );
    assert!(!latches(1000, 0.0, 0.02), "a 20 ms stall must not latch");
}

#[test]
fn f18_validation_rejects_out_of_range_times_naming_field_and_unit() {
    for (edit, field) in [
        (
            (
                "invalid_frame_limit = 3",
                "sensor_stale_s = 0.0001\ninvalid_frame_limit = 3",
            ),
            "safety.sensor_stale_s",
        ),
        (
            (
                "invalid_frame_limit = 3",
                "sensor_stale_s = 60.0\ninvalid_frame_limit = 3",
            ),
            "safety.sensor_stale_s",
        ),
        (
            (
                "encoder_counts_per_rev = 980",
                "encoder_counts_per_rev = 980\ncommand_timeout_s = 0.001",
            ),
            "plant.command_timeout_s",
        ),
        (
            ("max_late_s = 0.05 ", "max_late_s = -1.0 "),
            "safety.deadline.max_late_s",
        ),
        (
            ("window_s = 1.0", "window_s = 100.0"),
            "safety.deadline.window_s",
        ),
    ] {
        let e = scenario(1000, &[edit]).expect_err(&format!("{:?} was accepted", edit.1));
        assert!(
            e.contains("f18.toml") && e.contains(field) && e.contains(" s "),
            "{field}: the message must name the field and the unit (s): {e}"
        );
    }
}

#[test]
fn f18_a_key_in_cycles_is_refused_naming_its_replacement() {
    for (edit, new) in [
        (
            (
                "invalid_frame_limit = 3",
                "sensor_stale_cycles = 100\ninvalid_frame_limit = 3",
            ),
            "safety.sensor_stale_s",
        ),
        (
            (
                "encoder_counts_per_rev = 980",
                "encoder_counts_per_rev = 980\ncommand_timeout_periods = 100",
            ),
            "plant.command_timeout_s",
        ),
    ] {
        let e = scenario(1000, &[edit]).expect_err(&format!("{:?} was accepted", edit.1));
        assert!(e.contains(new), "the message must name {new}: {e}");
    }
}
