//! Drivers, sources and controllers: the discrete components of the bench. Each is a
//! typed [`cosim::typed::Model`] sampled and held at the communication step.

pub mod brake_allocation;
pub mod cruise_control;
pub mod cruise_sources;
pub mod lane_keeping;
pub mod profile;
pub mod road_friction;
pub mod sine_with_dwell;
pub mod sliding_mode;
pub mod steering;
pub mod tracking_error;

use cosim::Kind;

/// Every controller and source kind this crate provides.
pub fn kinds() -> Vec<Kind> {
    vec![
        steering::KIND,
        sine_with_dwell::KIND,
        road_friction::KIND,
        tracking_error::KIND,
        lane_keeping::KIND,
        sliding_mode::KIND,
        brake_allocation::KIND,
        cruise_sources::SET_SPEED,
        cruise_sources::PRECEDING_VEHICLE,
        cruise_control::KIND,
    ]
}
