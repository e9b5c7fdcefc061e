//! The emulator keeps the `Hardware` contract: the conformance suite of hw-driver against the
//! rigid arm, the Micro-Box rig and the dual- and single-worm rigs of paper 000, each built
//! through the plant registry as the scenarios name them.

use armloop_rt::alloc_guard::CountingAllocator;
use hw_driver::conformance::{self, SuiteConfig};
use hw_driver::{sensors, Hardware};
use plant_emulator::{registry, EmulatedPlant};
use scenarios::Scenario;

// The no-alloc clause is checked with the counting allocator, as in the plant binary.
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn passes(name: &str) -> Box<dyn EmulatedPlant> {
    let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    let cfg = SuiteConfig {
        period_ns: s.timing.period_ns(),
        reads: 20,
        ..SuiteConfig::default()
    };
    let build = || registry::build(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    let report = conformance::run(build, &cfg);
    assert!(report.passed(), "{name}:\n{report}");
    let hw = build();
    assert_eq!(
        hw.model(),
        s.plant.model,
        "{name}: the registry built another model"
    );
    hw
}

#[test]
fn the_rigid_arm_keeps_the_contract() {
    let hw = passes(scenarios::DEFAULT_SCENARIO);
    assert!(!hw.capabilities().has(sensors::JOINT_TORQUE));
}

#[test]
fn the_microbox_rig_keeps_the_contract() {
    let hw = passes("microbox-method1");
    assert!(hw.capabilities().has(sensors::MOTOR_CURRENT));
}

#[test]
fn the_dual_worm_rig_keeps_the_contract() {
    let hw = passes("reedman-pointer");
    let caps = hw.capabilities();
    assert!(caps.has(sensors::JOINT_TORQUE | sensors::HANDLE_FORCE | sensors::DEADMAN));
    assert!(!caps.has(sensors::JOINT_VELOCITY));
}

#[test]
fn the_single_worm_rig_keeps_the_contract() {
    passes("reedman-single-worm");
}
