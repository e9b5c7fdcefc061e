//! Suresh's joint disturbance, 001 eq. (7), as the plant feels it: the one model in
//! `arm_model` (shared with the law that may cancel it). Amplitude and frequency are not
//! reported: the scenario sets them (ASSUMPTION). It acts in the plant only; t runs from the
//! first applied command.

pub use arm_model::Disturbance;
