//! Drivers, sources and controllers: the discrete components of the bench. Each is a
//! [`cosim::Component`] sampled and held at the communication step.

pub mod profile;
pub mod steering;

use cosim::Kind;

/// Every controller and source kind this crate provides.
pub fn kinds() -> Vec<Kind> {
    vec![steering::KIND]
}
