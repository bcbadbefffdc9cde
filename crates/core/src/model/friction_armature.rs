//! The per-joint drive terms kept apart from the rigid-body parameters: friction and
//! armature (each owner's; changing one copies the shared joint table, see
//! [`Model::shares_structure_with`]).

use std::sync::Arc;

use super::{check_armature, frictionless, Friction, Model, ModelError};

/// `sign(x)` with `sign(0) = 0` (Coulomb friction).
#[inline]
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Model {
    /// Friction torque `viscous qd + coulomb sign(qd)` per joint (`sign(0) = 0`).
    pub fn friction_torque(&self, qd: &[f64], out: &mut [f64]) {
        for ((o, j), &v) in out.iter_mut().zip(self.joints.iter()).zip(qd) {
            *o = j.friction.viscous * v + j.friction.coulomb * sign(v);
        }
    }
    /// A controller's compensation of this model's joint friction, added to `tau`: the
    /// viscous part `viscous v` on the velocity `viscous_on` and the Coulomb part
    /// `coulomb sign(w)` on `coulomb_on` (`None`: that part is left out, e.g. where it is
    /// estimated instead). Nothing for a frictionless model. No allocation.
    pub fn add_friction_compensation(
        &self,
        viscous_on: Option<&[f64]>,
        coulomb_on: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        if self.frictionless() {
            return;
        }
        for (i, (t, j)) in tau.iter_mut().zip(self.joints.iter()).enumerate() {
            let b = viscous_on.map_or(0.0, |v| j.friction.viscous * v[i]);
            let c = coulomb_on.map_or(0.0, |w| j.friction.coulomb * sign(w[i]));
            *t += b + c;
        }
    }
    /// Armature per joint, kg m^2 (see [`Joint::armature`](super::Joint::armature)).
    pub fn armature(&self) -> &[f64] {
        &self.armature
    }
    /// `out[i] += armature_i x[i]`: the armature's share of a torque (`x = qdd`), of a
    /// momentum (`x = qd`) or of a Slotine-Li torque (`x = qdd_r`).
    #[inline]
    pub fn add_armature_times(&self, x: &[f64], out: &mut [f64]) {
        for ((o, &a), &v) in out.iter_mut().zip(&self.armature).zip(x) {
            *o += a * v;
        }
    }
    /// The rotors' kinetic energy `1/2 sum armature_i qd_i^2`.
    pub fn armature_energy(&self, qd: &[f64]) -> f64 {
        self.armature
            .iter()
            .zip(qd)
            .map(|(&a, &v)| 0.5 * a * v * v)
            .sum()
    }
    /// Sets joint `joint`'s armature (a finite number >= 0, kg m^2).
    pub fn set_armature(&mut self, joint: usize, armature: f64) -> Result<(), ModelError> {
        self.check_body(joint)?;
        check_armature(&self.joints[joint].name, armature)?;
        Arc::make_mut(&mut self.joints)[joint].armature = armature;
        self.armature[joint] = armature;
        self.refresh_kernel_constants();
        Ok(())
    }
    pub fn set_friction(&mut self, joint: usize, f: Friction) -> Result<(), ModelError> {
        self.check_body(joint)?;
        for (what, v) in [("viscous", f.viscous), ("coulomb", f.coulomb)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::InvalidValue {
                    field: format!("joint '{}' friction.{what}", self.joints[joint].name),
                    value: v.to_string(),
                    expected: "a finite number >= 0".into(),
                });
            }
        }
        Arc::make_mut(&mut self.joints)[joint].friction = f;
        self.frictionless = frictionless(&self.joints);
        Ok(())
    }
    /// No joint has friction (every coefficient zero): [`Model::friction_torque`] is zero.
    #[inline]
    pub fn frictionless(&self) -> bool {
        self.frictionless
    }
}
