//! systemd's notification protocol for the three daemons (sd_notify(3), the `sd-notify`
//! crate): `READY=1` once a daemon's channels are open ([`ready`]), `WATCHDOG=1` from a
//! non-real-time thread only while the daemon's loop keeps ticking, `STOPPING=1` on the way
//! out, and `STATUS=` lines for `systemctl status`. Without `NOTIFY_SOCKET` nothing is sent
//! and no thread is started.
//!
//! The loop's only part is [`beat`]: one relaxed atomic load and store per cycle on a
//! process-wide counter (one loop per daemon, so one writer): no allocation, no lock, no
//! system call. The notifier thread ([`start`]) is spawned before the real-time set-up, so it
//! stays SCHED_OTHER and is not pinned to the loop's CPU; every `WATCHDOG_USEC / 2` it sends
//! `WATCHDOG=1` only if the counter advanced since its last check. A loop thread that stalls
//! (blocked, spinning outside the loop, deadlocked) stops the keep-alives while the process
//! and its other threads live on, and systemd's watchdog acts. A loop that holds a latched
//! brake still cycles, so it stays alive. `WATCHDOG_PID` is honoured as
//! sd_watchdog_enabled(3) says: a watchdog meant for another process is not ours.

use crate::error::RtError;
use crate::signals::TerminationFlag;
use sd_notify::NotifyState;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The loop's heartbeat: cycles counted by [`beat`].
static HEARTBEAT: AtomicU64 = AtomicU64::new(0);
/// Set by [`ready`]: the watchdog is only fed after the daemon said it is ready.
static READY: AtomicBool = AtomicBool::new(false);

/// How often the notifier thread looks at the termination flag between watchdog checks, so
/// that `STOPPING=1` goes out promptly.
const POLL: Duration = Duration::from_millis(50);

/// Called once per loop cycle, on the loop thread: advances the heartbeat the notifier
/// thread checks. Allocation-free and lock-free (a plain store: the loop is the one writer).
#[inline]
pub fn beat() {
    let n = HEARTBEAT.load(Ordering::Relaxed);
    HEARTBEAT.store(n.wrapping_add(1), Ordering::Relaxed);
}

/// The heartbeat's current count.
pub fn heartbeat() -> u64 {
    HEARTBEAT.load(Ordering::Relaxed)
}

/// Whether a service manager listens (`NOTIFY_SOCKET` set and not empty).
pub fn enabled() -> bool {
    std::env::var_os("NOTIFY_SOCKET").is_some_and(|s| !s.is_empty())
}

/// The keep-alive interval: half of `WATCHDOG_USEC`, if the watchdog is enabled for this
/// process (`WATCHDOG_PID` unset or ours).
pub fn watchdog_interval() -> Option<Duration> {
    sd_notify::watchdog_enabled()
        .filter(|d| !d.is_zero())
        .map(|d| d / 2)
}

fn send(who: &str, states: &[NotifyState]) {
    if let Err(e) = sd_notify::notify(states) {
        eprintln!("{who}: warning: cannot notify the service manager (NOTIFY_SOCKET): {e}");
    }
}

/// Tells the service manager the daemon is ready (`READY=1` and `STATUS=status`); from then
/// on the notifier thread feeds the watchdog while the loop beats. Call it once the daemon's
/// channels are open and before its loop starts (never on the loop path: it allocates and
/// makes a system call). Does nothing without `NOTIFY_SOCKET`.
pub fn ready(who: &str, status: &str) {
    if !enabled() {
        return;
    }
    send(who, &[NotifyState::Ready, NotifyState::Status(status)]);
    READY.store(true, Ordering::Relaxed);
}

/// The notifier thread, ended (with `STOPPING=1`) when dropped.
#[derive(Debug)]
pub struct Notifier {
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// Starts the notifier thread of daemon `who` when `NOTIFY_SOCKET` is set: it feeds the
/// watchdog (if `WATCHDOG_USEC` enables it for this process) while the loop beats, and sends
/// `STOPPING=1` once `stop` is raised or the returned [`Notifier`] is dropped. Call it before
/// the real-time set-up, from a thread that is still SCHED_OTHER and unpinned: the new thread
/// inherits both.
pub fn start(who: &str, stop: &TerminationFlag) -> Result<Notifier, RtError> {
    let quit = Arc::new(AtomicBool::new(false));
    if !enabled() {
        return Ok(Notifier { quit, thread: None });
    }
    let interval = watchdog_interval();
    let who = who.to_string();
    let stop = stop.clone();
    let q = Arc::clone(&quit);
    let thread = std::thread::Builder::new()
        .name(format!("{who}-notify"))
        .spawn(move || notifier(&who, interval, &stop, &q))
        .map_err(RtError::Thread)?;
    Ok(Notifier {
        quit,
        thread: Some(thread),
    })
}

impl Drop for Notifier {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The notifier thread's body.
fn notifier(who: &str, interval: Option<Duration>, stop: &TerminationFlag, quit: &AtomicBool) {
    let mut last_beat = heartbeat();
    let mut next_check = Instant::now() + interval.unwrap_or(POLL);
    // Whether the last check found the loop stalled (for one STATUS line per change).
    let mut stalled = false;
    let mut stalled_since = Instant::now();
    loop {
        if stop.is_raised() || quit.load(Ordering::Relaxed) {
            send(
                who,
                &[NotifyState::Stopping, NotifyState::Status("stopping")],
            );
            return;
        }
        let now = Instant::now();
        if now < next_check {
            std::thread::sleep((next_check - now).min(POLL));
            continue;
        }
        let Some(every) = interval else {
            next_check = now + POLL;
            continue;
        };
        next_check += every;
        if next_check < now {
            // This thread itself was held up (a host stall): re-anchor, do not burst.
            next_check = now + every;
        }
        let beat_now = heartbeat();
        let advanced = beat_now != last_beat;
        last_beat = beat_now;
        if !READY.load(Ordering::Relaxed) {
            continue;
        }
        if advanced {
            if stalled {
                stalled = false;
                let text = format!(
                    "loop ticking again after {} ms; watchdog fed",
                    stalled_since.elapsed().as_millis()
                );
                send(who, &[NotifyState::Watchdog, NotifyState::Status(&text)]);
            } else {
                send(who, &[NotifyState::Watchdog]);
            }
        } else if !stalled {
            stalled = true;
            stalled_since = now;
            send(
                who,
                &[NotifyState::Status(
                    "loop not ticking: watchdog keep-alive withheld",
                )],
            );
        }
    }
}
