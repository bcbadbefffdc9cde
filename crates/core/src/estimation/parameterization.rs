//! Which parameters are estimated, and how estimates map to and from model parameters.
//!
//! The unknowns are a chosen set of bodies' 10 inertial parameters (Pinocchio order); the rest
//! of the model is a priori knowledge (Section 4.4.4). Not every unknown column is
//! identifiable: the torque regressor `Y` restricted to the unknown columns has rank `r`, and
//! [`BaseParameters`] picks `r` independent columns with `Y_dep = Y_ind beta`. The estimate
//! `theta` (length `r`, plus optional friction coefficients) is in base coordinates:
//! `theta = pi_ind + beta pi_dep`, so `Y pi = Y_known pi_known + Y_ind theta` for every state.
//! The same `theta` serves the energy model: `E(q, qd) = V pi` and `Y` describe one Lagrangian,
//! so `V_dep - V_ind beta` is constant and drops out of every energy increment.
//!
//! "A priori knowledge" of the thesis is `Unknowns::LastBody` (the payload body: m, e, delta
//! of Eqs. 4.41-4.45 live in its mass, first and second moments); "no a priori knowledge" is
//! `Unknowns::AllBodies`.
//!
//! `Unknowns::Payload` and `Unknowns::PayloadPointMass` estimate what is attached to the tip
//! body beyond its own a priori inertia ([`super::payload_unknowns`]): the tip body's columns
//! with its own parameters as a known offset, so `theta` is the payload itself.

use super::payload_unknowns::PayloadUnknowns;
use crate::dynamics::base_parameters::{BaseParameters, DEFAULT_TOLERANCE};
use crate::model::{Model, PARAMETER_NAMES, PARAMS_PER_BODY};
use crate::signals::ControlError;

/// What is estimated.
#[derive(Clone, Debug, PartialEq)]
pub enum Unknowns {
    /// The last body (the one carrying the payload).
    LastBody,
    /// Every body.
    AllBodies,
    /// Bodies by name (URDF link names: all ten parameters) and single parameters as
    /// `body.param` (`link3.m`, `link3.mc_x`, ...; the rest of that body stays a priori).
    Bodies(Vec<String>),
    /// A rigid payload on the tip body (the body of the model's tip frame): its 10
    /// parameters in the tip body's frame, as the difference from the body's own a priori
    /// inertia (`estimate = "payload"`).
    Payload,
    /// A point-mass payload on the tip body: its mass and first moment (4 parameters); its
    /// inertia about the body origin follows from them (`estimate = "payload-point-mass"`).
    PayloadPointMass,
}

/// Friction coefficients appended to the estimate, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionColumns {
    /// Viscous `b_i qd_i`.
    pub viscous: bool,
    /// Coulomb `c_i sign(qd_i)`; also absorbs the mean of a disturbance opposing the motion.
    pub coulomb: bool,
}

/// Friction coefficients appended to the estimate: the configuration's choice
/// (`friction = "viscous+coulomb"`), as [`FrictionColumns`] by `From`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FrictionChoice {
    /// From the controller's model: Coulomb columns, and viscous ones when any joint of the
    /// model has viscous friction (URDF `damping`); resolved by [`FrictionChoice::resolve`]
    /// when a controller is built.
    Auto,
    /// No friction columns (the thesis).
    None,
    Viscous,
    Coulomb,
    #[cfg_attr(feature = "serde", serde(rename = "viscous+coulomb"))]
    ViscousCoulomb,
}

impl From<FrictionChoice> for FrictionColumns {
    fn from(f: FrictionChoice) -> Self {
        let cols = |viscous, coulomb| FrictionColumns { viscous, coulomb };
        match f {
            // Unresolved (no model at hand): the Coulomb columns.
            FrictionChoice::Auto => cols(false, true),
            FrictionChoice::None => cols(false, false),
            FrictionChoice::Viscous => cols(true, false),
            FrictionChoice::Coulomb => cols(false, true),
            FrictionChoice::ViscousCoulomb => cols(true, true),
        }
    }
}

impl FrictionChoice {
    /// [`FrictionChoice::Auto`] for `model` (any other choice as it is).
    pub fn resolve(self, model: &Model) -> FrictionChoice {
        match self {
            FrictionChoice::Auto if model.joints().iter().any(|j| j.friction.viscous > 0.0) => {
                FrictionChoice::ViscousCoulomb
            }
            FrictionChoice::Auto => FrictionChoice::Coulomb,
            other => other,
        }
    }
}

