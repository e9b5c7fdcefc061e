//! The scenario schema: one complete experiment (arm, timing, real-time set-up, law,
//! trajectory, plant, hardware backend), as read from TOML and as written back resolved into a run folder.

use crate::angle_frame::AngleFrame;
use crate::guided_path::GuidedCircleConfig;
use crate::hardware_config::HardwareBackend;
use crate::law_config::ActuatorConfig;
use crate::trajectory_config::{MatsuokaConfig, SureshCircleConfig, XyStepsConfig};
use arm_model::ArmParams;
use armloop_rt::RtRequest;
use serde::{Deserialize, Serialize};

pub use crate::safety_config::SafetyConfig;

/// A resolved, validated scenario. Serializing it gives a self-contained file (the arm inline)
/// that loads back to the same scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in reports.
    pub name: String,
    /// One line for a person.
    #[serde(default)]
    pub description: String,
    /// Names the channels `hil/<arm_name>/...`; several arms can run side by side.
    #[serde(default = "default_arm_name")]
    pub arm_name: String,
    /// The arm (resolved; in a file it may also be `"builtin:<preset>"` or a path).
    pub arm: ArmParams,
    /// Periods, duration, deadline budget.
    pub timing: TimingConfig,
    /// Real-time set-up of each daemon.
    #[serde(default)]
    pub rt: RtSection,
    /// The control law's name, the velocity estimator and the actuator interface.
    pub controller: ControllerConfig,
    /// `[law]`: the settings of the law `controller.law` names, kept as TOML: the law
    /// deserializes and validates its own table (the controller's law registry), so this
    /// crate depends on no law.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub law: toml::Table,
    /// The time reference a tracking law follows (absent: none, e.g. a hold law); 000's
    /// guided circle is a path the user's force advances, read by its law and its operator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectoryConfig>,
    /// The emulated plant.
    pub plant: PlantConfig,
    /// Watchdog limits.
    #[serde(default)]
    pub safety: SafetyConfig,
    /// `[hardware]`: the backend serving the channels (absent: the emulator).
    #[serde(default, skip_serializing_if = "HardwareBackend::is_emulator")]
    pub hardware: HardwareBackend,
    /// `[output]`: rotation of the run folder's streams and the report interval (absent:
    /// batch runs write one file each, service mode rotates with the defaults).
    #[serde(default, skip_serializing_if = "crate::OutputConfig::is_default")]
    pub output: crate::OutputConfig,
}

impl Scenario {
    /// The backend that serves this arm's channels.
    pub fn hardware(&self) -> &HardwareBackend {
        &self.hardware
    }
}

fn default_arm_name() -> String {
    "arm0".to_string()
}

/// `[timing]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingConfig {
    /// Control period (µs), 100..=10000 (10 kHz to 100 Hz).
    pub period_us: u64,
    /// Run length (s); absent = one whole trajectory.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// A cycle whose command is published later than release + budget is a deadline miss (µs);
    /// absent = half the period.
    #[serde(default)]
    pub deadline_budget_us: Option<u64>,
    /// How long a daemon waits for its peer at start-up (s).
    #[serde(default = "default_start_timeout")]
    pub start_timeout_s: f64,
    /// Where, within the plant's period, the controller's release falls (fraction of T):
    /// the controller reads the sensor frame the plant published at phase 0.
    #[serde(default = "default_phase")]
    pub controller_phase: f64,
    /// What releases a controller cycle: its own timer (default) or each sensor frame.
    #[serde(default)]
    pub trigger: TriggerMode,
    /// How the controller's timer-mode loop waits for a release: sleep the whole wait
    /// (default) or sleep, then spin the last `spin_us` (issue 15).
    #[serde(default)]
    pub wake: WakeMode,
    /// `wake = "sleep_spin"`: the spin margin before each release (µs), 1..=100 and at most
    /// half the period.
    #[serde(default = "default_spin_us")]
    pub spin_us: u64,
}

