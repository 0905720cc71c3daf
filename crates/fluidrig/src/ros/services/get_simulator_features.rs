//! `get_simulator_features`: what this simulator does of `simulation_interfaces`.

use crate::msgs::*;

pub fn answer() -> GetSimulatorFeaturesResponse {
    GetSimulatorFeaturesResponse {
        features: SimulatorFeatures {
            features: vec![
                feature::SPAWNING,
                feature::DELETING,
                feature::ENTITY_CATEGORIES,
                feature::SPAWNING_RESOURCE_STRING,
                feature::ENTITY_STATE_GETTING,
                feature::ENTITY_STATE_SETTING,
                feature::SIMULATION_RESET,
                feature::SIMULATION_RESET_TIME,
                feature::SIMULATION_RESET_STATE,
                feature::SIMULATION_RESET_SPAWNED,
                feature::SIMULATION_STATE_GETTING,
                feature::SIMULATION_STATE_SETTING,
                feature::SIMULATION_STATE_PAUSE,
                feature::STEP_SIMULATION_SINGLE,
                feature::STEP_SIMULATION_MULTIPLE,
            ],
            spawn_formats: vec!["urdf".into()],
            custom_info: "fluidrig: SPH water (WCSPH, Akinci boundaries) coupled with rapier rigid bodies; \
                          entities are URDF bodies; poses in the world frame"
                .into(),
        },
    }
}
