//! The controller-side watchdog every law passes through: stale, missing and invalid sensor
//! frames. A fault latches: the cycle commands a brake until the process is restarted.
//! (Issue 5 extends this with the dead-man's handle, force, deadline and limit checks.)

use armloop_rt::{Event, EventLog, EventSource, Fault};
use ipc_types::{sensor_status, SensorFrame};

/// What the watchdog found this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorVerdict {
    /// A new valid frame: use it.
    Fresh,
    /// No new frame this cycle, still within tolerance: hold the last one.
    Held,
    /// Latched fault: brake.
    Fault,
}

/// Watches the sensor channel.
#[derive(Debug, Clone)]
pub struct SensorWatchdog {
    stale_limit_cycles: u32,
    invalid_limit: u32,
    last_sequence: u64,
    last_observed: u64,
    gap_to_report: u64,
    rearm_grace: u32,
    cycles_without_new: u32,
    invalid_in_a_row: u32,
    fault: Option<Fault>,
    /// Frames missing from the sequence (see [`SensorWatchdog::observe_sequence`]).
    pub frames_lost: u64,
    /// Frames rejected by validation.
    pub invalid_frames: u64,
    /// Cycles that ran on a held (not new) frame.
    pub held_cycles: u64,
}

const SOURCE: EventSource = EventSource::Controller;

