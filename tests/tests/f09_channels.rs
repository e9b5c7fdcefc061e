//! Finding 9: "exactly one publisher" is enforced. A command service that someone else created
//! with room for a second publisher is refused at start by both real daemons, and the plant
//! takes commands only from the verified controller (identified by iceoryx2's own publisher
//! identity, not by the `sender_pid` a payload claims).

use armloop_tests::*;
use ipc_types::iceoryx2::prelude::*;
use ipc_types::{command_flags, CommandFrame};
use std::time::Duration;

#[test]
fn f09_precreated_command_service_with_two_publishers_is_refused() {
    let _s = serial();
    let arm = "f09-two";
    // The test-only creator: what a misconfigured tool or another build could leave behind.
    let node = NodeBuilder::new()
        .config(&armloop_ipc_config())
        .create::<ipc::Service>()
        .expect("creator node");
    let name = ServiceName::new(&format!("hil/{arm}/command")).unwrap();
    let _service = node
        .service_builder(&name)
        .publish_subscribe::<CommandFrame>()
        .max_publishers(2)
        .max_subscribers(4)
        .history_size(1)
        .subscriber_max_buffer_size(16)
        .enable_safe_overflow(true)
        .create()
        .expect("the creator makes hil/<arm>/command with room for 2 publishers");

    let dir = scratch("f09_two_publishers");
    let scenario = default_scenario_with_arm(&dir, arm);
    for (who, cmd) in [
        (
            "plant-emulator",
            plant_command(&scenario, &dir.join("plant")),
        ),
        (
            "controller",
            controller_command(&scenario, &dir.join("ctl")),
        ),
    ] {
        let stderr = refused_at_start(cmd, Duration::from_secs(5)).unwrap_or_else(|e| {
            panic!("{who} accepted a pre-created hil/{arm}/command with room for 2 publishers: {e}")
        });
        for needle in [
            &format!("hil/{arm}/command") as &str,
            "max_publishers",
            "found 2",
            "expected 1",
        ] {
            assert!(
                stderr.contains(needle),
                "{who}'s error lacks `{needle}`:\n{stderr}"
            );
        }
    }
}

#[test]
fn f09_commands_from_a_publisher_that_is_not_the_controller_are_refused() {
    let _s = serial();
    let arm = "f09-id";
    let dir = scratch("f09_not_the_controller");
    let scenario = default_scenario_with_arm(&dir, arm);
    let out = dir.join("plant");
    let mut plant = Daemon(
        plant_command(&scenario, &out)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_millis(1500));

    // A tool on the arm's command channel (not the controller) forging a controller's payload:
    // ENABLE|REARM, a valid torque, a sender_pid of its choosing.
    let node = NodeBuilder::new()
        .name(&NodeName::new(&format!("bench-ping/{arm}")).unwrap())
        .config(&armloop_ipc_config())
        .create::<ipc::Service>()
        .expect("intruder node");
    let service = ipc_types::open_service::<CommandFrame>(&node, arm).expect("command service");
    let publisher = service.publisher_builder().create().expect("publisher");
    for seq in 1..=500u64 {
        let mut c = CommandFrame::zeroed();
        c.header.sequence = seq;
        c.header.sender_pid = 1;
        c.header.sample_time_ns = monotonic_ns();
        c.header.publish_time_ns = monotonic_ns();
        c.flags = command_flags::ENABLE | command_flags::REARM;
        c.tau = [0.5, 0.0];
        publisher.send_copy(c).expect("send");
        std::thread::sleep(Duration::from_millis(2));
    }
    drop(publisher);
    plant.stop();
    let report = read_json(&out.join("plant-report.json"));
    assert_eq!(
        num(&report, "driver.command_frames"),
        0.0,
        "the plant applied commands from `bench-ping/{arm}`, which is not the controller: {}",
        report["driver"]
    );
    assert!(
        num(&report, "driver.commands_from_others") > 0.0,
        "the intruder's commands were not seen (and refused) at all: {}",
        report["driver"]
    );
    let rearmed = events(&report, "driver.events")
        .into_iter()
        .filter(|(_, kind, _)| kind == "rearmed")
        .count();
    assert_eq!(
        rearmed, 0,
        "a REARM from a non-controller publisher was taken"
    );
}