/// Unit of an estimated parameter by its name ([`Parameterization::names`]): `body.m` kg,
/// `body.mc_*` kg m, `joint.viscous` N m s/rad, `joint.coulomb` N m, the second moments
/// kg m^2.
pub fn parameter_unit(name: &str) -> &'static str {
    match name.rsplit('.').next().unwrap_or("") {
        "m" => "kg",
        "mc_x" | "mc_y" | "mc_z" => "kg m",
        "viscous" => "N m s/rad",
        "coulomb" => "N m",
        _ => "kg m^2",
    }
}

/// Samples and seed for the numerical base-parameter analysis (deterministic).
const BASE_SAMPLES: usize = 200;
const BASE_SEED: u64 = 0x5ac_0001;

/// Unknown columns, their base combinations and the a priori rest of the model.
#[derive(Clone, Debug)]
pub struct Parameterization {
    n: usize,
    columns: Vec<usize>,
    base: BaseParameters,
    /// Full parameter vector of the a priori model with the unknown columns zeroed.
    pi_known: Vec<f64>,
    /// Bodies that hold unknown columns.
    bodies: Vec<usize>,
    friction: FrictionColumns,
    names: Vec<String>,
    /// `mask[i]`: body `i` is estimated.
    mask: Vec<bool>,
    /// The non-zero known entries that belong to estimated bodies (when only some of a
    /// body's parameters are estimated).
    known_in_estimated: Vec<(usize, f64)>,
    /// The payload estimated on the tip body, if the unknowns are a payload.
    payload: Option<PayloadUnknowns>,
}

