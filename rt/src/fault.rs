//! The controller's latched faults and the guidance events of the handle, typed: a typo is a
//! compile error, not a silent change of behaviour. Reports keep their text through the
//! stable [`Fault::as_str`] / [`GuidanceEvent::as_str`] names (the JSON is unchanged). Here,
//! beside the event log, so that the controller and the tools read the same names.

/// A fault that latches the controller's safe stop (then the brake) until a restart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// No fresh sensor frame for too long, or the plant process died.
    SensorStale,
    /// Too many invalid sensor frames in a row.
    InvalidFrame,
    /// Sensor frames were lost on the way (a gap in the sequence numbers).
    SequenceGap,
    /// The plant reports its own latched brake.
    PlantBraked,
    /// The operator stopped the arm.
    OperatorStop,
    /// The loop missed too many deadlines.
    DeadlineFault,
    /// A scenario limit (angle, rate, torque, tracking error) was exceeded.
    LimitExceeded,
    /// The reference (or the law's path) left the workspace.
    ReferenceUnreachable,
    /// A Cartesian law reached a singular pose.
    SingularPose,
}

impl Fault {
    /// Every fault, in a fixed order.
    pub const ALL: [Fault; 9] = [
        Self::SensorStale,
        Self::InvalidFrame,
        Self::SequenceGap,
        Self::PlantBraked,
        Self::OperatorStop,
        Self::DeadlineFault,
        Self::LimitExceeded,
        Self::ReferenceUnreachable,
        Self::SingularPose,
    ];

    /// The stable name reports and event logs carry.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::SensorStale => "sensor_stale",
            Self::InvalidFrame => "invalid_frame",
            Self::SequenceGap => "sequence_gap",
            Self::PlantBraked => "plant_braked",
            Self::OperatorStop => "operator_stop",
            Self::DeadlineFault => "deadline_fault",
            Self::LimitExceeded => "limit_exceeded",
            Self::ReferenceUnreachable => "reference_unreachable",
            Self::SingularPose => "singular_pose",
        }
    }

    /// The fault named `name` (as [`Fault::as_str`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.as_str() == name)
    }

    /// True if the fault leaves the measured state untrustworthy (stale, invalid or missing
    /// frames, or a plant that braked by itself): the safe stop then brakes at once instead of
    /// holding on data it cannot trust.
    pub const fn sensors_untrustworthy(self) -> bool {
        matches!(
            self,
            Self::SensorStale | Self::InvalidFrame | Self::SequenceGap | Self::PlantBraked
        )
    }
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What the handle (dead-man switch, user force) or the guidance gate did: events, not faults
/// (the arm holds, nothing latches).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GuidanceEvent {
    /// The dead-man switch opened.
    DeadmanReleased,
    /// |F_u| fell below F_u,min.
    ForceBelowMin,
    /// |F_u| rose above the maximum allowable force (an alarm).
    ForceOverMax,
    /// The push stopped satisfying 000 eq. (1) for a joint's motion.
    DirectionBlocked,
}

impl GuidanceEvent {
    /// The stable name event logs carry.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::DeadmanReleased => "deadman_released",
            Self::ForceBelowMin => "force_below_min",
            Self::ForceOverMax => "force_over_max",
            Self::DirectionBlocked => "direction_blocked",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_name_reads_back_to_its_fault() {
        for f in Fault::ALL {
            assert_eq!(Fault::from_name(f.as_str()), Some(f));
        }
        assert_eq!(Fault::from_name("sensor-stale"), None);
    }

    #[test]
    fn only_the_sensor_faults_distrust_the_measurement() {
        let untrusted: Vec<&str> = Fault::ALL
            .into_iter()
            .filter(|f| f.sensors_untrustworthy())
            .map(Fault::as_str)
            .collect();
        assert_eq!(
            untrusted,
            [
                "sensor_stale",
                "invalid_frame",
                "sequence_gap",
                "plant_braked"
            ]
        );
    }
}