/// `[timing] trigger`: what releases a controller cycle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TriggerMode {
    /// The controller's own hard-periodic timer (release k = t0 + k T); the plant applies a
    /// command at its next tick, so the plant-side round trip is about one period.
    #[default]
    Timer,
    /// The plant/driver is the clock master: it notifies `hil/<arm>/sensor_event` after each
    /// sensor frame, the controller wakes on it and answers on `hil/<arm>/command_event`, and
    /// the plant waits briefly for that command (lowest sensor-to-actuation latency).
    Sensor,
}

impl TriggerMode {
    /// "timer" or "sensor", as reports print it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Timer => "timer",
            Self::Sensor => "sensor",
        }
    }
}

/// The largest `[timing] spin_us` (µs): at 1 kHz, 10 % of a core.
pub const MAX_SPIN_US: u64 = 100;

/// `[timing] wake`: how the controller's timer-mode loop waits for its release.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WakeMode {
    /// `clock_nanosleep` to the release: no CPU spent waiting; the wake-up tail is the
    /// host's timer and scheduler latency.
    #[default]
    Sleep,
    /// `clock_nanosleep` to `spin_us` before the release, then poll CLOCK_MONOTONIC to it:
    /// the timer's lateness is hidden inside the margin, at the cost of up to
    /// `spin_us / period_us` of the controller's core (less the sleep's own lateness).
    SleepSpin,
}

impl WakeMode {
    /// "sleep" or "sleep_spin", as the scenario and reports spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Sleep => "sleep",
            Self::SleepSpin => "sleep_spin",
        }
    }
}

fn default_start_timeout() -> f64 {
    10.0
}
fn default_phase() -> f64 {
    0.25
}
/// ASSUMPTION (issue 15, not from a paper): half the 100 µs ceiling, 5 % of a core at 1 kHz.
/// A timer that wakes a FIFO thread later than the margin still shows in the wake-up figures;
/// a host with such a tail wants a larger margin, up to 100.
fn default_spin_us() -> u64 {
    50
}

impl TimingConfig {
    /// The period in ns.
    pub fn period_ns(&self) -> u64 {
        self.period_us * 1_000
    }
    /// The spin margin in ns: `spin_us` with `wake = "sleep_spin"`, 0 with `wake = "sleep"`.
    pub fn spin_ns(&self) -> u64 {
        match self.wake {
            WakeMode::Sleep => 0,
            WakeMode::SleepSpin => self.spin_us * 1_000,
        }
    }
    /// The deadline budget in ns.
    pub fn deadline_budget_ns(&self) -> u64 {
        self.deadline_budget_us
            .map(|b| b * 1_000)
            .unwrap_or(self.period_ns() / 2)
    }
}

/// `[rt]`: one request per daemon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtSection {
    /// The controller's loop thread.
    #[serde(default = "default_controller_rt")]
    pub controller: RtRequest,
    /// The plant's (or driver's) loop thread.
    #[serde(default = "default_plant_rt")]
    pub plant: RtRequest,
}

impl Default for RtSection {
    fn default() -> Self {
        Self {
            controller: default_controller_rt(),
            plant: default_plant_rt(),
        }
    }
}

impl RtSection {
    /// The controller's request, its `housekeeping_cpus` resolved against `allowed` (the CPUs
    /// the process may use, [`armloop_rt::allowed_cpus`]) when the scenario leaves it out.
    pub fn controller_request(&self, allowed: &[usize]) -> RtRequest {
        self.resolved(&self.controller, allowed)
    }

    /// The plant's (or driver's) request, resolved as [`RtSection::controller_request`].
    pub fn plant_request(&self, allowed: &[usize]) -> RtRequest {
        self.resolved(&self.plant, allowed)
    }

    fn resolved(&self, req: &RtRequest, allowed: &[usize]) -> RtRequest {
        let mut req = req.clone();
        if req.housekeeping_cpus.is_none() {
            req.housekeeping_cpus = self.default_housekeeping_cpus(allowed);
        }
        req
    }

