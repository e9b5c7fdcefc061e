//! The controller-side watchdog of the sensor channel every law passes through: stale,
//! missing, old and invalid sensor frames, a plant-side brake, the plant's death. It judges
//! every cycle's frame whatever else is latched (an operator stop, a limit, a deadline), so
//! that a hold before the brake runs on validated frames and brakes the moment they stop
//! being trustworthy. Its own faults latch: the cycle brakes until the process is restarted.

use armloop_rt::{Event, EventLog, EventSource, Fault, RecentFlags, RECENT_FLAGS_WINDOW};
use ipc_types::{sensor_status, SensorFrame};

/// The oldest a sample may be, in loop periods, when the cycle reads it, and still be fresh
/// (set by the cycle from its period, [`SensorWatchdog::limit_sample_age`]). ASSUMPTION, no
/// paper gives it: on the nominal schedule a sample is read within one period of being taken
/// (the controller's phase) and its command applied at the next plant tick, so the laws are
/// tuned for a loop delay of up to two periods; four periods of age allow three periods of
/// scheduling jitter on top of that, and a sample older than that comes from a stalled path
/// (a relay buffering, a frozen sensor re-numbered) whose data no longer closes the loop the
/// law was tuned for. Such a frame is counted ([`SensorWatchdog::old_samples`]) and not used;
/// persisting, it is stale by the stale rule.
pub const MAX_SAMPLE_AGE_PERIODS: u64 = 4;

/// The sliding window of invalid frames: the last this many frames judged.
pub const INVALID_WINDOW_FRAMES: u32 = RECENT_FLAGS_WINDOW;

/// Invalid frames in the window that latch `invalid_frame`, unless the in-a-row limit is
/// larger (then that, up to the whole window). ASSUMPTION, no paper gives it: 8 in 64 is an
/// eighth of the data gone, interleaved with valid frames that reset the in-a-row count; one
/// corrupt frame is a glitch the law rides out (it repeats its last command for a period),
/// a channel that keeps dropping one frame in eight is broken, and a healthy one shows none.
pub const INVALID_IN_WINDOW: u32 = 8;

/// What the watchdog found this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorVerdict {
    /// A new valid frame: use it.
    Fresh,
    /// No new frame this cycle (nothing arrived, the same frame again, an invalid or an old
    /// one), still within tolerance: the cycle does not step the law on it.
    Held,
    /// Latched fault: brake.
    Fault,
}

/// Watches the sensor channel.
#[derive(Debug, Clone)]
pub struct SensorWatchdog {
    stale_limit_cycles: u32,
    invalid_limit: u32,
    invalid_window_limit: u32,
    max_sample_age_ns: u64,
    last_sequence: u64,
    last_sample_ns: u64,
    last_observed: u64,
    gap_to_report: u64,
    rearm_grace: u32,
    cycles_without_new: u32,
    invalid_in_a_row: u32,
    /// Which of the last frames judged were invalid.
    invalid_history: RecentFlags,
    fault: Option<Fault>,
    /// Frames missing from the sequence (see [`SensorWatchdog::observe_sequence`]).
    pub frames_lost: u64,
    /// Frames rejected by validation.
    pub invalid_frames: u64,
    /// Frames with a new sequence number whose sample was too old, or not after the last
    /// frame used ([`MAX_SAMPLE_AGE_PERIODS`]): not used.
    pub old_samples: u64,
    /// Cycles that ran on a held (not new) frame.
    pub held_cycles: u64,
}

const SOURCE: EventSource = EventSource::Controller;

impl SensorWatchdog {
    /// Faults after `stale_limit_cycles` cycles without a new frame, or after
    /// `invalid_limit` invalid frames in a row or too many in the window
    /// ([`INVALID_IN_WINDOW`]). Sample age is not checked until
    /// [`SensorWatchdog::limit_sample_age`] sets the bound.
    pub fn new(stale_limit_cycles: u32, invalid_limit: u32) -> Self {
        let invalid_limit = invalid_limit.max(1);
        Self {
            stale_limit_cycles: stale_limit_cycles.max(1),
            invalid_limit,
            invalid_window_limit: invalid_limit.clamp(INVALID_IN_WINDOW, INVALID_WINDOW_FRAMES),
            max_sample_age_ns: u64::MAX,
            last_sequence: 0,
            last_sample_ns: 0,
            last_observed: 0,
            gap_to_report: 0,
            rearm_grace: 0,
            cycles_without_new: 0,
            invalid_in_a_row: 0,
            invalid_history: RecentFlags::default(),
            fault: None,
            frames_lost: 0,
            invalid_frames: 0,
            old_samples: 0,
            held_cycles: 0,
        }
    }

    /// A frame whose sample is older than `max_age_ns` when judged is not fresh (the cycle
    /// sets [`MAX_SAMPLE_AGE_PERIODS`] of its period).
    pub fn limit_sample_age(&mut self, max_age_ns: u64) {
        self.max_sample_age_ns = max_age_ns;
    }

    /// The latched fault, if any (only faults of the sensor channel latch here).
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Counts sequence gaps over every frame received (also those superseded by a newer one in
    /// the same cycle, which are not lost). Call for each frame in arrival order. A forged
    /// `u64::MAX` is a gap like any other and leaves nothing newer (saturating arithmetic).
    pub fn observe_sequence(&mut self, sequence: u64) {
        if self.last_observed != 0 && sequence > self.last_observed.saturating_add(1) {
            let lost = sequence - self.last_observed - 1;
            self.frames_lost = self.frames_lost.saturating_add(lost);
            self.gap_to_report = self.gap_to_report.saturating_add(lost);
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
    /// instead of waiting for the stale-frame limit, whatever else is latched.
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

    /// Judges this cycle's newest received frame (`None`: nothing new arrived) at `now_ns`
    /// (the clock the frames' sample times are on).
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
            let valid = f.validate().is_ok();
            if !valid {
                self.invalid_frames += 1;
                self.invalid_in_a_row += 1;
            }
            self.invalid_history.push(!valid);
            let in_window = self.invalid_history.count();
            if in_window >= self.invalid_window_limit || self.invalid_in_a_row >= self.invalid_limit
            {
                self.latch(
                    Fault::InvalidFrame,
                    "invalid sensor frames reached the limit (in a row, or in the window)",
                    f64::from(in_window.max(self.invalid_in_a_row)),
                    now_ns,
                    events,
                );
                return SensorVerdict::Fault;
            }
            if valid && f.header.sequence > self.last_sequence {
                self.invalid_in_a_row = 0;
                self.last_sequence = f.header.sequence;
                // A new number is not a new sample: a sample taken too long ago, or not after
                // the last one used (a stuck sensor re-numbered), is not fresh data.
                let age_ns = now_ns.saturating_sub(f.header.sample_time_ns);
                if age_ns > self.max_sample_age_ns
                    || (self.last_sample_ns != 0 && f.header.sample_time_ns <= self.last_sample_ns)
                {
                    self.old_samples += 1;
                } else {
                    self.last_sample_ns = f.header.sample_time_ns;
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
        f.header.sample_time_ns = seq;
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
