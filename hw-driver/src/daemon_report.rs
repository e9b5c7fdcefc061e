//! `hw-driver-report.json`: what the `hw-driver` process reports when it ends: the driver
//! loop's report (the same as the plant emulator's `driver`), and for a bus backend the bus's
//! own: its timing computed at start (bus time per cycle, the read deadline), its counters,
//! its round trip and its events, with the fault that stopped it in one sentence.

use crate::dynamixel::backend::{BusEventKind, DynamixelBackend, ServoCounts};
use crate::dynamixel::bus_timing::BusTiming;
use crate::report::DriverReport;
use armloop_rt::Percentiles;
use serde::{Deserialize, Serialize};

/// The whole report of one `hw-driver run`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HwDriverReport {
    /// Always "hw-driver".
    pub source: String,
    pub pid: u32,
    pub scenario: String,
    pub arm_name: String,
    pub period_us: u64,
    /// "dynamixel" or "replay".
    pub backend: String,
    pub driver: DriverReport,
    /// The bus (None for a backend without one, the replay).
    pub bus: Option<BusReport>,
    /// The fault that ended the run, one line (None: it ended by a signal or `--max-ticks`).
    #[serde(default)]
    pub fault: Option<String>,
    /// Version, commit, scenario hash, start (README, "The run folder").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<armloop_rt::Provenance>,
}

/// One bus event as the report carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BusEventRecord {
    pub t_ns: u64,
    /// "first_timeout", "corrupt_packet", "status_error", "rearmed", "stopped", or a fault's
    /// kind (`BusFault::kind`: "servo_silent", "hardware_error", "joint_fence", ...).
    pub kind: String,
    /// The servo, where the event is one servo's.
    pub id: Option<u8>,
    pub reason: String,
}

/// The bus side of a Dynamixel run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BusReport {
    pub port: String,
    pub baud: u32,
    pub model: String,
    pub model_number: u16,
    pub ids: [u8; 2],
    pub read_only: bool,
    /// Bus time of one cycle computed at start (µs): request, replies, return delays, write.
    pub bus_us_per_cycle: f64,
    /// Each cycle's read deadline (µs), inside the period.
    pub read_deadline_us: f64,
    /// The whole computation.
    pub timing: BusTiming,
    /// Cycles a servo may miss in a row before the driver stops.
    pub silent_limit_cycles: u32,
    /// Corrupt-packet cycles in the recent window that stop the arm.
    pub corrupt_limit: u32,
    pub cycles: u64,
    pub complete_reads: u64,
    /// Cycles a servo missed its deadline, summed over the servos.
    pub timeouts: u64,
    /// CRC or framing errors.
    pub corrupt_packets: u64,
    /// Status packets with an error code, summed.
    pub status_errors: u64,
    /// Status packets with the alert bit, summed.
    pub alerts: u64,
    /// Replies from an id not on the bus's list.
    pub stray_packets: u64,
    /// Torque enabled again after the core's brake.
    pub rearms: u64,
    /// Safe stops sent (Goal Current 0 + Torque Enable 0).
    pub stops_sent: u64,
    /// Writes whose goal the current limit clamped.
    pub clamped_writes: u64,
    /// Samples with a joint outside the fence while the torque was off (a limp arm sagging).
    pub outside_fence_braked: u64,
    pub servos: Vec<ServoCounts>,
    /// Request written → last reply decoded (µs), complete reads only.
    pub round_trip_us: Percentiles,
    /// Round trips that found the `.hlog` ring full.
    pub round_trip_log_dropped: u64,
    pub events: Vec<BusEventRecord>,
    pub events_dropped: u64,
    /// The fault that stopped the backend, one line.
    pub fault: Option<String>,
    /// What lowering the adapter's latency timer did (a warning is not a failure).
    pub latency_timer: Option<String>,
}

fn record(t_ns: u64, kind: &BusEventKind) -> BusEventRecord {
    let (kind, id, reason) = match *kind {
        BusEventKind::FirstTimeout { id } => (
            "first_timeout".to_string(),
            Some(id),
            "no valid reply within the read deadline (the first of a run of misses)".to_string(),
        ),
        BusEventKind::Corrupt => (
            "corrupt_packet".to_string(),
            None,
            "a corrupt packet (CRC or framing) in a cycle (the first of that cycle)".to_string(),
        ),
        BusEventKind::StatusError { id, code } => (
            "status_error".to_string(),
            Some(id),
            format!("status packet error code {code} (the servo's first)"),
        ),
        BusEventKind::Rearmed => (
            "rearmed".to_string(),
            None,
            "Goal Current, then Torque Enable 1, after the core's brake was released".to_string(),
        ),
        BusEventKind::Stopped => (
            "stopped".to_string(),
            None,
            "Goal Current 0 and Torque Enable 0 sent".to_string(),
        ),
        BusEventKind::Fault(f) => {
            use crate::dynamixel::backend::BusFault as F;
            let id = match f {
                F::Missing { id }
                | F::WrongModel { id, .. }
                | F::FirmwareTooOld { id, .. }
                | F::NoReply { id, .. }
                | F::Refused { id, .. }
                | F::HardwareError { id, .. }
                | F::Alert { id }
                | F::Silent { id, .. }
                | F::TorqueLost { id }
                | F::TorqueRefused { id }
                | F::BusWatchdogExpired { id } => Some(id),
                F::Corrupt { .. } | F::Fence { .. } | F::Serial { .. } => None,
            };
            (f.kind().to_string(), id, f.to_string())
        }
    };
    BusEventRecord {
        t_ns,
        kind,
        id,
        reason,
    }
}

impl BusReport {
    /// The report of `b` (read after the loop, never within it).
    pub fn of(b: &DynamixelBackend, latency_timer: Option<String>) -> Self {
        let cfg = b.config();
        let c = b.counters();
        let sum = |f: fn(&ServoCounts) -> u64| c.servos.iter().map(f).sum::<u64>();
        Self {
            port: cfg.port.clone(),
            baud: cfg.baud,
            model: cfg.model.name.to_string(),
            model_number: cfg.model.model_number,
            ids: cfg.ids,
            read_only: cfg.read_only,
            bus_us_per_cycle: cfg.timing.bus_ns as f64 / 1e3,
            read_deadline_us: cfg.timing.read_deadline_ns as f64 / 1e3,
            timing: cfg.timing,
            silent_limit_cycles: b.silent_limit_cycles(),
            corrupt_limit: crate::dynamixel::backend::CORRUPT_LIMIT,
            cycles: c.cycles,
            complete_reads: c.complete_reads,
            timeouts: sum(|s| s.timeouts),
            corrupt_packets: c.corrupt_packets,
            status_errors: sum(|s| s.status_errors),
            alerts: sum(|s| s.alerts),
            stray_packets: c.stray_packets,
            rearms: c.rearms,
            stops_sent: c.stops_sent,
            clamped_writes: c.clamped_writes,
            outside_fence_braked: c.outside_fence_braked,
            servos: c.servos.to_vec(),
            round_trip_us: c.round_trip.percentiles_us(),
            round_trip_log_dropped: c.ring_dropped,
            events: c.events().iter().map(|e| record(e.t_ns, &e.kind)).collect(),
            events_dropped: c.events_dropped,
            fault: b.fault().map(|f| f.to_string()),
            latency_timer,
        }
    }
}
