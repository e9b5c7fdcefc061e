//! `plant-report.json`: the driver side of a run plus the plant's own truth.

use crate::plant::EmulatedPlant;
use hw_driver::DriverReport;
use serde::{Deserialize, Serialize};

/// The plant's true state (not what the sensors said).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantTruth {
    pub model: String,
    pub periods_integrated: u64,
    pub final_q: [f64; 2],
    pub final_dq: [f64; 2],
    /// Largest joint displacement while the brake held (rad); 0 for a brake that holds.
    pub moved_while_braked_rad: f64,
    /// 000's worm-driven rig: the truth counters of motion against / without the user.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<crate::dual_worm::MotionTruth>,
}

impl PlantTruth {
    /// What `plant` knows of itself now (read after the driver loop, never within it).
    pub fn of(plant: &dyn EmulatedPlant) -> Self {
        let state = plant.true_state();
        Self {
            model: format!("{:?}", plant.model()),
            periods_integrated: plant.periods_integrated(),
            final_q: [state.q[0], state.q[1]],
            final_dq: [state.dq[0], state.dq[1]],
            moved_while_braked_rad: plant.moved_while_braked_rad(),
            motion: plant.motion_truth(),
        }
    }
}

/// The whole plant report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantReport {
    pub source: String,
    /// This process's id.
    pub pid: u32,
    pub scenario: String,
    pub arm_name: String,
    pub period_us: u64,
    pub driver: DriverReport,
    /// The plant's truth, read after the loop ended: absent from the periodic reports of
    /// service mode (the plant lives on the loop thread until then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<PlantTruth>,
    /// Version, commit, scenario hash, start (README, "The run folder").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<armloop_rt::Provenance>,
}
