//! A whole `ControllerCycle::step` (watchdog, velocity estimate, trajectory, law) allocates
//! nothing after start-up: counted with a global allocator that counts this thread's calls.
//! (The daemon's loop, IPC included, is covered by `rt.allocations_in_loop` in its report.)

use armloop_rt::EventLog;
use controller::ControllerCycle;
use ipc_types::SensorFrame;
use scenarios::Scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: defers to the system allocator; only adds a thread-local counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `cycles` cycles of `s` on a plant that follows the reference loosely, with a stale
/// stretch (no new frame for 5 cycles) in the middle, and returns the allocations counted.
fn allocations_in(s: &Scenario, cycles: u64) -> u64 {
    // This plant drifts away from the reference on purpose; the scenario's tracking-error
    // limit would brake it, and this test is about a law that runs.
    let mut s = s.clone();
    s.safety.limits = scenarios::LimitsConfig {
        // A worm-motor law needs its motor limit to be built at all.
        motor_torque_max: s.safety.limits.motor_torque_max,
        ..Default::default()
    };
    let s = &s;
    let mut cycle = ControllerCycle::from_scenario(s).expect("the scenario builds");
    let mut events = EventLog::with_capacity(4096);
    let period_ns = s.timing.period_ns();
    let mut frame = SensorFrame::zeroed();
    frame.q = s.plant.initial_q;
    // Start-up: the first cycles may size nothing, but run them outside the count anyway.
    for k in 1..=10u64 {
        frame.header.sequence = k;
        frame.header.sample_time_ns = k * period_ns;
        cycle.step(
            k as f64 * 1e-3,
            k * period_ns + 1_000,
            Some(&frame),
            &mut events,
        );
    }
    let before = allocations();
    let mut seq = 10u64;
    let mut enabled = 0u64;
    for k in 11..11 + cycles {
        let stale = (500..505).contains(&k);
        if !stale {
            seq += 1;
            frame.header.sequence = seq;
            frame.header.sample_time_ns = k * period_ns;
            frame.q[0] += 1e-4;
        }
        let t_s = k as f64 * period_ns as f64 * 1e-9;
        let out = cycle.step(t_s, k * period_ns + 1_000, Some(&frame), &mut events);
        assert!(out.tau.iter().all(|v| v.is_finite()));
        enabled += u64::from(out.flags & ipc_types::command_flags::ENABLE != 0);
    }
    let allocated = allocations() - before;
    // The law really ran (not a braking shortcut) on almost every cycle.
    assert!(
        enabled * 10 >= cycles * 9,
        "{}: only {enabled} of {cycles} cycles ran the law",
        s.name
    );
    allocated
}

#[test]
fn a_whole_cycle_of_the_default_scenario_allocates_nothing() {
    let s = Scenario::builtin(scenarios::DEFAULT_SCENARIO).unwrap();
    assert_eq!(
        allocations_in(&s, 10_000),
        0,
        "ControllerCycle::step allocated"
    );
}

#[test]
fn every_shipped_scenario_cycle_allocates_nothing() {
    for (name, _) in scenarios::BUILTIN_SCENARIOS {
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(
            allocations_in(&s, 2_000),
            0,
            "scenario {name}: ControllerCycle::step allocated"
        );
    }
}

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > before && v.capacity() >= 16);
}