    /// Where both daemons' non-real-time threads go by default: the allowed CPUs no loop is
    /// pinned to; when the two loops take every CPU (a 2-CPU host), every CPU but the
    /// controller's, whose wake-up is the one held to the deadline; `None` (leave them where
    /// they are) when that leaves nothing either, or nothing is known of the host.
    pub fn default_housekeeping_cpus(&self, allowed: &[usize]) -> Option<Vec<usize>> {
        let loops = [self.controller.cpu, self.plant.cpu];
        let free: Vec<usize> = allowed
            .iter()
            .copied()
            .filter(|c| !loops.contains(&Some(*c)))
            .collect();
        if !free.is_empty() {
            return Some(free);
        }
        let not_controller: Vec<usize> = allowed
            .iter()
            .copied()
            .filter(|c| self.controller.cpu != Some(*c))
            .collect();
        (!not_controller.is_empty()).then_some(not_controller)
    }
}

fn default_controller_rt() -> RtRequest {
    RtRequest {
        fifo_priority: Some(80),
        cpu: Some(1),
        lock_memory: true,
        hold_cpu_dma_latency: true,
        housekeeping_cpus: None,
    }
}
fn default_plant_rt() -> RtRequest {
    RtRequest {
        fifo_priority: Some(79),
        cpu: Some(0),
        lock_memory: true,
        hold_cpu_dma_latency: true,
        housekeeping_cpus: None,
    }
}

/// `[controller]`: which law runs (its settings are the top-level `[law]` table), how joint
/// velocity is estimated, and what the controller commands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The law's name, as the controller's law registry knows it (e.g. "method1").
    pub law: String,
    /// How joint velocity is estimated from the encoders.
    pub velocity: VelocityEstimatorConfig,
    /// What the controller commands (joint torques unless the rig takes motor currents).
    #[serde(default)]
    pub actuator: ActuatorConfig,
}

/// `[controller.velocity]`: the joint-velocity estimator (SEEDS-SPEC §3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "estimator", rename_all = "snake_case", deny_unknown_fields)]
pub enum VelocityEstimatorConfig {
    /// (q_k − q_{k−1}) / T: one encoder count is 6.4 rad/s at 1 ms on the Micro-Box rig.
    BackwardDifference,
    /// The backward difference through a first-order low-pass of cut-off `cutoff_hz`.
    FilteredDifference { cutoff_hz: f64 },
    /// The plant's measured velocity (`HAS_VELOCITY` in the sensor frame); refused at start if absent.
    Measured,
    /// A second-order tracking observer on the encoder angle (both poles at 2 pi bandwidth_hz):
    /// q_hat' = v_hat + 2 w (q − q_hat), v_hat' = w^2 (q − q_hat).
    Observer { bandwidth_hz: f64 },
}

impl VelocityEstimatorConfig {
    /// A short description for reports.
    pub fn describe(&self) -> String {
        match self {
            Self::BackwardDifference => "backward_difference".to_string(),
            Self::FilteredDifference { cutoff_hz } => {
                format!("filtered_difference({cutoff_hz} Hz)")
            }
            Self::Measured => "measured".to_string(),
            Self::Observer { bandwidth_hz } => format!("observer({bandwidth_hz} Hz)"),
        }
    }
}

/// `[trajectory]`: the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectoryConfig {
    /// 002 eq. (4.1): x = cx + ax cos phi, y = cy + ay sin phi, phi = 2 pi (1 − cos t), after a hold.
    MicroboxEllipse {
        /// Centre (m); the paper's (0.18, 0.06), errata 002-6.
        center: [f64; 2],
        /// Semi-axes (m); the paper's (0.044, 0.06).
        semi_axes: [f64; 2],
        /// Hold at the start point before t = 0 of eq. (4.1) (s); the paper's 1 s.
        hold_s: f64,
    },
    /// 002 Figs. 7-10: XY steps from a start point to each target and back.
    XySteps(XyStepsConfig),
    /// 001 eq. (10), corrected per errata 001-1.
    SureshCircle(SureshCircleConfig),
    /// 001: the Matsuoka oscillator's output as a joint reference.
    Matsuoka(MatsuokaConfig),
    /// 000 §1.2 (c): the predefined path P(s), advanced by the user's force (not by time).
    GuidedCircle(GuidedCircleConfig),
}

