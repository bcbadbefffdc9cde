//! Payloads: rigid bodies attached to (and detached from) a body at run time.

use nalgebra::{Matrix3, Vector3};

use super::Inertia;
use crate::spatial::Se3;

/// A payload rigidly attached to a body; its inertia is expressed in that body's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    pub name: String,
    pub body: usize,
    pub inertia: Inertia,
}

impl Payload {
    /// A point mass at `position` (body frame).
    pub fn point_mass(name: &str, body: usize, mass: f64, position: Vector3<f64>) -> Self {
        Self {
            name: name.into(),
            body,
            inertia: Inertia::point_mass(mass, position),
        }
    }
    /// A rigid body of mass `mass`, centre of mass `com` and inertia about it `i_c`, both
    /// given in a payload frame whose pose in the body frame is `pose`.
    pub fn rigid(
        name: &str,
        body: usize,
        mass: f64,
        com: Vector3<f64>,
        i_c: Matrix3<f64>,
        pose: Se3,
    ) -> Self {
        Self {
            name: name.into(),
            body,
            inertia: Inertia::from_mass_com_inertia(mass, com, i_c).transformed(&pose),
        }
    }
    /// The thesis's payload description (Eqs. 4.41-4.49): a point mass `m` at distance `e`
    /// from the body origin along its x axis, turned by the misalignment angle `delta` about z.
    pub fn thesis(name: &str, body: usize, m: f64, e: f64, delta: f64) -> Self {
        Self::point_mass(
            name,
            body,
            m,
            Vector3::new(e * delta.cos(), e * delta.sin(), 0.0),
        )
    }
}