impl Parameterization {
    /// Analyses `model` (the a priori model: its unknown bodies' current values serve as the
    /// initial estimate) for the chosen unknowns.
    pub fn new(
        model: &Model,
        unknowns: &Unknowns,
        friction: FrictionColumns,
    ) -> Result<Self, ControlError> {
        let n = model.dof();
        let body_list = || {
            model
                .joints()
                .iter()
                .map(|j| j.body.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let all_of = |b: usize| (0..PARAMS_PER_BODY).map(move |k| PARAMS_PER_BODY * b + k);
        let payload = PayloadUnknowns::of(model, unknowns)?;
        let mut columns: Vec<usize> =
            match unknowns {
                Unknowns::Payload | Unknowns::PayloadPointMass => payload
                    .as_ref()
                    .map_or_else(Vec::new, |p| p.columns().collect()),
                Unknowns::LastBody => all_of(n - 1).collect(),
                Unknowns::AllBodies => (0..n).flat_map(all_of).collect(),
                Unknowns::Bodies(names) => {
                    if names.is_empty() {
                        return Err(ControlError::Config {
                            field: "estimate".into(),
                            value: "[]".into(),
                            expected: "at least one body or parameter name".into(),
                        });
                    }
                    let mut cols = Vec::new();
                    for name in names {
                        // "body" (its ten parameters) or "body.param" (one of them).
                        let (body, param) = match name.split_once('.') {
                            Some((b, p)) => (b, Some(p)),
                            None => (name.as_str(), None),
                        };
                        let i = model.body_index(body).map_err(|_| ControlError::Config {
                            field: "estimate".into(),
                            value: format!("'{name}'"),
                            expected: format!(
                                "a body of model '{}' ({}), or body.param",
                                model.name(),
                                body_list()
                            ),
                        })?;
                        match param {
                            None => cols.extend(all_of(i)),
                            Some(p) => {
                                let k = PARAMETER_NAMES.iter().position(|x| *x == p).ok_or_else(
                                    || ControlError::Config {
                                        field: "estimate".into(),
                                        value: format!("'{name}'"),
                                        expected: format!(
                                            "body.param with param one of {}",
                                            PARAMETER_NAMES.join(", ")
                                        ),
                                    },
                                )?;
                                cols.push(PARAMS_PER_BODY * i + k);
                            }
                        }
                    }
                    cols
                }
            };
        columns.sort_unstable();
        columns.dedup();
        let mut bodies: Vec<usize> = columns.iter().map(|c| c / PARAMS_PER_BODY).collect();
        bodies.dedup();
        let base = BaseParameters::compute(
            model,
            Some(&columns),
            BASE_SAMPLES,
            BASE_SEED,
            DEFAULT_TOLERANCE,
        )?;
        let mut pi_known = model.parameters();
        match &payload {
            // The tip body's own inertia is the known offset of the payload's columns.
            Some(p) => pi_known[PARAMS_PER_BODY * p.body..PARAMS_PER_BODY * (p.body + 1)]
                .copy_from_slice(&p.prior),
            None => columns.iter().for_each(|&c| pi_known[c] = 0.0),
        }
        let body_name = |c: usize| match payload {
            Some(_) => "payload".to_string(),
            None => model.joints()[c / PARAMS_PER_BODY].body.clone(),
        };
        let mut names: Vec<String> = base
            .independent
            .iter()
            .map(|&c| format!("{}.{}", body_name(c), PARAMETER_NAMES[c % PARAMS_PER_BODY]))
            .collect();
        if friction.viscous {
            names.extend(model.joints().iter().map(|j| format!("{}.viscous", j.name)));
        }
        if friction.coulomb {
            names.extend(model.joints().iter().map(|j| format!("{}.coulomb", j.name)));
        }
        let mut mask = vec![false; n];
        for &b in &bodies {
            mask[b] = true;
        }
        let known_in_estimated = pi_known
            .iter()
            .enumerate()
            .filter(|&(c, p)| *p != 0.0 && mask[c / PARAMS_PER_BODY])
            .map(|(c, p)| (c, *p))
            .collect();
        Ok(Self {
            n,
            mask,
            known_in_estimated,
            columns,
            base,
            pi_known,
            bodies,
            friction,
            names,
            payload,
        })
    }

    /// The payload estimated on the tip body (`Unknowns::Payload`, `PayloadPointMass`).
    pub fn payload(&self) -> Option<&PayloadUnknowns> {
        self.payload.as_ref()
    }

    pub fn dof(&self) -> usize {
        self.n
    }
    /// Number of rigid-body base parameters `r`.
    pub fn rigid_count(&self) -> usize {
        self.base.count()
    }
    /// Length of `theta`: `r` plus the friction columns.
    pub fn count(&self) -> usize {
        self.rigid_count()
            + self.n * (self.friction.viscous as usize + self.friction.coulomb as usize)
    }
    /// `theta`'s entries: `body.param` for base parameters (named after their independent
    /// column; see [`Parameterization::combination`]), `joint.viscous`, `joint.coulomb`.
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// The `hat_<name>` columns of an estimate (a controller's view), with the units of
    /// [`parameter_unit`].
    pub(crate) fn estimate_columns(&self) -> Vec<(String, String)> {
        self.names
            .iter()
            .map(|n| (format!("hat_{n}"), parameter_unit(n).into()))
            .collect()
    }
    pub fn friction(&self) -> FrictionColumns {
        self.friction
    }
    /// Full-vector indices of the independent (estimated) columns, in `theta` order.
    pub fn independent(&self) -> &[usize] {
        &self.base.independent
    }
    /// The unknown columns (full-vector indices) considered.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }
    /// `body_mask()[i]`: body `i` is estimated.
    pub fn body_mask(&self) -> &[bool] {
        &self.mask
    }
    /// Estimated bodies.
    pub fn bodies(&self) -> &[usize] {
        &self.bodies
    }
    /// Known (a priori, non-zero) entries of the estimated bodies: `(column, value)`. Empty
    /// when whole bodies are estimated.
    pub fn known_in_estimated_bodies(&self) -> &[(usize, f64)] {
        &self.known_in_estimated
    }
    /// The a priori full parameter vector with the unknown columns zeroed (for a payload:
    /// the tip body's columns hold its own parameters, the payload's offset).
    pub fn known(&self) -> &[f64] {
        &self.pi_known
    }
    pub fn base(&self) -> &BaseParameters {
        &self.base
    }

    /// A readable form of base parameter `i`: `c0 + sum beta c_d`.
    pub fn combination(&self, model: &Model, i: usize) -> String {
        let col = |c: usize| {
            format!(
                "{}.{}",
                match self.payload {
                    Some(_) => "payload",
                    None => model.joints()[c / PARAMS_PER_BODY].body.as_str(),
                },
                PARAMETER_NAMES[c % PARAMS_PER_BODY]
            )
        };
        let mut s = col(self.base.independent[i]);
        for (j, &d) in self.base.dependent.iter().enumerate() {
            let b = self.base.beta[(i, j)];
            if b.abs() > 1e-12 {
                s.push_str(&format!(
                    " {} {:.6} {}",
                    if b < 0.0 { "-" } else { "+" },
                    b.abs(),
                    col(d)
                ));
            }
        }
        s
    }

    /// The true `theta` of `model` (its effective parameters and joint friction; for a
    /// payload, the tip body's effective parameters less its a priori own). No allocation.
    pub fn theta_of(&self, model: &Model, out: &mut [f64]) {
        let param = |c: usize| {
            let p = model.inertia(c / PARAMS_PER_BODY).parameters()[c % PARAMS_PER_BODY];
            match self.payload {
                Some(_) => p - self.pi_known[c],
                None => p,
            }
        };
        for (i, &c) in self.base.independent.iter().enumerate() {
            let mut s = param(c);
            for (j, &d) in self.base.dependent.iter().enumerate() {
                s += self.base.beta[(i, j)] * param(d);
            }
            out[i] = s;
        }
        let mut k = self.rigid_count();
        if self.friction.viscous {
            for j in model.joints() {
                out[k] = j.friction.viscous;
                k += 1;
            }
        }
        if self.friction.coulomb {
            for j in model.joints() {
                out[k] = j.friction.coulomb;
                k += 1;
            }
        }
    }

    /// Writes the model parameters that `theta` stands for into `model`'s estimated bodies:
    /// a priori values on known columns, `theta` on independent columns, zero on dependent
    /// ones (one representative of the equivalence class); for a payload, the tip body's own
    /// a priori parameters plus that representative of the payload (a point mass with its
    /// inertia). No check, no allocation.
    pub fn apply(&self, theta: &[f64], model: &mut Model) {
        if let Some(pl) = &self.payload {
            let p = pl.body_parameters(self, theta);
            model.set_body_parameters_deferred(pl.body, &p);
            model.refresh_kernel_constants();
            return;
        }
        for &b in &self.bodies {
            let mut p = [0.0; PARAMS_PER_BODY];
            p.copy_from_slice(&self.pi_known[PARAMS_PER_BODY * b..PARAMS_PER_BODY * (b + 1)]);
            for (i, &c) in self.base.independent.iter().enumerate() {
                if c / PARAMS_PER_BODY == b {
                    p[c % PARAMS_PER_BODY] = theta[i];
                }
            }
            model.set_body_parameters_deferred(b, &p);
        }
        // Once for all the estimated bodies (seven on the Panda), not once per body.
        model.refresh_kernel_constants();
    }

    /// Completes a split begun by a regressor "of bodies" (which wrote the estimated bodies'
    /// columns of `y` and the other bodies' share into `known`): adds the known entries of
    /// the estimated bodies, `known += Y[:, c] pi_c`, and copies the independent columns into
    /// `y_ind`, so that `Y pi = known + y_ind theta`.
    pub fn finish_split(
        &self,
        y: &nalgebra::DMatrix<f64>,
        known: &mut [f64],
        y_ind: &mut nalgebra::DMatrix<f64>,
    ) {
        for &(c, p) in &self.known_in_estimated {
            for (r, k) in known.iter_mut().enumerate() {
                *k += y[(r, c)] * p;
            }
        }
        self.independent_columns(y, y_ind);
    }

    /// `y_ind` = the independent columns of a full regressor (no known part).
    pub fn independent_columns(
        &self,
        y: &nalgebra::DMatrix<f64>,
        y_ind: &mut nalgebra::DMatrix<f64>,
    ) {
        let rows = y.nrows();
        for (k, &c) in self.base.independent.iter().enumerate() {
            y_ind.column_mut(k).copy_from(&y.column(c));
            debug_assert_eq!(y_ind.nrows(), rows);
        }
    }
}

/// The [`Controller`](crate::control::Controller) methods of an adaptive law that only expose
/// its estimate (`self.par`, `self.theta`): the `hat_*` view columns
/// ([`Parameterization::estimate_columns`]), the parameterization and the estimate.
macro_rules! estimate_accessors {
    () => {
        fn view_columns(&self) -> Vec<(String, String)> {
            self.par.estimate_columns()
        }
        fn view(&self, out: &mut [f64]) {
            out[..self.theta.len()].copy_from_slice(&self.theta);
        }
        fn parameterization(&self) -> Option<&$crate::estimation::Parameterization> {
            Some(&self.par)
        }
        fn estimate(&self) -> Option<&[f64]> {
            Some(&self.theta)
        }
    };
}
pub(crate) use estimate_accessors;