/// The plant model the emulator integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// The rigid arm of `arm` with its viscous damping, torques applied at the joints.
    RigidArm,
    /// The Micro-Box rig (002): the arm driven by a DC geared motor per joint through a D/A,
    /// taking motor currents; its `[plant.motors]` is the plant emulator's to check.
    MicroboxRig,
    /// The dual-worm arm of 000 (two worms per joint, backlash cancelled), taking motor
    /// torques [alpha1, beta1, alpha2, beta2]; needs `[plant.dual_worm]` and `[plant.operator]`.
    DualWormArm,
    /// The single-worm baseline (one worm per joint, ordinary backlash) of the same rig.
    SingleWormArm,
}

impl PlantModel {
    /// The model's name as a file writes it (e.g. "microbox_rig").
    pub fn as_str(self) -> &'static str {
        match self {
            Self::RigidArm => "rigid_arm",
            Self::MicroboxRig => "microbox_rig",
            Self::DualWormArm => "dual_worm_arm",
            Self::SingleWormArm => "single_worm_arm",
        }
    }

    /// True for the worm-driven rigs of 000: they take worm motor torques, not joint torques.
    pub fn worm_driven(self) -> bool {
        matches!(self, Self::DualWormArm | Self::SingleWormArm)
    }
}

/// `[plant]`: the keys every plant has or that others read (the model, the initial state, the
/// driver's command timeout); every other key, with its sub-tables (`[plant.motors]`,
/// `[plant.dual_worm]`, ...), is the model's own config, kept as TOML in `settings`: the plant
/// emulator's registry deserializes and validates it, so this crate depends on no plant.
/// (`deny_unknown_fields` does not combine with `flatten`: the plant's own struct refuses an
/// unknown key, by name.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Model.
    pub model: PlantModel,
    /// Initial joint angles (rad, frame A).
    pub initial_q: [f64; 2],
    /// Initial joint velocities (rad/s).
    #[serde(default)]
    pub initial_dq: [f64; 2],
    /// Brake if no fresh command arrived within this long (s). Absent:
    /// [`DEFAULT_COMMAND_TIMEOUT_S`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_timeout_s: Option<f64>,
    /// Retired (periods): replaced by `command_timeout_s`.
    #[serde(default, skip_serializing)]
    pub command_timeout_periods: Option<crate::safety_config::RetiredKey>,
    /// The frame `initial_q` is written in; loading converts frame B to frame A.
    #[serde(default)]
    pub initial_q_frame: AngleFrame,
    /// The model's own keys and tables, as written (see `plant_table.rs`).
    #[serde(flatten)]
    pub settings: toml::Table,
}

/// The default command timeout (s), and the default sensor stale limit and `max_late_s`.
///
/// Why 50 ms: it is the time the arm may run on without a fresh command (or the controller
/// without a fresh frame) before it is braked, so it is set by the travel it allows at the
/// scenario's velocity limit: per joint dq_max × timeout, at the tip at most
/// (l1 + 2 l2) dq_max × timeout (|J q'| with both joints at dq_max). For the 000 worm arm
/// (dq_max 0.5 rad/s, l1 = 0.45 m, l2 = 0.415 m) that is 0.025 rad and 32 mm; for the
/// Micro-Box arm of 002 (dq_max 12.57 rad/s, the gearmotor's top speed, links of 0.12 m)
/// 0.63 rad and 0.23 m, a loose bound because its dq_max is the motor's, far above what the
/// ellipse needs. A scenario whose arm is faster, or whose envelope is tighter, sets
/// `command_timeout_s` and `sensor_stale_s` lower by the same product. ASSUMPTION: 50 ms, no
/// paper gives a timeout. It is not chosen from a host's stalls: a stall longer than this is a
/// correct fault (README "What to expect").
/// A controller that dies is seen at once (the driver watches its process through a pidfd);
/// the timeout only has to catch one that is alive but silent.
pub const DEFAULT_COMMAND_TIMEOUT_S: f64 = 0.05;

impl PlantConfig {
    /// The command timeout (s): as given, or [`DEFAULT_COMMAND_TIMEOUT_S`].
    pub fn command_timeout_s(&self) -> f64 {
        self.command_timeout_s.unwrap_or(DEFAULT_COMMAND_TIMEOUT_S)
    }

    /// The command timeout in ns.
    pub fn command_timeout_ns(&self) -> u64 {
        // Validated: finite, 3 periods to 10 s, so the product fits.
        (self.command_timeout_s() * 1e9).round() as u64
    }
}