impl SensorWatchdog {
    /// Faults after `stale_limit_cycles` cycles without a new sequence number, or after
    /// `invalid_limit` invalid frames in a row.
    pub fn new(stale_limit_cycles: u32, invalid_limit: u32) -> Self {
        Self {
            stale_limit_cycles: stale_limit_cycles.max(1),
            invalid_limit: invalid_limit.max(1),
            last_sequence: 0,
            last_observed: 0,
            gap_to_report: 0,
            rearm_grace: 0,
            cycles_without_new: 0,
            invalid_in_a_row: 0,
            fault: None,
            frames_lost: 0,
            invalid_frames: 0,
            held_cycles: 0,
        }
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Counts sequence gaps over every frame received (also those superseded by a newer one in
    /// the same cycle, which are not lost). Call for each frame in arrival order.
    pub fn observe_sequence(&mut self, sequence: u64) {
        if self.last_observed != 0 && sequence > self.last_observed + 1 {
            let lost = sequence - self.last_observed - 1;
            self.frames_lost += lost;
            self.gap_to_report += lost;
        }
        if sequence > self.last_observed {
            self.last_observed = sequence;
        }
    }

    /// Sequence number of the newest accepted frame.
    pub fn last_sequence(&self) -> u64 {
        self.last_sequence
    }

    fn latch(
        &mut self,
        fault: Fault,
        reason: &'static str,
        value: f64,
        t_ns: u64,
        events: &mut EventLog,
    ) {
        if self.fault.is_none() {
            self.fault = Some(fault);
            events.push(Event {
                t_ns,
                source: SOURCE,
                kind: fault.into(),
                reason,
                value,
            });
        }
    }

    /// The plant process is gone (seen by [`armloop_rt::PeerWatch`]): latch `sensor_stale` now
    /// instead of waiting for the stale-frame limit.
    pub fn peer_died(&mut self, now_ns: u64, events: &mut EventLog) {
        self.latch(
            Fault::SensorStale,
            "the plant process exited (no more sensor frames will come)",
            0.0,
            now_ns,
            events,
        );
    }

    /// After an explicit re-arm, the plant still reports its latched brake for the frames it
    /// sent before it saw `REARM`: tolerate that for `frames` fresh frames.
    pub fn expect_rearm(&mut self, frames: u32) {
        self.rearm_grace = frames;
    }

    /// The operator's stop: latched like any fault, but the sensors stay trustworthy, so the
    /// cycle holds before it brakes.
    pub fn operator_stop(&mut self, now_ns: u64, events: &mut EventLog) {
        self.latch(
            Fault::OperatorStop,
            "the operator stopped the arm (SIGUSR1)",
            0.0,
            now_ns,
            events,
        );
    }

    /// Judges this cycle's newest received frame (`None`: nothing new arrived).
    pub fn check(
        &mut self,
        frame: Option<&SensorFrame>,
        now_ns: u64,
        events: &mut EventLog,
    ) -> SensorVerdict {
        if self.fault.is_some() {
            return SensorVerdict::Fault;
        }
        // A gap in the sequence numbers means frames were lost on the way (a frozen reader's
        // buffer overflowed): the data the law would act on is not continuous. Fault.
        if self.gap_to_report > 0 {
            let lost = self.gap_to_report as f64;
            self.gap_to_report = 0;
            self.latch(
                Fault::SequenceGap,
                "sensor frames missing from the sequence (lost)",
                lost,
                now_ns,
                events,
            );
            return SensorVerdict::Fault;
        }
        let mut verdict = SensorVerdict::Held;
        if let Some(f) = frame {
            match f.validate() {
                Err(_) => {
                    self.invalid_frames += 1;
                    self.invalid_in_a_row += 1;
                    if self.invalid_in_a_row >= self.invalid_limit {
                        self.latch(
                            Fault::InvalidFrame,
                            "invalid sensor frames in a row reached the limit",
                            f64::from(self.invalid_in_a_row),
                            now_ns,
                            events,
                        );
                        return SensorVerdict::Fault;
                    }
                }
                Ok(()) if f.header.sequence > self.last_sequence => {
                    self.invalid_in_a_row = 0;
                    self.last_sequence = f.header.sequence;
                    self.cycles_without_new = 0;
                    verdict = SensorVerdict::Fresh;
                    // The drive latched a brake of its own (our commands went stale or were
                    // rejected, or a stop it was asked for, by us or a controller before us,
                    // still holds until a REARM): stop too, rather than command into a held arm.
                    let latched = f.has(sensor_status::BRAKED)
                        && (f.has(sensor_status::COMMAND_STALE)
                            || f.has(sensor_status::INVALID_COMMANDS)
                            || f.has(sensor_status::STOP_REQUESTED));
                    if self.rearm_grace > 0 {
                        self.rearm_grace -= 1;
                        if !latched {
                            self.rearm_grace = 0;
                        }
                    } else if latched {
                        self.latch(
                            Fault::PlantBraked,
                            "the plant reports a latched brake (stale or invalid commands)",
                            0.0,
                            now_ns,
                            events,
                        );
                        return SensorVerdict::Fault;
                    }
                }
                Ok(()) => {}
            }
        }
        if verdict == SensorVerdict::Held {
            self.held_cycles += 1;
            self.cycles_without_new += 1;
            if self.cycles_without_new >= self.stale_limit_cycles {
                self.latch(
                    Fault::SensorStale,
                    "no new sensor frame for this many cycles",
                    f64::from(self.cycles_without_new),
                    now_ns,
                    events,
                );
                return SensorVerdict::Fault;
            }
        }
        verdict
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(seq: u64) -> SensorFrame {
        let mut f = SensorFrame::zeroed();
        f.header.sequence = seq;
        f
    }

    #[test]
    fn stale_frames_latch_a_fault_that_never_clears() {
        let mut w = SensorWatchdog::new(3, 3);
        let mut ev = EventLog::with_capacity(8);
        assert_eq!(w.check(Some(&frame(1)), 0, &mut ev), SensorVerdict::Fresh);
        assert_eq!(w.check(None, 1, &mut ev), SensorVerdict::Held);
        assert_eq!(
            w.check(Some(&frame(1)), 2, &mut ev),
            SensorVerdict::Held,
            "same sequence is not new"
        );
        assert_eq!(w.check(None, 3, &mut ev), SensorVerdict::Fault);
        assert_eq!(ev.events()[0].kind, "sensor_stale");
        assert_eq!(ev.events()[0].t_ns, 3);
        assert_eq!(
            w.check(Some(&frame(2)), 4, &mut ev),
            SensorVerdict::Fault,
            "latched"
        );
        assert_eq!(ev.events().len(), 1);
    }

    #[test]
    fn a_plant_side_brake_latches_a_fault() {
        let mut w = SensorWatchdog::new(10, 2);
        let mut ev = EventLog::with_capacity(8);
        let mut f = frame(1);
        f.status = sensor_status::BRAKED | sensor_status::WAITING_FOR_COMMAND;
        assert_eq!(
            w.check(Some(&f), 0, &mut ev),
            SensorVerdict::Fresh,
            "waiting for the first command is normal"
        );
        let mut f = frame(2);
        f.status = sensor_status::BRAKED | sensor_status::COMMAND_STALE;
        assert_eq!(w.check(Some(&f), 1, &mut ev), SensorVerdict::Fault);
        assert_eq!(ev.events()[0].kind, "plant_braked");
    }

    #[test]
    fn gaps_are_counted_and_invalid_frames_in_a_row_fault() {
        let mut w = SensorWatchdog::new(10, 2);
        let mut ev = EventLog::with_capacity(8);
        for seq in [1, 2, 3, 7] {
            w.observe_sequence(seq);
        }
        w.check(Some(&frame(3)), 0, &mut ev);
        w.check(Some(&frame(7)), 1, &mut ev);
        assert_eq!(
            w.frames_lost, 3,
            "4, 5, 6 never arrived; 2 was only superseded"
        );
        assert_eq!(w.check(Some(&frame(7)), 2, &mut ev), SensorVerdict::Fault);
        assert_eq!(ev.events()[0].kind, "sequence_gap");
        let mut w = SensorWatchdog::new(10, 2);
        let mut ev = EventLog::with_capacity(8);
        let mut bad = frame(6);
        bad.q[0] = f64::NAN;
        assert_eq!(w.check(Some(&bad), 2, &mut ev), SensorVerdict::Held);
        assert_eq!(w.check(Some(&bad), 3, &mut ev), SensorVerdict::Fault);
        assert_eq!(ev.events()[0].kind, "invalid_frame");
    }
}
