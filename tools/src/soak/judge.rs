//! The soak's judgements on plain data: which cause explains each loss of frames, whether a
//! latched fault was caused by a host stall (then the soak re-arms) or not (then it ends),
//! how much each daemon's RSS grew after it settled, and the verdicts of the report.

use super::track::{Channel, Loss, SeenEvent, Side, Stall};
use crate::summary::{host_stall, HOST_STALL_US};
use serde::{Deserialize, Serialize};

/// A loss and a stall (or an event) match when they are at most this far apart (s).
/// ASSUMPTION: the status frames that carry the controller's loss counter come at 5 Hz and
/// the soak may itself be late to drain them, so a loss is seen up to ~1 s after its stall.
pub const MATCH_S: f64 = 2.0;

/// Evidence for a fault is looked for in the stalls this long before it latched (s):
/// the deadline watchdog's window is 1 s (scenarios' `[safety.deadline] window_s`), and
/// `sensor_stale` latches 50 ms after the last frame. ASSUMPTION: 2 s covers both.
pub const FAULT_LOOKBACK_S: f64 = 2.0;

/// Faults that a daemon stopped by the host can latch by itself: no frame in time
/// (`sensor_stale`), late commands (`deadline_fault`), a sensor-sequence gap, and the
/// plant's brake after its command timeout (`plant_braked`, which the controller sees).
pub const STALL_FAULTS: [&str; 4] = [
    "sensor_stale",
    "deadline_fault",
    "sequence_gap",
    "plant_braked",
];

/// A limit (torque, speed, tracking) latched at most this long after a host stall ended is
/// the law's answer to the stall: the reference ran on while neither daemon did, so the
/// error, and with it the command, jumps in the first cycles after it (seen on this host: a
/// 27 ms stall of both daemons, then `limit_exceeded` on the torque 28 ms later).
/// ASSUMPTION: 0.25 s covers those first cycles; a limit later than that is not re-armed.
pub const LIMIT_AFTER_STALL_S: f64 = 0.25;

/// Every other fault (invalid frames, the operator's stop, a limit not right after a stall)
/// is not caused by a host stall and is never re-armed.
pub const LIMIT_FAULT: &str = "limit_exceeded";

/// A loss with what explains it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExplainedLoss {
    #[serde(flatten)]
    pub loss: Loss,
    /// The cause, for a person; `None`: nothing seen explains it.
    pub cause: Option<String>,
}

/// The smallest stall of the receiver that loses frames on `channel` at `period_ns`: one
/// longer than its buffer's span, or a host stall ([`HOST_STALL_US`]) of either daemon.
fn overflows(channel: Channel, period_ns: u64, s: &Stall) -> bool {
    let span_us = (channel.buffer_frames() * period_ns) as f64 / 1e3;
    (s.side == channel.receiver() && s.length_us >= span_us) || s.length_us >= HOST_STALL_US
}

/// Explains each loss by the longest matching stall within [`MATCH_S`], else by a fault or
/// re-arm event within it (another cause seen at that time), else leaves it unexplained.
pub fn explain(
    losses: &[Loss],
    stalls: &[Stall],
    events: &[SeenEvent],
    period_ns: u64,
) -> Vec<ExplainedLoss> {
    losses
        .iter()
        .map(|l| {
            let near = |t: f64| (t - l.t_s).abs() <= MATCH_S;
            let stall = stalls
                .iter()
                .filter(|s| {
                    s.overlaps(l.t_s - MATCH_S, l.t_s + MATCH_S)
                        && overflows(l.channel, period_ns, s)
                })
                .max_by(|a, b| a.length_us.total_cmp(&b.length_us));
            let cause = match stall {
                Some(s) => Some(format!(
                    "{} stalled {:.1} ms at {:.1} s",
                    side_name(s.side),
                    s.length_us / 1e3,
                    s.t_s
                )),
                None => events
                    .iter()
                    .find(|e| near(e.t_s) && e.kind != "state" && e.source != "operator")
                    .map(|e| format!("{} {} at {:.1} s: {}", e.source, e.kind, e.t_s, e.reason)),
            };
            ExplainedLoss { loss: *l, cause }
        })
        .collect()
}

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Controller => "the controller",
        Side::Plant => "the plant",
    }
}

/// A latched fault and the soak's judgement of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultSeen {
    pub t_s: f64,
    pub fault: String,
    /// The fault event's reason (the controller's words), if the soak received it.
    pub reason: String,
    /// Some(evidence): a host stall caused it (re-armed); None: it did not.
    pub host_stall: Option<String>,
    /// Why it is or is not a host stall, for a person.
    pub cause: String,
    /// The soak re-armed after it.
    pub rearmed: bool,
}

