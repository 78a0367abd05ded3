//! CommonRoad's vehicle models (Althoff, M. and Würsching, G., "CommonRoad: Vehicle
//! Models", 2020; the Python package `commonroad-vehicle-models` 3.0.2) and their
//! parameter sets.

pub mod parameters;
pub mod single_track_drift;
pub mod tire;
