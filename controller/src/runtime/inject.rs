//! Faults the controller injects on purpose, for the fault-injection tests of the plant side:
//! a seam the daemon's loop calls at two points (start-up, and each command just before it is
//! sent), so the loop body and the controller cycle know nothing of them.
//!
//! Who may inject (finding 12): the controller cannot tell an emulated arm from a real one by
//! its frames, so every injection is refused unless the process that serves its sensor frames
//! registered its iceoryx2 node as the emulator (role `plant-emulator`): a hardware driver
//! registers as `hw-driver-<backend>` and refuses injection itself. The check runs at start,
//! before the first command, against the pid the plant's first frame names. A process that
//! lies about its role runs as the daemons' own user, which the threat model leaves out of
//! scope (README, Access model).

use crate::cycle::{ControllerCycle, CycleOutput};
use crate::error::ControllerError;
use armloop_rt::{Event, EventLog};
use ipc_types::{command_flags, CommandFrame};

/// The node role of the only plant fault injection may be used against.
pub const EMULATOR_ROLE: &str = "plant-emulator";

/// Where an injected panic happens.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PanicSite {
    /// In the real-time loop, right after the cycle (the law) ran.
    #[default]
    Loop,
    /// In a thread of its own (not the loop), as a panic of the telemetry writer or the peer
    /// watch would.
    Thread,
}

/// Cycles that carry `REARM` after a `--rearm` start.
const REARM_CYCLES: u64 = 10;

/// Faults the controller injects on purpose, for fault-injection tests of the plant side.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultInjection {
    /// From this cycle on, every command carries a NaN torque (the plant must reject them).
    pub nan_command_after_cycles: Option<u64>,
    /// Explicit re-arm: the first commands carry `REARM`, releasing a brake the plant latched
    /// under a previous controller (event `rearmed`).
    pub rearm: bool,
    /// From this cycle on, panic (where `panic_in` says).
    pub panic_after_cycles: Option<u64>,
    /// Where the injected panic happens.
    pub panic_in: PanicSite,
    /// At this cycle, the loop thread alone sleeps for `stall_ms` (the process and its other
    /// threads go on): what a stalled loop looks like to systemd's watchdog.
    pub stall_after_cycles: Option<u64>,
    /// How long the injected stall lasts (ms).
    pub stall_ms: u64,
}

impl FaultInjection {
    /// The injection flags set, as the command line names them (`--rearm` is no fault).
    fn flags(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.nan_command_after_cycles.is_some() {
            v.push("--inject-nan-command-after");
        }
        if self.panic_after_cycles.is_some() {
            v.push("--inject-panic-after");
        }
        if self.stall_after_cycles.is_some() {
            v.push("--inject-stall-after");
        }
        v
    }

    /// Refuses any injection unless the process `plant_pid` (the sender of the plant's first
    /// frame) is the emulator serving `arm` (see the module documentation).
    pub(crate) fn check_plant(&self, arm: &str, plant_pid: u32) -> Result<(), ControllerError> {
        let flags = self.flags();
        if flags.is_empty() {
            return Ok(());
        }
        let role = ipc_types::list_nodes()
            .into_iter()
            .find(|n| n.alive && n.arm() == arm && n.pid == plant_pid as i32)
            .map(|n| n.role().to_string());
        match role.as_deref() {
            Some(EMULATOR_ROLE) => Ok(()),
            other => Err(ControllerError::InjectionRefused {
                flags: flags.join(", "),
                plant: format!(
                    "{} (pid {plant_pid})",
                    other.unwrap_or("an unregistered process")
                ),
            }),
        }
    }

    /// Starts the side thread of a `--inject-panic-in thread` run: it panics once the loop
    /// would have run `panic_after_cycles` cycles of `period_ns`.
    pub(crate) fn start_side_panic(&self, period_ns: u64) -> Result<(), ControllerError> {
        let (Some(n), PanicSite::Thread) = (self.panic_after_cycles, self.panic_in) else {
            return Ok(());
        };
        std::thread::Builder::new()
            .name("controller-injected".to_string())
            .spawn(move || {
                std::thread::sleep(std::time::Duration::from_nanos(n.saturating_mul(period_ns)));
                panic!("injected panic in a controller thread that is not the loop");
            })
            .map_err(armloop_rt::RtError::Thread)?;
        Ok(())
    }

    /// Before the loop: a re-arm start tolerates the plant's latched brake for the first
    /// frames, and says so in the event log.
    pub(crate) fn on_start(&self, cycle: &mut ControllerCycle, now_ns: u64, events: &mut EventLog) {
        if self.rearm {
            cycle.expect_rearm(REARM_CYCLES as u32 + 10);
            events.push(Event {
                t_ns: now_ns,
                source: armloop_rt::EventSource::Controller,
                kind: armloop_rt::EventKind::Rearmed,
                reason:
                    "started with --rearm: the first commands release a brake the plant latched",
                value: 0.0,
            });
        }
    }

    /// The command of loop cycle `cycles` (counted from 0), `out` the cycle's decision: adds
    /// `REARM` to the first enabled commands, poisons the torque from the given cycle on, or
    /// stalls the loop thread once (a sleep: allocation-free).
    pub(crate) fn on_command(&self, cycles: u64, out: &CycleOutput, cmd: &mut CommandFrame) {
        if self.rearm && cycles < REARM_CYCLES && out.flags & command_flags::ENABLE != 0 {
            cmd.flags |= command_flags::REARM;
        }
        if self.nan_command_after_cycles.is_some_and(|n| cycles >= n) {
            cmd.tau[0] = f64::NAN;
        }
        if self.panic_in == PanicSite::Loop && self.panic_after_cycles.is_some_and(|n| cycles >= n)
        {
            panic!("injected panic in the controller's real-time loop");
        }
        if self.stall_after_cycles == Some(cycles) {
            std::thread::sleep(std::time::Duration::from_millis(self.stall_ms));
        }
    }
}
