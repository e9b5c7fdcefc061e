//! The guided-motion law fed from a whole sensor frame (encoders, strain gauges, armature
//! currents, handle force, dead-man bit): builds the law's input, runs one step, and records
//! the cycle's events (`force_over_max`, `deadman_released`, `force_below_min`,
//! `direction_blocked`) in the controller's EventLog without allocating.

use super::{ReedmanGuided, ReedmanInput, ReedmanOutput};
use arm_model::{IkError, Vec2};
use armloop_rt::{Event, EventLog};
use ipc_types::{sensor_status, SensorFrame};

/// One cycle of `law` on sensor frame `f` with the estimated joint rates `dq`.
pub fn step_on_frame(
    law: &mut ReedmanGuided,
    f: &SensorFrame,
    dq: Vec2,
    dt: f64,
    now_ns: u64,
    events: &mut EventLog,
) -> Result<ReedmanOutput, IkError> {
    let input = ReedmanInput {
        q: Vec2::new(f.q[0], f.q[1]),
        dq,
        tau_act: Vec2::new(f.tau_act[0], f.tau_act[1]),
        motor_current: f.motor_current,
        handle_force: Vec2::new(f.handle_force[0], f.handle_force[1]),
        deadman_closed: f.has(sensor_status::DEADMAN_CLOSED),
    };
    let out = law.step(&input, dt)?;
    let force = input.handle_force.norm();
    for (kind, reason) in out.events.list().into_iter().flatten() {
        events.push(Event {
            t_ns: now_ns,
            source: "controller",
            kind,
            reason,
            value: force,
        });
    }
    Ok(out)
}
