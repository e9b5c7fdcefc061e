//! The text of the systemd units `armloop install-units` writes: the template units of the
//! plant emulator, the hardware driver and the controller (instance name `%i` = the arm's
//! name), and the per-arm drop-in that binds a controller to the backend its scenario names.
//! Each directive carries a comment saying why it is there (README, Running under systemd).

use std::path::Path;

/// `WatchdogSec=` of every unit. ASSUMPTION (no datasheet): 2 s is far above a host stall
/// (tens of ms) and the notifier's 1 s check interval, and short against a stuck arm.
pub const WATCHDOG_SEC: u32 = 2;
/// `LimitRTPRIO=`: the scenarios' `[rt]` tables choose the priority; this only permits it.
pub const LIMIT_RTPRIO: u32 = 99;
/// `RestartSec=` of the units that restart. ASSUMPTION: long enough for the dead process's
/// iceoryx2 node to be cleaned up by the next start.
pub const RESTART_SEC: u32 = 2;

/// What every unit of one installation shares.
#[derive(Debug, Clone)]
pub struct Common {
    /// `User=`: the access model's one user (README, Access and threat model).
    pub user: String,
    /// Absolute folder of `controller`, `plant-emulator` and `hw-driver`.
    pub bin_dir: String,
    /// Absolute folder of the per-arm scenarios (`<config_dir>/<arm>.toml`).
    pub config_dir: String,
    /// The iceoryx2 root every daemon of every arm uses (`ARMLOOP_IPC_ROOT`).
    pub ipc_root: String,
}

/// Which daemon serves an arm's sensor and command channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// `plant-emulator run` (no `[hardware]` table, or `backend = "emulator"`).
    Plant,
    /// `hw-driver run` (`[hardware] backend = "dynamixel"` or `"replay"`).
    Driver,
}

impl Backend {
    /// The template unit's name.
    pub fn template(self) -> &'static str {
        match self {
            Backend::Plant => "armloop-plant@.service",
            Backend::Driver => "armloop-driver@.service",
        }
    }

    /// The unit of arm `arm`.
    pub fn instance(self, arm: &str) -> String {
        match self {
            Backend::Plant => format!("armloop-plant@{arm}.service"),
            Backend::Driver => format!("armloop-driver@{arm}.service"),
        }
    }
}

/// The controller's template unit's name.
pub const CONTROLLER_TEMPLATE: &str = "armloop-controller@.service";

/// The drop-in folder of arm `arm`'s controller.
pub fn controller_dropin_dir(arm: &str) -> String {
    format!("armloop-controller@{arm}.service.d")
}

/// The drop-in file's name inside [`controller_dropin_dir`].
pub const DROPIN_FILE: &str = "backend.conf";

fn bin(c: &Common, name: &str) -> String {
    Path::new(&c.bin_dir).join(name).display().to_string()
}

fn scenario_path(c: &Common) -> String {
    format!("{}/%i.toml", c.config_dir.trim_end_matches('/'))
}

/// The `[Service]` lines all three units share.
fn service_common(c: &Common) -> String {
    format!(
        "\
# sd_notify: READY=1 once the daemon's channels are open, WATCHDOG=1 only while its
# real-time loop ticks (armloop_rt::notify), STOPPING=1 on SIGTERM.
Type=notify
NotifyAccess=main
WatchdogSec={WATCHDOG_SEC}s
# The access model's one user: owner of the iceoryx2 root, the daemons and every operator tool.
User={user}
# Every armloop process of every arm must see the same iceoryx2 root.
Environment=ARMLOOP_IPC_ROOT={root}
# iceoryx2 keeps its services in /dev/shm and under the root in /tmp: RemoveIPC=yes would
# delete them when the user logs out, a private /tmp would hide the root from the peer.
RemoveIPC=no
PrivateTmp=no
# SCHED_FIFO and mlockall(MCL_CURRENT|MCL_FUTURE) for a user that is not root.
LimitRTPRIO={LIMIT_RTPRIO}
LimitMEMLOCK=infinity
# The run folder /var/lib/armloop/<arm>, created and owned for User= (shared by the arm's
# daemons: reports, telemetry, .hlog files).
StateDirectory=armloop/%i
StateDirectoryMode=0750
WorkingDirectory=/var/lib/armloop/%i
KillSignal=SIGTERM
TimeoutStopSec=15s
",
        user = c.user,
        root = c.ipc_root,
    )
}

fn unit_common(description: &str, c: &Common) -> String {
    format!(
        "\
# Written by `armloop install-units` (README, Running under systemd). Instance name = arm name.
[Unit]
Description={description} of arm %i
# The arm's scenario, installed by `armloop install-units --scenario FILE`.
AssertPathExists={scenario}
StartLimitIntervalSec=60s
StartLimitBurst=3
",
        scenario = scenario_path(c),
    )
}

