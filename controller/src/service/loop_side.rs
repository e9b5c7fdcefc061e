//! The service mode's half on the real-time loop: at each cycle boundary it takes at most one
//! prepared [`Change`] from a wait-free ring and applies it (plans are swapped by moving
//! pointers; the old ones go back on a second ring, to be dropped off the loop), adds `REARM`
//! to the first commands after a re-arm, switches from the approach to the trajectory once
//! the arm is there, and stores its state for the service thread. Allocation-free.

use super::shared::Shared;
use crate::cycle::{ControllerCycle, CycleOutput};
use crate::plan::Plan;
use armloop_rt::{Event, EventLog};
use ipc_types::{command_flags, CommandFrame, SensorFrame, ServiceState};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// What a change asks of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChangeKind {
    /// Run `first` (the hold law) from now on.
    Hold,
    /// Run `first` (the approach) until the arm rests at `target`, then `then` (the trajectory).
    Start,
    /// The operator's stop.
    Stop,
    /// Clear the latched fault, then run `first` (the hold law) with `REARM` commands.
    Rearm,
}

/// One change prepared off the loop.
#[derive(Debug)]
pub struct Change {
    pub kind: ChangeKind,
    pub first: Option<Plan>,
    pub then: Option<Plan>,
    /// Where the approach ends (rad): the trajectory's first joint reference.
    pub target: [f64; 2],
    /// Cycles the approach takes at least (its speed profile's length).
    pub min_approach_cycles: u64,
}

impl Change {
    /// A change of `kind` without plans (a stop).
    pub fn bare(kind: ChangeKind) -> Self {
        Self {
            kind,
            first: None,
            then: None,
            target: [0.0; 2],
            min_approach_cycles: 0,
        }
    }
}

/// The approach has arrived when every joint is this close to its target (rad).
/// ASSUMPTION: 0.02 rad, three counts of the Micro-Box's 980-count encoder; the trajectory
/// then starts from within it (a small step the law's first cycles close).
pub const ARRIVED_RAD: f64 = 0.02;
/// ... and its estimated rate is below this (rad/s). ASSUMPTION: 0.5 rad/s, a tenth of what
/// one encoder count per cycle reads as at 1 kHz on the Micro-Box (6.4 rad/s): a hold law
/// dithering between two counts passes, a joint still on its way does not.
pub const ARRIVED_RAD_S: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Hold,
    Approach,
    Track,
}

/// The loop's side of service mode.
pub struct ServiceLoop {
    inbox: rtrb::Consumer<Change>,
    retired: rtrb::Producer<Plan>,
    events_out: rtrb::Producer<Event>,
    shared: Arc<Shared>,
    mode: Mode,
    pending: Option<Plan>,
    target: [f64; 2],
    min_approach_cycles: u64,
    approach_cycles: u64,
    rearm_left: u32,
    forwarded: usize,
    frames_lost_before: u64,
    misses: u64,
    last_sequence: u64,
}

impl ServiceLoop {
    /// The loop's side, on the three rings and the shared state.
    pub fn new(
        inbox: rtrb::Consumer<Change>,
        retired: rtrb::Producer<Plan>,
        events_out: rtrb::Producer<Event>,
        shared: Arc<Shared>,
    ) -> Self {
        Self {
            inbox,
            retired,
            events_out,
            shared,
            mode: Mode::Hold,
            pending: None,
            target: [0.0; 2],
            min_approach_cycles: 0,
            approach_cycles: 0,
            rearm_left: 0,
            forwarded: 0,
            frames_lost_before: 0,
            misses: 0,
            last_sequence: 0,
        }
    }

    /// At a cycle boundary, before the cycle runs: applies one prepared change, if any.
    pub fn at_boundary(
        &mut self,
        cycle: &mut ControllerCycle,
        now_ns: u64,
        events: &mut EventLog,
        operator_stop: &AtomicBool,
    ) {
        let Ok(mut change) = self.inbox.pop() else {
            return;
        };
        let latched = cycle.fault().is_some();
        let ok = match change.kind {
            // A fault latched after the request was checked: the change is refused here.
            ChangeKind::Hold | ChangeKind::Start if latched => false,
            ChangeKind::Rearm if !latched => false,
            ChangeKind::Hold => {
                if let Some(p) = change.first.as_mut() {
                    cycle.swap_plan(p);
                }
                std::mem::swap(&mut self.pending, &mut change.then);
                self.mode = Mode::Hold;
                true
            }
            ChangeKind::Start => {
                if let Some(p) = change.first.as_mut() {
                    cycle.swap_plan(p);
                }
                std::mem::swap(&mut self.pending, &mut change.then);
                self.target = change.target;
                self.min_approach_cycles = change.min_approach_cycles;
                self.approach_cycles = 0;
                self.mode = Mode::Approach;
                true
            }
            ChangeKind::Stop => {
                if !latched {
                    cycle.operator_stop(now_ns, events);
                }
                true
            }
            ChangeKind::Rearm => {
                self.frames_lost_before += cycle.watchdog().frames_lost;
                cycle.rearm(super::REARM_CYCLES + 10);
                operator_stop.store(false, Ordering::Relaxed);
                if let Some(p) = change.first.as_mut() {
                    cycle.swap_plan(p);
                }
                std::mem::swap(&mut self.pending, &mut change.then);
                self.mode = Mode::Hold;
                self.rearm_left = super::REARM_CYCLES;
                true
            }
        };
        self.retire(change.first.take());
        self.retire(change.then.take());
        self.shared.last_applied_ok.store(ok, Ordering::Relaxed);
        self.shared.applied.fetch_add(1, Ordering::Release);
    }

