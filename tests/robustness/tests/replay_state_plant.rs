//! Replays the committed seeds and findings of the fuzz target
//! `fmu_state_plant` (serialized states of fmu_plant::PiezoBeam).

mod support;

crate::state_target_tests!(fmu_plant::PiezoBeam, "fmu_state_plant");
