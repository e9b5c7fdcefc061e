//! Safety and lifecycle events `{t_ns, source, kind, reason}` in a preallocated log, so that
//! recording one on the real-time path allocates nothing.

use crate::fault::{EventKind, EventSource};
use serde::{Deserialize, Serialize};

/// One event as recorded on the real-time path: typed kinds, static strings and numbers only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// CLOCK_MONOTONIC time (ns).
    pub t_ns: u64,
    /// Who saw it.
    pub source: EventSource,
    /// What happened.
    pub kind: EventKind,
    /// Why, for a person.
    pub reason: &'static str,
    /// A number that goes with the reason (a count, a time in ns), or 0.
    pub value: f64,
}

/// An event as reports carry it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventRecord {
    pub t_ns: u64,
    pub source: String,
    pub kind: String,
    pub reason: String,
}

impl Event {
    /// The report form, with the value folded into the reason.
    pub fn to_record(&self) -> EventRecord {
        let reason = if self.value != 0.0 {
            format!("{} ({})", self.reason, self.value)
        } else {
            self.reason.to_string()
        };
        EventRecord {
            t_ns: self.t_ns,
            source: self.source.as_str().to_string(),
            kind: self.kind.as_str().to_string(),
            reason,
        }
    }
}

/// A bounded event log allocated once; events beyond its capacity are counted, not stored.
/// A daemon that forwards its events elsewhere (service mode publishes each one and writes it
/// to `events.jsonl`) forgets the oldest forwarded ones ([`EventLog::forget_oldest`]) to keep
/// recording for as long as it runs.
#[derive(Debug, Clone)]
pub struct EventLog {
    events: Vec<Event>,
    dropped: u64,
    forgotten: u64,
}

impl EventLog {
    /// Room for `capacity` events.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            events: Vec::with_capacity(capacity),
            dropped: 0,
            forgotten: 0,
        }
    }

    /// Records an event without allocating (drops and counts it when full).
    pub fn push(&mut self, event: Event) {
        if self.events.len() < self.events.capacity() {
            self.events.push(event);
        } else {
            self.dropped += 1;
        }
    }

    /// The events so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Events that did not fit.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// How many events the log holds at most.
    pub fn capacity(&self) -> usize {
        self.events.capacity()
    }

    /// Forgets the oldest `n` events (at most all), without allocating: the rest move to the
    /// front of the same buffer. Only for events already forwarded elsewhere.
    pub fn forget_oldest(&mut self, n: usize) {
        let n = n.min(self.events.len());
        self.events.drain(..n);
        self.forgotten += n as u64;
    }

    /// Events recorded, forwarded and then forgotten ([`EventLog::forget_oldest`]).
    pub fn forgotten(&self) -> u64 {
        self.forgotten
    }

    /// All events in report form.
    pub fn records(&self) -> Vec<EventRecord> {
        self.events.iter().map(Event::to_record).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_log_counts_instead_of_growing() {
        let mut log = EventLog::with_capacity(2);
        let e = Event {
            t_ns: 1,
            source: EventSource::Driver,
            kind: crate::fault::DriveEvent::CommandStale.into(),
            reason: "no command",
            value: 3.0,
        };
        for _ in 0..5 {
            log.push(e);
        }
        assert_eq!(log.events().len(), 2);
        assert_eq!(log.dropped(), 3);
        assert_eq!(log.records()[0].reason, "no command (3)");
    }

    #[test]
    fn forgetting_the_oldest_makes_room_in_the_same_buffer() {
        let mut log = EventLog::with_capacity(4);
        let at = |t_ns| Event {
            t_ns,
            source: EventSource::Driver,
            kind: crate::fault::DriveEvent::CommandStale.into(),
            reason: "no command",
            value: 0.0,
        };
        for t in 0..4 {
            log.push(at(t));
        }
        let buffer = log.events().as_ptr();
        log.forget_oldest(3);
        log.push(at(4));
        log.push(at(5));
        let times: Vec<u64> = log.events().iter().map(|e| e.t_ns).collect();
        assert_eq!(times, [3, 4, 5]);
        assert_eq!((log.dropped(), log.forgotten()), (0, 3));
        assert_eq!(log.events().as_ptr(), buffer, "the buffer was reallocated");
        log.forget_oldest(10);
        assert_eq!((log.events().len(), log.forgotten()), (0, 6));
    }
}
