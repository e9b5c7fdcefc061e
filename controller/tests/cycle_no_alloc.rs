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

/// Service mode: the loop's side takes a `start` (approach and trajectory plans prepared off
/// the loop, handed over through the wait-free ring), runs the approach, switches to the
/// trajectory once the arm is there, and then a `hold` — all without allocating. The frames
/// follow the commanded reference (a perfect plant), so the approach arrives.
#[test]
fn a_start_and_a_hold_picked_up_by_the_service_loop_allocate_nothing() {
    use controller::service::{Change, ChangeKind, Preparer, ServiceLoop, Shared};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    let s = Scenario::builtin(scenarios::DEFAULT_SCENARIO).unwrap();
    let mut cycle = ControllerCycle::from_scenario(&s).unwrap();
    cycle.park();
    let preparer = Preparer::new(&s, "default").unwrap();
    let shared = Arc::new(Shared::default());
    let (mut change_tx, change_rx) = rtrb::RingBuffer::new(controller::service::CHANGE_RING);
    let (retired_tx, mut retired_rx) = rtrb::RingBuffer::new(controller::service::RETIRED_RING);
    let (event_tx, _event_rx) = rtrb::RingBuffer::new(controller::service::EVENT_RING);
    let mut service = ServiceLoop::new(change_rx, retired_tx, event_tx, Arc::clone(&shared));
    let mut events = EventLog::with_capacity(4096);
    let stop_flag = AtomicBool::new(false);
    let period_ns = s.timing.period_ns();
    let mut frame = SensorFrame::zeroed();
    // Start 0.1 rad away from the trajectory's start: the approach has to move.
    frame.q = [s.plant.initial_q[0] + 0.1, s.plant.initial_q[1]];
    let (approach, track, target, min_cycles) = preparer
        .start_plans("default", None, frame.q)
        .expect("the default trajectory is accepted");
    let mut start = Change::bare(ChangeKind::Start);
    start.first = Some(approach);
    start.then = Some(track);
    start.target = target;
    start.min_approach_cycles = min_cycles;
    let mut hold = Change::bare(ChangeKind::Hold);
    hold.first = Some(preparer.hold_plan(None).unwrap());
    let mut k = 0u64;
    let mut step = |cycle: &mut ControllerCycle,
                    service: &mut ServiceLoop,
                    events: &mut EventLog,
                    frame: &mut SensorFrame| {
        k += 1;
        frame.header.sequence = k;
        frame.header.sample_time_ns = k * period_ns;
        let now = k * period_ns + 1_000;
        service.at_boundary(cycle, now, events, &stop_flag);
        let out = cycle.step(k as f64 * 1e-3, now, Some(frame), events);
        // A perfect plant: the next frame is where the law's joint reference is.
        if out.flags & ipc_types::command_flags::ENABLE != 0 {
            frame.q = [out.q_ref[0], out.q_ref[1]];
        }
        let mut cmd = out.command(k, now);
        service.on_command(&mut cmd);
        service.after_cycle(cycle, &out, Some(frame), false, 0, true, now, k, events);
    };
    for _ in 0..10 {
        step(&mut cycle, &mut service, &mut events, &mut frame);
    }
    assert_eq!(shared.state(), ipc_types::ServiceState::Braked);
    change_tx.push(start).unwrap();
    let mut states = Vec::with_capacity(8);
    let before = allocations();
    for _ in 0..(min_cycles + 2_000) {
        step(&mut cycle, &mut service, &mut events, &mut frame);
        let st = shared.state();
        if states.last() != Some(&st) && states.len() < states.capacity() {
            states.push(st);
        }
    }
    let after_start = allocations() - before;
    change_tx.push(hold).unwrap();
    let before = allocations();
    for _ in 0..100 {
        step(&mut cycle, &mut service, &mut events, &mut frame);
    }
    let after_hold = allocations() - before;
    use ipc_types::ServiceState::{Approaching, Holding, Running};
    assert_eq!(
        states,
        [Approaching, Running],
        "the start ran its approach, then the trajectory"
    );
    assert_eq!(shared.state(), Holding);
    assert_eq!(shared.applied.load(Ordering::Relaxed), 2);
    assert_eq!(
        after_start, 0,
        "taking a start and switching to its trajectory allocated"
    );
    assert_eq!(after_hold, 0, "taking a hold allocated");
    // The old plans came back to be dropped here, off the loop.
    let mut retired = 0;
    while retired_rx.pop().is_ok() {
        retired += 1;
    }
    assert_eq!(
        retired, 3,
        "the parked law, the approach and the trajectory"
    );
}

/// Service mode runs for days on a log allocated once: events past the log's capacity keep
/// reaching the event ring (the publisher and events.jsonl), in order, none lost, and the
/// forgetting that makes room allocates nothing. (Before, a full log stopped forwarding.)
#[test]
fn events_past_the_log_capacity_are_still_forwarded_without_allocating() {
    use armloop_rt::{DriveEvent, Event, EventSource};
    use controller::service::{ServiceLoop, Shared};
    use std::sync::Arc;

    let s = Scenario::builtin(scenarios::DEFAULT_SCENARIO).unwrap();
    let mut cycle = ControllerCycle::from_scenario(&s).unwrap();
    cycle.park();
    let shared = Arc::new(Shared::default());
    let (_change_tx, change_rx) = rtrb::RingBuffer::new(controller::service::CHANGE_RING);
    let (retired_tx, _retired_rx) = rtrb::RingBuffer::new(controller::service::RETIRED_RING);
    let (event_tx, mut event_rx) = rtrb::RingBuffer::new(controller::service::EVENT_RING);
    let mut service = ServiceLoop::new(change_rx, retired_tx, event_tx, shared);
    const CAPACITY: usize = 16;
    const EVENTS: u64 = 1_000;
    let mut events = EventLog::with_capacity(CAPACITY);
    let period_ns = s.timing.period_ns();
    let mut frame = SensorFrame::zeroed();
    frame.q = s.plant.initial_q;
    let mut received = Vec::with_capacity(EVENTS as usize + 64);
    let mut alloc_in_loop = 0;
    for k in 1..=EVENTS {
        frame.header.sequence = k;
        frame.header.sample_time_ns = k * period_ns;
        let now = k * period_ns + 1_000;
        let before = allocations();
        let out = cycle.step(k as f64 * 1e-3, now, Some(&frame), &mut events);
        events.push(Event {
            t_ns: 1_000_000 + k,
            source: EventSource::Driver,
            kind: DriveEvent::CommandStale.into(),
            reason: "test",
            value: 0.0,
        });
        service.after_cycle(
            &mut cycle,
            &out,
            Some(&frame),
            false,
            0,
            true,
            now,
            k,
            &mut events,
        );
        alloc_in_loop += allocations() - before;
        // The service thread drains the ring (it may lag: every 10th cycle here).
        if k % 10 == 0 {
            while let Ok(e) = event_rx.pop() {
                received.push(e.t_ns);
            }
        }
    }
    while let Ok(e) = event_rx.pop() {
        received.push(e.t_ns);
    }
    let ours: Vec<u64> = received.into_iter().filter(|t| *t > 1_000_000).collect();
    let expected: Vec<u64> = (1..=EVENTS).map(|k| 1_000_000 + k).collect();
    assert_eq!(ours, expected, "events were lost or reordered");
    assert_eq!(events.dropped(), 0, "the log overflowed");
    assert!(events.forgotten() > 0 && events.events().len() <= CAPACITY);
    assert_eq!(alloc_in_loop, 0, "forwarding and forgetting allocated");
}
