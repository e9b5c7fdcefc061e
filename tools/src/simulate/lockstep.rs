//! The offline schedule around the one driver tick: plant and controller in lockstep on a
//! simulated clock, the controller's cycle being the driver core's [`Port`]. Both
//! `armloop simulate` and the paper runs step through this, so offline runs and the daemons
//! differ only in timing, by construction.
//!
//! Plant tick k at `T0_NS + k T` samples the sensors, applies the commands that arrived since
//! tick k−1 and holds them until tick k+1; controller cycle k runs on the frame of tick k,
//! `controller_phase` T later with the timer trigger (its command is applied from tick k+1),
//! or at once within tick k with `trigger = "sensor"` (the tick waits for that command).

use crate::error::ToolError;
use armloop_rt::{EventLog, SimulatedClock};
use controller::{ControllerCycle, CycleOutput};
use hw_driver::{CoreConfig, DriverCore, Hardware, Port, TickTime, INVALID_COMMAND_LIMIT, T0_NS};
use ipc_types::{CommandFrame, SensorFrame};
use scenarios::{Scenario, TriggerMode};

/// The controller side of the lockstep, as the driver core sees it.
pub struct ControllerPort<'a> {
    cycle: &'a mut ControllerCycle,
    events: &'a mut EventLog,
    /// Sensor trigger: the cycle runs inside the tick, on the frame just published.
    in_tick: bool,
    pending: Option<CommandFrame>,
    /// Commands sent so far (the last one's sequence number).
    pub command_sequence: u64,
    t_s: f64,
    release_ns: u64,
    /// The sensor frame published in the current tick, if any.
    pub frame: Option<SensorFrame>,
    out: Option<CycleOutput>,
}

impl ControllerPort<'_> {
    /// Controller cycle on this tick's frame: its command is sent (pending for the plant).
    fn run_cycle(&mut self) {
        if let Some(f) = &self.frame {
            self.cycle.observe_sequence(f.header.sequence);
        }
        let out = self
            .cycle
            .step(self.t_s, self.release_ns, self.frame.as_ref(), self.events);
        self.command_sequence += 1;
        let mut cmd = out.command(self.command_sequence, self.release_ns);
        cmd.header.publish_time_ns = self.release_ns;
        self.pending = Some(cmd);
        self.out = Some(out);
    }

    /// The controller cycle (fault, watchdog, names).
    pub fn cycle(&self) -> &ControllerCycle {
        self.cycle
    }
}

impl Port for ControllerPort<'_> {
    fn publish(&mut self, frame: &SensorFrame) {
        self.frame = Some(*frame);
        if self.in_tick {
            self.run_cycle();
        }
    }

    fn next_command(&mut self) -> Option<CommandFrame> {
        self.pending.take()
    }
}

/// One controller cycle of the lockstep, with when it ran.
#[derive(Debug, Clone, Copy)]
pub struct LockstepCycle {
    /// What the cycle decided.
    pub out: CycleOutput,
    /// Scenario time (s).
    pub t_s: f64,
    /// The cycle's release (ns, simulated clock).
    pub release_ns: u64,
}

/// Plant behind the driver core and controller cycle, stepped together.
pub struct Lockstep<'a, H: Hardware> {
    /// The driver core (the plant, its watchdog and events).
    pub core: DriverCore<H, SimulatedClock>,
    /// The controller side.
    pub port: ControllerPort<'a>,
    period_ns: u64,
    phase_ns: u64,
}

fn plant_err(e: impl std::fmt::Display) -> ToolError {
    ToolError::RunFailed(format!("plant: {e}"))
}

impl<'a, H: Hardware> Lockstep<'a, H> {
    /// The lockstep of `scenario` for plant `hw` and controller `cycle` (its events go to
    /// `events`).
    pub fn new(
        hw: H,
        scenario: &Scenario,
        cycle: &'a mut ControllerCycle,
        events: &'a mut EventLog,
    ) -> Result<Self, ToolError> {
        let period_ns = scenario.timing.period_ns();
        let in_tick = scenario.timing.trigger == TriggerMode::Sensor;
        let cfg = CoreConfig {
            period_ns,
            command_timeout_ns: scenario.plant.command_timeout_ns(),
            invalid_command_limit: INVALID_COMMAND_LIMIT,
            sender_pid: 0,
        };
        let core =
            DriverCore::start(hw, SimulatedClock { now_ns: T0_NS }, cfg).map_err(plant_err)?;
        Ok(Self {
            core,
            port: ControllerPort {
                cycle,
                events,
                in_tick,
                pending: None,
                command_sequence: 0,
                t_s: 0.0,
                release_ns: 0,
                frame: None,
                out: None,
            },
            period_ns,
            phase_ns: if in_tick {
                0
            } else {
                (scenario.timing.controller_phase * period_ns as f64) as u64
            },
        })
    }

    /// Plant tick `k` and controller cycle `k` on its frame.
    pub fn step(&mut self, k: u64) -> Result<LockstepCycle, ToolError> {
        let tick_ns = T0_NS + k * self.period_ns;
        self.core.clock_mut().now_ns = tick_ns;
        let p = &mut self.port;
        p.t_s = k as f64 * self.period_ns as f64 * 1e-9;
        p.release_ns = tick_ns + self.phase_ns;
        p.frame = None;
        p.out = None;
        let at = TickTime {
            release_ns: tick_ns,
            skipped: 0,
        };
        self.core.tick(at, &mut self.port).map_err(plant_err)?;
        if !self.port.in_tick || self.port.out.is_none() {
            self.port.run_cycle();
        }
        let out = self
            .port
            .out
            .ok_or_else(|| ToolError::RunFailed("the controller cycle did not run".to_string()))?;
        Ok(LockstepCycle {
            out,
            t_s: self.port.t_s,
            release_ns: self.port.release_ns,
        })
    }
}