/// Judges the fault `fault` latched at `t_s`: a host stall caused it when it is a timing
/// fault ([`STALL_FAULTS`]), the plant still runs, and a daemon stalled for [`HOST_STALL_US`]
/// or more in the [`FAULT_LOOKBACK_S`] before it (`tools::summary::host_stall` on the
/// longest stall of each side).
pub fn classify(
    fault: &str,
    reason: &str,
    t_s: f64,
    plant_alive: bool,
    stalls: &[Stall],
) -> FaultSeen {
    let timing = STALL_FAULTS.contains(&fault);
    let lookback = if timing {
        FAULT_LOOKBACK_S
    } else {
        LIMIT_AFTER_STALL_S
    };
    let longest = |side: Side| {
        stalls
            .iter()
            .filter(|s| s.side == side && s.overlaps(t_s - lookback, t_s + 0.5))
            .map(|s| s.length_us)
            .fold(0.0, f64::max)
    };
    let evidence = host_stall(longest(Side::Controller), longest(Side::Plant));
    let (host, cause) = if !plant_alive {
        (None, "the plant process is gone".to_string())
    } else if !timing && fault != LIMIT_FAULT {
        (None, format!("{fault} is not a timing fault"))
    } else {
        match evidence {
            Some(e) if timing => (Some(e.clone()), e),
            Some(e) => (
                Some(e.clone()),
                format!(
                    "{e}, at most {LIMIT_AFTER_STALL_S} s before it: the law's answer to the stall"
                ),
            ),
            None => {
                let (c, p) = (longest(Side::Controller), longest(Side::Plant));
                (
                    None,
                    format!(
                        "no stall of {HOST_STALL_US:.0} µs or more in the {lookback} s before it (longest: controller {:.1} ms, plant {:.1} ms)",
                        c / 1e3,
                        p / 1e3
                    ),
                )
            }
        }
    };
    FaultSeen {
        t_s,
        fault: fault.to_string(),
        reason: reason.to_string(),
        host_stall: host,
        cause,
        rearmed: false,
    }
}

/// One resource sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t_s: f64,
    /// VmRSS of each daemon (bytes), `None` once it is gone.
    pub controller_rss: Option<u64>,
    pub plant_rss: Option<u64>,
    /// Of it, the anonymous memory (`RssAnon`: heap and stacks; the rest is files and
    /// shared memory), to tell a leak from pages of a mapping touched late.
    pub controller_rss_anon: Option<u64>,
    pub plant_rss_anon: Option<u64>,
    /// Bytes allocated in /dev/shm by this root's iceoryx2 segments, and their count.
    pub shm_bytes: u64,
    pub shm_files: u64,
    /// Bytes of the arm's run folder on disk.
    pub disk_bytes: u64,
}

/// RSS growth (bytes): the largest value from the first sample at or after `settle_s` on,
/// minus that first one; `None` when no sample is that late.
pub fn growth(samples: &[(f64, u64)], settle_s: f64) -> Option<i64> {
    let mut after = samples.iter().filter(|(t, _)| *t >= settle_s);
    let (_, base) = after.next()?;
    let top = after.map(|(_, v)| *v).fold(*base, u64::max);
    Some(top as i64 - *base as i64)
}

/// RSS must grow less than this after it settled (issue 13: "growth under 1 MiB after the
/// first minute").
pub const RSS_GROWTH_LIMIT: i64 = 1 << 20;

/// The time after which RSS counts as settled: the first minute, or a quarter of a soak
/// shorter than four minutes (so a short validation run has samples to judge).
pub fn settle_s(duration_s: f64) -> f64 {
    60.0_f64.min(duration_s / 4.0)
}

/// One verdict of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    pub name: String,
    pub pass: bool,
    pub detail: String,
}

fn verdict(name: &str, pass: bool, detail: String) -> Verdict {
    Verdict {
        name: name.to_string(),
        pass,
        detail,
    }
}

/// What the verdicts are judged on.
#[derive(Debug, Clone)]
pub struct Judged<'a> {
    pub samples: &'a [Sample],
    pub settle_s: f64,
    pub disk_limit_bytes: u64,
    /// Heap allocations in each loop from its report (`None`: no report or not counted).
    pub controller_allocations: Option<u64>,
    pub plant_allocations: Option<u64>,
    pub losses: &'a [ExplainedLoss],
    pub faults: &'a [FaultSeen],
    /// Why the soak ended early, if it did (a fault, a daemon gone).
    pub ended_early: Option<&'a str>,
}