/// One daemon's template unit: the shared `[Unit]` and `[Service]` lines around its own
/// `ExecStart=` (the binary `exe` with `args`, the run folder last) and its own `tail` lines.
fn daemon_unit(c: &Common, description: &str, exe: &str, args: &str, tail: &str) -> String {
    format!(
        "\
{unit}
[Service]
ExecStart={exe} {args} --scenario {scenario} --out /var/lib/armloop/%i
{service}{tail}
[Install]
WantedBy=multi-user.target
",
        unit = unit_common(description, c),
        exe = bin(c, exe),
        scenario = scenario_path(c),
        service = service_common(c),
    )
}

/// `armloop-plant@.service`: the emulated arm, restarted on failure.
pub fn plant_unit(c: &Common) -> String {
    daemon_unit(
        c,
        "armloop plant emulator",
        "plant-emulator",
        "run",
        &format!(
            "\
# A plant that died is brought back; it starts braked (waiting for its first ENABLE).
Restart=on-failure
RestartSec={RESTART_SEC}s
TimeoutStartSec=30s
"
        ),
    )
}

/// `armloop-driver@.service`: `hw-driver run` of a real arm, restarted on failure.
pub fn driver_unit(c: &Common) -> String {
    daemon_unit(
        c,
        "armloop hardware driver",
        "hw-driver",
        "run",
        &format!(
            "\
# The serial adapter (/dev/ttyUSB*) belongs to group dialout.
SupplementaryGroups=dialout
# A driver that failed is brought back; the servos start torque-off (braked).
Restart=on-failure
RestartSec={RESTART_SEC}s
TimeoutStartSec=60s
"
        ),
    )
}

/// `armloop-controller@.service`: the service-mode controller. Bound to its arm's plant or
/// driver by the per-arm drop-in ([`controller_dropin`]).
pub fn controller_unit(c: &Common) -> String {
    daemon_unit(
        c,
        "armloop controller (service mode)",
        "controller",
        "--service",
        &format!(
            "\
# A crashed or watchdog-killed controller comes back parked (every command BRAKE): the
# restart moves nothing, and a brake the plant latched still needs `armloop ctl <arm> rearm`.
# A latched fault does not end the controller, so Restart= never clears one.
Restart=on-failure
RestartSec={RESTART_SEC}s
# It waits up to the scenario's start_timeout_s for the plant's first frame before READY=1.
TimeoutStartSec=60s
"
        ),
    )
}

/// The drop-in `armloop-controller@<arm>.service.d/backend.conf`: the controller of `arm`
/// starts after its plant or driver is ready and stops when that one stops.
pub fn controller_dropin(arm: &str, backend: Backend, scenario_file: &str) -> String {
    let unit = backend.instance(arm);
    format!(
        "\
# Written by `armloop install-units` for arm {arm} (scenario {scenario_file}): its
# [hardware] table names {what}.
[Unit]
# Starting the controller starts its plant or driver; it stops when that one stops or fails
# (a restarted plant is not re-armed by a controller restart: a person starts it again).
BindsTo={unit}
# READY=1 of the plant or driver (Type=notify) before the controller starts.
After={unit}
",
        what = match backend {
            Backend::Plant => "the emulator (plant-emulator)",
            Backend::Driver => "real hardware (hw-driver)",
        },
    )
}

/// The bridge's unit (one per host, not a template).
pub const BRIDGE_UNIT: &str = "armloop-bridge.service";
/// The bridge's zenoh configuration in the config folder, written by the administrator
/// (endpoints are the host's own choice; README, Across machines).
pub const BRIDGE_CONFIG: &str = "bridge.json5";

/// `armloop-bridge.service`: `armloop bridge` of this host, not real time.
pub fn bridge_unit(c: &Common) -> String {
    let config = format!("{}/{BRIDGE_CONFIG}", c.config_dir.trim_end_matches('/'));
    format!(
        "\
# Written by `armloop install-units` (README, Across machines). One per host.
[Unit]
Description=armloop zenoh bridge: every live arm's telemetry, events and status
# The host's zenoh endpoints (listen/connect), written by the administrator.
AssertPathExists={config}
Wants=network-online.target
After=network-online.target
StartLimitIntervalSec=60s
StartLimitBurst=3

[Service]
# Not real time: a plain process (SCHED_OTHER, no CPU pinned), niced below the daemons'
# non-real-time threads; it only subscribes to the arms' channels.
Type=simple
ExecStart={exe} bridge --config {config}
User={user}
# The iceoryx2 root of the arms it bridges.
Environment=ARMLOOP_IPC_ROOT={root}
RemoveIPC=no
PrivateTmp=no
Nice=10
Restart=on-failure
RestartSec={RESTART_SEC}s
KillSignal=SIGTERM
TimeoutStopSec=15s

[Install]
WantedBy=multi-user.target
",
        exe = bin(c, "armloop"),
        user = c.user,
        root = c.ipc_root,
    )
}
