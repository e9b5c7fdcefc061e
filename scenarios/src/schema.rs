//! The scenario schema: one complete experiment (arm, timing, real-time set-up, law,
//! trajectory, plant), as read from TOML and as written back resolved into a run folder.

use arm_model::{ArmParams, Elbow};
use armloop_rt::RtRequest;
use serde::{Deserialize, Serialize};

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
    /// The control law and its settings.
    pub controller: ControllerConfig,
    /// The reference the law tracks.
    pub trajectory: TrajectoryConfig,
    /// The emulated plant.
    pub plant: PlantConfig,
    /// Watchdog limits.
    #[serde(default)]
    pub safety: SafetyConfig,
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
}

fn default_start_timeout() -> f64 {
    10.0
}
fn default_phase() -> f64 {
    0.25
}

impl TimingConfig {
    /// The period in ns.
    pub fn period_ns(&self) -> u64 {
        self.period_us * 1_000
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

fn default_controller_rt() -> RtRequest {
    RtRequest {
        fifo_priority: Some(80),
        cpu: Some(1),
        lock_memory: true,
        hold_cpu_dma_latency: true,
    }
}
fn default_plant_rt() -> RtRequest {
    RtRequest {
        fifo_priority: Some(79),
        cpu: Some(0),
        lock_memory: true,
        hold_cpu_dma_latency: true,
    }
}

/// Which control law the controller runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// 002 Method 1: inverse kinematics + independent joint PD with acceleration feed-forward.
    Method1,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The law.
    pub law: LawKind,
    /// How joint velocity is estimated from the encoders.
    pub velocity: VelocityEstimatorConfig,
    /// Settings of `law = "method1"`.
    #[serde(default)]
    pub method1: Option<Method1Config>,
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
        }
    }
}

/// `[controller.method1]`: 002 eqs. (3.1)-(3.4) and Method 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Method1Config {
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// IK branch.
    #[serde(default = "default_elbow")]
    pub elbow: Elbow,
}

fn default_elbow() -> Elbow {
    Elbow::Positive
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
}

/// The plant model the emulator integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// The rigid arm of `arm` with its viscous damping, torques applied at the joints.
    RigidArm,
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Model.
    pub model: PlantModel,
    /// Initial joint angles (rad, frame A).
    pub initial_q: [f64; 2],
    /// Initial joint velocities (rad/s).
    #[serde(default)]
    pub initial_dq: [f64; 2],
    /// Fixed integration sub-steps per period.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// Encoder counts per revolution (980 on the Micro-Box rig: 245 ppr × 4).
    pub encoder_counts_per_rev: u32,
    /// Brake if no fresh command arrived within this many periods. Absent: 3 periods, but
    /// never less than [`MIN_DEFAULT_COMMAND_TIMEOUT_NS`] (see [`PlantConfig::command_timeout_ns`]).
    #[serde(default)]
    pub command_timeout_periods: Option<u32>,
}

/// The shortest default command timeout (10 ms). This host's hypervisor stalls a process for
/// 3-6 ms every few hundred ms (MACHINE-NOTES.md); at 1 kHz a 3-period timeout would brake the
/// arm on most runs without anything being wrong. An explicit `command_timeout_periods` is
/// taken as given.
pub const MIN_DEFAULT_COMMAND_TIMEOUT_NS: u64 = 10_000_000;

impl PlantConfig {
    /// The command timeout in ns for a period of `period_ns`.
    pub fn command_timeout_ns(&self, period_ns: u64) -> u64 {
        match self.command_timeout_periods {
            Some(n) => u64::from(n) * period_ns,
            None => (3 * period_ns).max(MIN_DEFAULT_COMMAND_TIMEOUT_NS),
        }
    }
}

fn default_substeps() -> u32 {
    10
}

/// `[safety]`: controller-side watchdog limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// Cycles without a new sensor sequence number before `sensor_stale` latches. The default
    /// (20 at 1 kHz = 20 ms) rides out this machine's 3-6 ms hypervisor stalls of the plant
    /// (MACHINE-NOTES.md).
    #[serde(default = "default_stale_cycles")]
    pub sensor_stale_cycles: u32,
    /// Invalid sensor frames in a row before `invalid_frame` latches.
    #[serde(default = "default_invalid_limit")]
    pub invalid_frame_limit: u32,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            sensor_stale_cycles: default_stale_cycles(),
            invalid_frame_limit: default_invalid_limit(),
        }
    }
}

fn default_stale_cycles() -> u32 {
    20
}
fn default_invalid_limit() -> u32 {
    3
}