/// The verdicts: RSS flat after it settled, disk bounded, 0 allocations in both loops,
/// every loss explained, every fault a host stall (re-armed), the soak ran its whole length.
pub fn verdicts(j: &Judged) -> Vec<Verdict> {
    let mut v = Vec::new();
    for (name, pick) in [("controller RSS flat", 0usize), ("plant RSS flat", 1usize)] {
        let series: Vec<(f64, u64)> = j
            .samples
            .iter()
            .filter_map(|s| [s.controller_rss, s.plant_rss][pick].map(|r| (s.t_s, r)))
            .collect();
        v.push(match growth(&series, j.settle_s) {
            Some(g) => verdict(
                name,
                g < RSS_GROWTH_LIMIT,
                format!(
                    "grew {:.1} KiB after {:.0} s (limit {} KiB)",
                    g as f64 / 1024.0,
                    j.settle_s,
                    RSS_GROWTH_LIMIT / 1024
                ),
            ),
            None => verdict(name, false, format!("no sample after {:.0} s", j.settle_s)),
        });
    }
    let disk = j.samples.iter().map(|s| s.disk_bytes).max().unwrap_or(0);
    v.push(verdict(
        "disk bounded",
        !j.samples.is_empty() && disk <= j.disk_limit_bytes,
        format!(
            "run folder at most {:.1} MiB (limit {:.0} MiB)",
            disk as f64 / 1048576.0,
            j.disk_limit_bytes as f64 / 1048576.0
        ),
    ));
    for (name, a) in [
        ("controller loop allocations 0", j.controller_allocations),
        ("plant loop allocations 0", j.plant_allocations),
    ] {
        v.push(match a {
            Some(n) => verdict(name, n == 0, format!("{n} heap allocations")),
            None => verdict(name, false, "not in the daemon's report".to_string()),
        });
    }
    let unexplained: Vec<&ExplainedLoss> = j.losses.iter().filter(|l| l.cause.is_none()).collect();
    let frames: u64 = j.losses.iter().map(|l| l.loss.frames).sum();
    v.push(verdict(
        "frames lost explained",
        unexplained.is_empty(),
        format!(
            "{frames} frames lost in {} gaps, {} unexplained",
            j.losses.len(),
            unexplained.len()
        ),
    ));
    let bad: Vec<&FaultSeen> = j.faults.iter().filter(|f| f.host_stall.is_none()).collect();
    v.push(verdict(
        "faults explained by host stalls",
        bad.is_empty(),
        match bad.first() {
            None if j.faults.is_empty() => "no fault latched".to_string(),
            None => format!("{} faults, each a host stall, re-armed", j.faults.len()),
            Some(f) => format!(
                "{} at {:.1} s is not a host stall: {}",
                f.fault, f.t_s, f.cause
            ),
        },
    ));
    v.push(verdict(
        "ran its whole length",
        j.ended_early.is_none(),
        j.ended_early.unwrap_or("yes").to_string(),
    ));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stall(t_s: f64, side: Side, ms: f64) -> Stall {
        Stall {
            t_s,
            side,
            length_us: ms * 1e3,
        }
    }

    fn loss(t_s: f64, channel: Channel) -> Loss {
        Loss {
            t_s,
            channel,
            frames: 3,
        }
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn a_loss_is_explained_by_a_near_stall_long_enough_to_overflow_its_receiver() {
        let stalls = [
            stall(10.0, Side::Plant, 17.0),
            stall(30.0, Side::Controller, 17.0),
            stall(50.0, Side::Controller, 25.0),
        ];
        let losses = [
            loss(10.5, Channel::Command), // the plant's 16-frame buffer: 17 ms overflows it
            loss(30.5, Channel::Command), // a 17 ms controller stall does not overflow the plant's
            loss(49.0, Channel::Sensor),  // 25 ms >= HOST_STALL_US: a host stall
            loss(90.0, Channel::Sensor),  // nothing near
        ];
        let e = explain(&losses, &stalls, &[], MS);
        assert!(e[0]
            .cause
            .as_deref()
            .unwrap()
            .contains("the plant stalled 17.0 ms"));
        assert_eq!(e[1].cause, None);
        assert!(e[2]
            .cause
            .as_deref()
            .unwrap()
            .contains("controller stalled 25.0"));
        assert_eq!(e[3].cause, None);
    }

    #[test]
    fn a_fault_event_near_a_loss_is_its_other_cause_but_state_changes_are_not() {
        let events = [
            SeenEvent {
                t_s: 20.0,
                source: "controller".into(),
                kind: "state".into(),
                reason: "running -> holding".into(),
            },
            SeenEvent {
                t_s: 60.0,
                source: "controller".into(),
                kind: "sensor_stale".into(),
                reason: "the plant process exited".into(),
            },
        ];
        let e = explain(
            &[loss(20.5, Channel::Sensor), loss(61.0, Channel::Sensor)],
            &[],
            &events,
            MS,
        );
        assert_eq!(e[0].cause, None);
        assert!(e[1].cause.as_deref().unwrap().contains("sensor_stale"));
    }

    #[test]
    fn only_a_timing_fault_with_a_host_stall_before_it_and_the_plant_alive_is_re_armed() {
        let stalls = [
            stall(99.0, Side::Plant, 60.0),
            stall(50.0, Side::Controller, 5.0),
        ];
        let f = classify("sensor_stale", "", 99.05, true, &stalls);
        assert!(f
            .host_stall
            .as_deref()
            .unwrap()
            .contains("plant tick max 60000"));
        // The same fault with the plant gone (killed): never a host stall.
        assert_eq!(
            classify("sensor_stale", "", 99.05, false, &stalls).host_stall,
            None
        );
        // A stall after the lookback's end, or too short, or too early, explains nothing.
        assert_eq!(
            classify("deadline_fault", "", 50.1, true, &stalls).host_stall,
            None
        );
        assert_eq!(
            classify("deadline_fault", "", 102.0, true, &stalls).host_stall,
            None
        );
        // A limit right after a host stall is the law's answer to it; later, it is not.
        let f = classify("limit_exceeded", "torque", 99.05, true, &stalls);
        assert!(f.cause.contains("the law's answer"), "{}", f.cause);
        let f = classify("limit_exceeded", "torque", 99.4, true, &stalls);
        assert_eq!(f.host_stall, None);
        // Other faults are never a host stall's.
        let f = classify("invalid_frame", "", 99.05, true, &stalls);
        assert_eq!(f.host_stall, None);
        assert!(f.cause.contains("not a timing fault"));
        assert_eq!(
            classify("operator_stop", "", 99.05, true, &stalls).host_stall,
            None
        );
    }

    #[test]
    fn rss_growth_counts_from_the_first_settled_sample() {
        let s = [
            (0.0, 100),
            (10.0, 5_000),
            (60.0, 6_000),
            (70.0, 6_500),
            (80.0, 6_200),
        ];
        assert_eq!(growth(&s, 60.0), Some(500));
        assert_eq!(growth(&s, 81.0), None);
        // Shrinking is not growth.
        assert_eq!(growth(&[(60.0, 6_000), (61.0, 5_000)], 60.0), Some(0));
        assert_eq!(settle_s(3600.0), 60.0);
        assert_eq!(settle_s(20.0), 5.0);
    }

    fn sample(t_s: f64, rss: u64, disk: u64) -> Sample {
        Sample {
            t_s,
            controller_rss: Some(rss),
            plant_rss: Some(rss),
            controller_rss_anon: None,
            plant_rss_anon: None,
            shm_bytes: 0,
            shm_files: 0,
            disk_bytes: disk,
        }
    }

    #[test]
    fn verdicts_pass_only_when_everything_holds() {
        let samples = [
            sample(0.0, 1 << 20, 10),
            sample(70.0, 5 << 20, 20),
            sample(80.0, 5 << 20, 30),
        ];
        let explained = [ExplainedLoss {
            loss: loss(1.0, Channel::Sensor),
            cause: Some("x".into()),
        }];
        let rearmed = [classify(
            "sensor_stale",
            "",
            1.0,
            true,
            &[stall(1.0, Side::Plant, 30.0)],
        )];
        let good = Judged {
            samples: &samples,
            settle_s: 60.0,
            disk_limit_bytes: 100,
            controller_allocations: Some(0),
            plant_allocations: Some(0),
            losses: &explained,
            faults: &rearmed,
            ended_early: None,
        };
        assert!(
            verdicts(&good).iter().all(|v| v.pass),
            "{:?}",
            verdicts(&good)
        );
        let failed = |j: &Judged| -> Vec<String> {
            verdicts(j)
                .into_iter()
                .filter(|v| !v.pass)
                .map(|v| v.name)
                .collect()
        };
        let grown = [sample(60.0, 1 << 20, 10), sample(70.0, (2 << 20) + 1, 10)];
        assert_eq!(
            failed(&Judged {
                samples: &grown,
                ..good.clone()
            }),
            ["controller RSS flat", "plant RSS flat"]
        );
        assert_eq!(
            failed(&Judged {
                disk_limit_bytes: 29,
                ..good.clone()
            }),
            ["disk bounded"]
        );
        assert_eq!(
            failed(&Judged {
                plant_allocations: Some(1),
                controller_allocations: None,
                ..good.clone()
            }),
            ["controller loop allocations 0", "plant loop allocations 0"]
        );
        let unexplained = [ExplainedLoss {
            cause: None,
            ..explained[0].clone()
        }];
        assert_eq!(
            failed(&Judged {
                losses: &unexplained,
                ..good.clone()
            }),
            ["frames lost explained"]
        );
        let killed = [classify("sensor_stale", "", 1.0, false, &[])];
        assert_eq!(
            failed(&Judged {
                faults: &killed,
                ended_early: Some("sensor_stale"),
                ..good.clone()
            }),
            ["faults explained by host stalls", "ran its whole length"]
        );
    }
}
