//! The two ends of an event (wake-up) service: [`EventSignal`] notifies, [`EventWait`] sleeps
//! until notified. Waiting uses `ppoll(2)` on the listener's socket with a nanosecond timeout,
//! because iceoryx2's own timed waits go through `SO_RCVTIMEO`/epoll and round up to a jiffy
//! or a millisecond (MACHINE-NOTES.md), too coarse for a deadline inside a 100 µs period.

use crate::error::IpcError;
use crate::service::{event_service_name, open_event, EventKind};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::{ipc, FileDescriptorBased};

/// The notifying end of `hil/<arm>/<event>`.
pub struct EventSignal {
    notifier: Notifier<ipc::Service>,
}

impl core::fmt::Debug for EventSignal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("EventSignal")
    }
}

impl EventSignal {
    /// Opens the event service and creates a notifier on it.
    pub fn attach(node: &Node<ipc::Service>, arm: &str, kind: EventKind) -> Result<Self, IpcError> {
        let factory = open_event(node, arm, kind)?;
        let notifier = factory
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::EventPort {
                service: event_service_name(arm, kind),
                reason: format!("{e:?}"),
            })?;
        Ok(Self { notifier })
    }

    /// Wakes every listener. Returns false if the notification could not be delivered (no
    /// listener yet is not a failure). Allocation-free per call, except when a listener attached
    /// or left since the last call: iceoryx2 0.10 then rebuilds its listener table (a `Vec`
    /// and the new connection) inside `notify`.
    pub fn notify(&self) -> bool {
        self.notifier.notify().is_ok()
    }
}

/// The waiting end of `hil/<arm>/<event>`.
pub struct EventWait {
    listener: Listener<ipc::Service>,
    fd: i32,
}

impl core::fmt::Debug for EventWait {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "EventWait(fd {})", self.fd)
    }
}

impl EventWait {
    /// Opens the event service and creates a listener on it.
    pub fn attach(node: &Node<ipc::Service>, arm: &str, kind: EventKind) -> Result<Self, IpcError> {
        let factory = open_event(node, arm, kind)?;
        let listener = factory
            .listener_builder()
            .create()
            .map_err(|e| IpcError::EventPort {
                service: event_service_name(arm, kind),
                reason: format!("{e:?}"),
            })?;
        // SAFETY: the descriptor belongs to the listener, which lives as long as `self`.
        let fd = unsafe { listener.file_descriptor().native_handle() };
        Ok(Self { listener, fd })
    }

    /// Takes every pending notification without blocking; returns how many there were.
    pub fn drain(&self) -> u64 {
        self.listener.try_wait(|_| {}).unwrap_or(0)
    }

    /// Sleeps until a notification arrives or `timeout_ns` passed, then drains. Returns the
    /// notifications taken: 0 means the timeout passed (or a signal interrupted the wait).
    pub fn wait(&self, timeout_ns: u64) -> u64 {
        let pending = self.drain();
        if pending > 0 {
            return pending;
        }
        let mut pfd = libc::pollfd {
            fd: self.fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ts = libc::timespec {
            tv_sec: (timeout_ns / 1_000_000_000) as libc::time_t,
            tv_nsec: (timeout_ns % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: one valid pollfd and a valid timespec on the stack; no signal mask change.
        let rc = unsafe { libc::ppoll(&mut pfd, 1, &ts, core::ptr::null()) };
        if rc <= 0 {
            return 0;
        }
        self.drain()
    }
}
