//! Dynamics kernels generated per kinematic structure (`scripts/codegen_dynamics.py`), in the
//! manner of RobCoGen or Pinocchio's code generation: the articulated-body algorithm and the
//! recursive Newton-Euler algorithm traced symbolically for one structure, their structural
//! zeros and ones folded away and their common subexpressions computed once, as straight-line
//! Rust.
//!
//! A kernel fixes the structure only (joint count, parents, signed coordinate axes, the
//! placements' rotation entries that are 0 or +-1, the zero translation and gravity
//! components); every other number, the inertias and the armature included, is read from the
//! model at each call, so a kernel stays valid while payload events and parameter drift change
//! a model's inertias. A model finds its kernel when it is built ([`Model::generated_kernel`]),
//! to within [`FOLD_TOLERANCE`] on the folded entries, and [`aba`](super::aba::aba) and
//! [`rnea`](super::rnea::rnea) then run it; [`Model::set_generated_kernels`] turns that off.
//! The results equal the generic algorithms' to rounding (`tests/generated.rs`, on random
//! states, inertias, armatures and gravity).

mod thesis_arm;

use crate::model::Model;

/// A placement rotation entry within this of 0 or +-1 (a translation or gravity component
/// within this of 0) is taken as exactly that by a kernel.
pub const FOLD_TOLERANCE: f64 = 1e-14;

#[inline]
fn near(x: f64, v: f64) -> bool {
    (x - v).abs() <= FOLD_TOLERANCE
}

type Forward = fn(&Model, &[f64], &[f64], &[f64], &mut [f64]) -> Result<(), (usize, f64)>;
type Inverse = fn(&Model, &[f64], &[f64], &[f64], &mut [f64]);

/// The kernels of one structure.
struct Kernels {
    name: &'static str,
    matches: fn(&Model) -> bool,
    forward: Forward,
    inverse: Inverse,
}

const KERNELS: &[Kernels] = &[Kernels {
    name: "thesis_arm",
    matches: thesis_arm::matches,
    forward: thesis_arm::forward_dynamics,
    inverse: thesis_arm::inverse_dynamics,
}];

/// The index of the kernels generated for `model`'s structure, if any.
pub(crate) fn find(model: &Model) -> Option<usize> {
    KERNELS.iter().position(|k| (k.matches)(model))
}

/// The names of the generated kernels (their modules in `dynamics::generated`).
pub fn names() -> impl Iterator<Item = &'static str> {
    KERNELS.iter().map(|k| k.name)
}

pub(crate) fn name(k: usize) -> &'static str {
    KERNELS[k].name
}

/// Forward dynamics by kernel `k`; the caller has checked that `model` found `k` and the
/// slice lengths. `Err((joint, D))`: a non-positive articulated inertia.
#[inline]
pub(crate) fn forward_dynamics(
    k: usize,
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), (usize, f64)> {
    (KERNELS[k].forward)(model, q, qd, tau, qdd)
}

/// Inverse dynamics by kernel `k` (same preconditions).
#[inline]
pub(crate) fn inverse_dynamics(
    k: usize,
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    (KERNELS[k].inverse)(model, q, qd, qdd, tau)
}
