//! The plant-model seam: [`EmulatedPlant`], what every emulated plant offers beside the
//! [`Hardware`] calls the driver core makes — its model and its truth (the true state and the
//! truth counters that `plant-report.json` and the offline checks read, never a sensor).

use crate::dual_worm::MotionTruth;
use arm_model::ArmState;
use hw_driver::Hardware;
use scenarios::PlantModel;

/// An emulated plant: a [`Hardware`] backend whose physics can also be asked for the truth.
/// The registry (`crate::registry`) builds one per `[plant] model`; none of these calls is made
/// on the real-time path.
pub trait EmulatedPlant: Hardware {
    /// The model this plant emulates (the scenario's `[plant] model`).
    fn model(&self) -> PlantModel;

    /// Whole control periods of physics integrated so far.
    fn periods_integrated(&self) -> u64;

    /// The links' true joint state now (rad, rad/s), not what the encoders say.
    fn true_state(&self) -> ArmState;

    /// Largest joint displacement while braked (rad), from the integrated state: the rigid
    /// arms' holding brakes (from where each joint came to rest), the worm-driven rigs' drive
    /// travel with the motors cut (the worms self-lock); 0 for a brake that holds.
    fn moved_while_braked_rad(&self) -> f64 {
        0.0
    }

    /// The worm-driven rigs of 000: the truth counters of motion against / without the user;
    /// `None` for a plant that has no operator at its handle.
    fn motion_truth(&self) -> Option<MotionTruth> {
        None
    }
}
