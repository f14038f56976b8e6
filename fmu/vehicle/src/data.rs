//! The vehicle data file: one car's maps and scalars. The built-in reference vehicle is
//! `data/reference_vehicle.toml`; a user's file (TOML or JSON, same schema) replaces it whole.
//! Units are in the field names where they are not SI.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleData {
    /// Free text: which car this is and where its figures come from.
    pub name: String,
    pub body: BodyData,
    pub wheel: WheelData,
    pub engine: EngineData,
    pub torque_converter: TorqueConverterData,
    pub transmission: TransmissionData,
    pub differential: DifferentialData,
    pub shift_schedule: ShiftScheduleData,
}

/// Longitudinal dynamics of the car body and its environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyData {
    pub mass_kg: f64,
    pub drag_coefficient: f64,
    pub frontal_area_m2: f64,
    pub rolling_resistance_coefficient: f64,
    pub air_density_kg_per_m3: f64,
    pub gravity_m_per_s2: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelData {
    pub radius_m: f64,
    /// Tyre-road friction coefficient: the wheel force is limited to `mu * m * g * cos(a)`.
    pub tire_road_friction: f64,
    /// Largest service-brake torque the brakes can apply, all wheels together.
    pub max_brake_torque_nm: f64,
}

/// Engine maps on a speed x torque grid. Speeds in rpm, torques in N.m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineData {
    pub map_speed_rpm: Vec<f64>,
    pub map_torque_nm: Vec<f64>,
    /// `fuel_rate_g_per_s[i][j]` at `map_speed_rpm[i]`, `map_torque_nm[j]`.
    pub fuel_rate_g_per_s: Vec<Vec<f64>>,
    /// Full-load (wide-open throttle) torque at each `map_speed_rpm`.
    pub max_torque_nm: Vec<f64>,
    /// Closed-throttle (motoring) torque at each `map_speed_rpm`; negative.
    pub closed_throttle_torque_nm: Vec<f64>,
    pub inertia_kg_m2: f64,
    pub idle_speed_rpm: f64,
    /// Highest allowed engine speed (rev limiter).
    pub max_speed_rpm: f64,
    /// Fuel rate at idle, zero torque. The map starts above zero torque; this anchors the
    /// extension of the map down to zero torque at idle speed.
    pub idle_fuel_rate_g_per_s: f64,
    /// Fuel is cut when the engine is driven (torque command below zero) above this speed.
    pub fuel_cutoff_above_rpm: f64,
    pub fuel_lower_heating_value_j_per_g: f64,
    pub fuel_density_kg_per_l: f64,
}

/// Torque converter characteristics against speed ratio (turbine / pump speed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueConverterData {
    pub speed_ratio: Vec<f64>,
    pub torque_ratio: Vec<f64>,
    /// Pump torque [N.m] = K * (pump speed [rpm])^2.
    pub capacity_factor_nm_per_rpm2: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransmissionData {
    /// Input / output speed ratio of gears 1..n.
    pub gear_ratios: Vec<f64>,
    pub efficiency: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DifferentialData {
    pub ratio: f64,
    pub efficiency: f64,
}

/// Shift thresholds: vehicle speed (mph, as in the source) against accelerator pedal (%).
/// `up_mph[g-1]` is the curve for leaving gear g upwards (gears 1..n-1); `down_mph[g-2]` the
/// curve for leaving gear g downwards (gears 2..n).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftScheduleData {
    pub up_pedal_pct: Vec<f64>,
    pub up_mph: Vec<Vec<f64>>,
    pub down_pedal_pct: Vec<f64>,
    pub down_mph: Vec<Vec<f64>>,
}
