//! The event services of the sensor-triggered mode: a notification wakes the waiting side, a
//! stale one can be drained, and a wait without one returns empty (no time is asserted).

use ipc_types::{create_node, event_service_name, EventKind, EventSignal, EventWait};

#[test]
fn a_notification_wakes_the_listener_and_draining_forgets_it() {
    let arm = format!("evtest-{}", std::process::id());
    let node = create_node("event-test", &arm).unwrap();
    let wait = EventWait::attach(&node, &arm, EventKind::SensorEvent).unwrap();
    let signal = EventSignal::attach(&node, &arm, EventKind::SensorEvent).unwrap();
    assert_eq!(wait.wait(1_000_000), 0, "nothing was notified yet");
    assert!(signal.notify());
    assert!(wait.wait(1_000_000_000) >= 1);
    assert!(signal.notify());
    assert!(wait.drain() >= 1);
    assert_eq!(wait.drain(), 0);
}

#[test]
fn event_services_are_named_per_arm() {
    assert_eq!(
        event_service_name("arm0", EventKind::SensorEvent),
        "hil/arm0/sensor_event"
    );
    assert_eq!(
        event_service_name("arm0", EventKind::CommandEvent),
        "hil/arm0/command_event"
    );
}