    /// The command about to be sent: `REARM` on the first enabled ones after a re-arm.
    pub fn on_command(&mut self, cmd: &mut CommandFrame) {
        if self.rearm_left > 0 && cmd.flags & command_flags::ENABLE != 0 {
            cmd.flags |= command_flags::REARM;
            self.rearm_left -= 1;
        }
    }

    /// After the cycle: the approach's end, the state and counts for the service thread, and
    /// the new events forwarded.
    #[allow(clippy::too_many_arguments)]
    pub fn after_cycle(
        &mut self,
        cycle: &mut ControllerCycle,
        out: &CycleOutput,
        newest: Option<&SensorFrame>,
        missed: bool,
        skipped: u64,
        plant_alive: bool,
        now_ns: u64,
        cycles: u64,
        events: &mut EventLog,
    ) {
        let pose = cycle.pose();
        if self.mode == Mode::Approach && cycle.fault().is_none() {
            self.approach_cycles += 1;
            let arrived = pose.is_some_and(|(q, dq)| {
                (0..2).all(|i| {
                    (q[i] - self.target[i]).abs() <= ARRIVED_RAD && dq[i].abs() <= ARRIVED_RAD_S
                })
            });
            if arrived && self.approach_cycles >= self.min_approach_cycles {
                if let Some(mut track) = self.pending.take() {
                    cycle.swap_plan(&mut track);
                    self.retire(Some(track));
                    self.mode = Mode::Track;
                }
            }
        }
        if missed || skipped > 0 {
            self.misses += u64::from(missed) + skipped;
            self.shared.last_miss_ns.store(now_ns, Ordering::Relaxed);
        }
        let s = &self.shared;
        // The plant's frames as they come, judged here too: after a fault the watchdog takes
        // none, and a re-arm needs to know that they flow and where the arm is.
        if let Some(f) =
            newest.filter(|f| f.header.sequence > self.last_sequence && f.validate().is_ok())
        {
            self.last_sequence = f.header.sequence;
            s.last_fresh_ns.store(now_ns, Ordering::Relaxed);
            let dq = pose.map_or([0.0; 2], |(_, dq)| [dq[0], dq[1]]);
            s.set_pose(f.q, dq);
        }
        let state = match cycle.latched() {
            Some(_) if out.flags & command_flags::BRAKE != 0 => ServiceState::Faulted,
            Some(_) => ServiceState::Stopping,
            None if cycle.parked() => ServiceState::Braked,
            None => match self.mode {
                Mode::Hold => ServiceState::Holding,
                Mode::Approach => ServiceState::Approaching,
                Mode::Track => ServiceState::Running,
            },
        };
        s.set_state(state, cycle.latched());
        let done = self.mode == Mode::Track
            && cycle
                .trajectory()
                .is_some_and(|t| cycle.reference_time_s() >= t.duration_s());
        s.track_done.store(done, Ordering::Relaxed);
        s.cycles.store(cycles, Ordering::Relaxed);
        s.misses.store(self.misses, Ordering::Relaxed);
        s.frames_lost.store(
            self.frames_lost_before + cycle.watchdog().frames_lost,
            Ordering::Relaxed,
        );
        s.plant_alive.store(plant_alive, Ordering::Relaxed);
        for e in events.events().get(self.forwarded..).unwrap_or(&[]) {
            // A full ring (the service thread stalled): the rest go on a later cycle.
            if self.events_out.push(*e).is_err() {
                break;
            }
            self.forwarded += 1;
        }
        // A service-mode daemon runs for days, its log is allocated once: past three quarters
        // full, the oldest events already forwarded (each published and written to
        // events.jsonl by the service thread) are forgotten, down to half, so that recording
        // never stops. The exit report holds the newest and counts the forgotten ones.
        let held = events.events().len();
        let capacity = events.capacity();
        if held >= capacity - capacity / 4 {
            let n = self.forwarded.min(held - capacity / 2);
            events.forget_oldest(n);
            self.forwarded -= n;
        }
    }

    /// Sends an old plan back to be dropped off the loop.
    fn retire(&mut self, plan: Option<Plan>) {
        if let Some(p) = plan {
            // The ring has room for every plan of the one change in flight; if it were full,
            // dropping here would free on the loop, which the allocation count does not see
            // as an allocation but which is avoided by the ring's size.
            let _ = self.retired.push(p);
        }
    }
}
