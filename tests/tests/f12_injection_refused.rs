//! Finding 12 with the real controller binary: its hidden fault-injection flags are refused
//! unless the process that serves its sensor frames registered as the emulator. The "real"
//! plant here is hw-driver's own driver loop serving the mock backend under a hardware
//! driver's node role (`hw-driver-mock`), in this test process, over real iceoryx2.
//! The plant side's rule (a backend not declared emulated refuses every injection) is
//! `plant_emulator::fault_injection`'s unit test `f12_injection_is_refused_for_a_real_backend`.

use armloop_tests::*;
use hw_driver::{mock::MockHardware, run_driver, DriverConfig, INVALID_COMMAND_LIMIT};
use std::process::Command;

const ARM: &str = "f12-real";

#[test]
fn f12_the_controller_refuses_fault_injection_unless_its_plant_is_the_emulator() {
    let _s = serial();
    let dir = scratch("f12_real");
    let scenario = default_scenario_with_arm(&dir, ARM);
    let text = tolerant_of_host_stalls(&std::fs::read_to_string(&scenario).unwrap(), false)
        .replacen("[timing]", "[timing]\nduration_s = 3", 1);
    std::fs::write(&scenario, text).unwrap();

    let stop = armloop_rt::TerminationFlag::detached();
    let driver_stop = stop.clone();
    let driver = std::thread::spawn(move || {
        let cfg = DriverConfig {
            arm_name: ARM.to_string(),
            role: "hw-driver-mock".to_string(),
            period_ns: 1_000_000,
            command_timeout_ns: 100_000_000,
            invalid_command_limit: INVALID_COMMAND_LIMIT,
            rt: armloop_rt::RtRequest {
                fifo_priority: None,
                cpu: None,
                lock_memory: false,
                hold_cpu_dma_latency: false,
                housekeeping_cpus: None,
            },
            max_ticks: Some(20_000),
        };
        run_driver(MockHardware::new(), &cfg, &driver_stop)
    });
    let cases: [&[&str]; 3] = [
        &["--inject-nan-command-after", "100"],
        &["--inject-panic-after", "100"],
        &["--inject-stall-after", "100"],
    ];
    let mut failures = Vec::new();
    for flags in cases {
        let out = Command::new(bin("controller"))
            .args(["--scenario", scenario.to_str().unwrap()])
            .args(flags)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        if out.status.code() != Some(2)
            || !stderr.contains("fault injection")
            || !stderr.contains("hw-driver-mock")
        {
            failures.push(format!(
                "{flags:?}: exit {:?}, stderr:\n{stderr}",
                out.status.code()
            ));
        }
    }
    stop.raise();
    let _ = driver.join();
    assert!(
        failures.is_empty(),
        "fault injection against a plant that is not the emulator must be refused at start (exit 2, naming the plant's role):\n{}",
        failures.join("\n")
    );
}

#[test]
fn f12_no_injection_flag_is_shown_in_help() {
    for (bin_name, args) in [
        ("controller", &["--help"][..]),
        ("plant-emulator", &["run", "--help"][..]),
    ] {
        let out = Command::new(bin(bin_name)).args(args).output().unwrap();
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{bin_name} --help failed");
        assert!(
            !help.contains("inject"),
            "{bin_name}'s help shows an injection flag:\n{help}"
        );
    }
}
