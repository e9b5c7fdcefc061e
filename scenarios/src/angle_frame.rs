//! The angle frame a file's joint angles are written in (SEEDS-SPEC §0.1).

use serde::{Deserialize, Serialize};

/// Which angle frame joint angles in the file are written in (SEEDS-SPEC §0.1). Loading
/// converts frame B to frame A once, with `arm_model::frame_b_to_a`; a loaded scenario is
/// always in frame A.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleFrame {
    /// q1 from +x (armloop's one convention).
    #[default]
    A,
    /// q1 from the downward vertical (paper 001).
    B,
}
