//! Faults the controller injects on purpose, for the fault-injection tests of the plant side:
//! a seam the daemon's loop calls at two points (start-up, and each command just before it is
//! sent), so the loop body and the controller cycle know nothing of them.

use crate::cycle::{ControllerCycle, CycleOutput};
use armloop_rt::{Event, EventLog};
use ipc_types::{command_flags, CommandFrame};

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
}

impl FaultInjection {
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
    /// `REARM` to the first enabled commands, or poisons the torque from the given cycle on.
    pub(crate) fn on_command(&self, cycles: u64, out: &CycleOutput, cmd: &mut CommandFrame) {
        if self.rearm && cycles < REARM_CYCLES && out.flags & command_flags::ENABLE != 0 {
            cmd.flags |= command_flags::REARM;
        }
        if self.nan_command_after_cycles.is_some_and(|n| cycles >= n) {
            cmd.tau[0] = f64::NAN;
        }
    }
}
