//! Vehicle models. Each model is a typed [`cosim::typed::Model`]; the physics it shares
//! with the analysis tools (understeer gradient, design inverses, steady state) lives in
//! [`bicycle`].

pub mod bicycle;
pub mod commonroad;
pub mod drivetrain;
pub mod integrate;
pub mod linear_bicycle;
pub mod longitudinal;
pub mod lookup;
pub mod multibody;
pub mod nonlinear_bicycle;
pub mod planar;
pub mod powertrain;
pub mod tire;

use cosim::Kind;

/// Every plant kind this crate provides.
pub fn kinds() -> Vec<Kind> {
    vec![
        linear_bicycle::KIND,
        nonlinear_bicycle::KIND,
        longitudinal::KIND,
        multibody::KIND,
        commonroad::single_track_drift::KIND,
        drivetrain::KIND,
    ]
}
