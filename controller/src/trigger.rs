//! The sensor-triggered release (`[timing] trigger = "sensor"`): instead of its own timer, the
//! controller sleeps on `hil/<arm>/sensor_event`, runs one cycle per new sensor frame, and
//! notifies `hil/<arm>/command_event` after publishing, so the plant (the clock master) can
//! apply the command in the same tick. A silent plant still produces cycles (one per
//! [`SILENT_PERIODS`] periods without a frame), so the sensor watchdog still latches
//! `sensor_stale`.

use armloop_rt::{Clock, Release};
use ipc_types::iceoryx2::port::subscriber::Subscriber;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{EventKind, EventSignal, EventWait, IpcError, SensorFrame};

/// Periods without a sensor frame after which a cycle runs anyway (on the held frame).
pub const SILENT_PERIODS: u64 = 2;

/// The sensor-triggered release of the controller loop.
pub struct SensorTrigger {
    wait: EventWait,
    signal: EventSignal,
    t0_ns: u64,
    timeout_ns: u64,
    next_index: u64,
    skipped: u64,
    timeouts: u64,
}

impl SensorTrigger {
    /// Attaches to `hil/<arm>/sensor_event` (listener) and `hil/<arm>/command_event` (notifier).
    /// Cycle times count from `t0_ns`.
    pub fn attach(
        node: &ipc_types::iceoryx2::node::Node<ipc::Service>,
        arm: &str,
        period_ns: u64,
        t0_ns: u64,
    ) -> Result<Self, IpcError> {
        let wait = EventWait::attach(node, arm, EventKind::SensorEvent)?;
        let signal = EventSignal::attach(node, arm, EventKind::CommandEvent)?;
        wait.drain();
        Ok(Self {
            wait,
            signal,
            t0_ns,
            timeout_ns: SILENT_PERIODS * period_ns,
            next_index: 0,
            skipped: 0,
            timeouts: 0,
        })
    }

    /// Sleeps until a new sensor frame is announced (or the plant was silent for
    /// [`SILENT_PERIODS`] periods), takes every frame that arrived into `pending` (newest last,
    /// each sequence number passed to `observe`), and returns the release: the newest frame's
    /// publish time (wake-up latency = resumed − that). `None` never happens today; it keeps the
    /// signature of [`armloop_rt::Ticker::wait_next`].
    pub fn wait_next<C: Clock>(
        &mut self,
        clock: &mut C,
        sensors: &Subscriber<ipc::Service, SensorFrame, ()>,
        pending: &mut Option<SensorFrame>,
        mut observe: impl FnMut(u64),
    ) -> Option<Release> {
        let start = clock.now_ns();
        let deadline = start + self.timeout_ns;
        let mut received = 0u64;
        let mut newest_publish = 0u64;
        loop {
            let now = clock.now_ns();
            if now < deadline {
                self.wait.wait(deadline - now);
            }
            while let Ok(Some(s)) = sensors.receive() {
                let f = *s.payload();
                observe(f.header.sequence);
                newest_publish = f.header.publish_time_ns;
                *pending = Some(f);
                received += 1;
            }
            if received > 0 || clock.now_ns() >= deadline {
                break;
            }
        }
        let woke_ns = clock.now_ns();
        let release_ns = if received > 0 {
            newest_publish.clamp(self.t0_ns, woke_ns)
        } else {
            self.timeouts += 1;
            deadline.clamp(self.t0_ns, woke_ns)
        };
        // Frames superseded before the controller could run on each: releases it skipped.
        let skipped = received.saturating_sub(1);
        self.skipped += skipped;
        let index = self.next_index;
        self.next_index += 1;
        Some(Release {
            index,
            release_ns,
            woke_ns,
            skipped,
        })
    }

    /// Wakes the plant after a command was published.
    pub fn command_sent(&self) {
        self.signal.notify();
    }

    /// Sensor frames superseded before a cycle could run on them.
    pub fn skipped_total(&self) -> u64 {
        self.skipped
    }

    /// Cycles that ran because the plant was silent.
    pub fn silent_cycles(&self) -> u64 {
        self.timeouts
    }
}
