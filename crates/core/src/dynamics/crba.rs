//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.
//!
//! Featherstone 2008, Table 6.2, in the bodies' own frames (Pinocchio's local CRBA): the
//! composite inertia of each subtree is carried to the parent's frame, `Ic_p += pXi* Ic_i
//! iXp`; the force `F = Ic_i S_i` is carried up the chain, `M_ji = S_j^T F` in frame `j`
//! (`lanes::crba`). Both triangles are written; entries of bodies on
//! different branches are 0. The joints' armatures add to the diagonal, `M_ii +=
//! armature_i`.

use nalgebra::DMatrix;

use super::lanes::algebra::Frc;
use super::lanes::crba::{crba as crba_lanes, crba_columns, CrbaLanes};
use super::lanes::rnea::Xfs;
use super::lanes::F4;
use super::{check_len, check_mat, check_ws, DynError};
use crate::model::{Model, BASE};

/// Workspace of the composite-inertia family.
#[derive(Clone, Debug)]
pub struct CrbaWs {
    pub(crate) lanes: CrbaLanes<f64>,
    /// The columns `Ic_k S_k`, four per SIMD register.
    pub(crate) cols: Vec<Frc<F4>>,
}

impl CrbaWs {
    pub fn new(model: &Model) -> Self {
        Self {
            lanes: CrbaLanes::new(model.dof()),
            cols: vec![Frc::zero(); model.dof().div_ceil(4)],
        }
    }
}

/// Mass matrix `M(q)` into `m` (`n x n`, symmetric, both triangles written).
pub fn crba(
    model: &Model,
    ws: &mut CrbaWs,
    q: &[f64],
    m: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    check_len("q", q, model.dof())?;
    crba_poses(model, ws, Xfs::At(q), m)
}

/// Whether every body's parent is the body before it (no entry of `M` is structurally zero).
pub(crate) fn is_chain(model: &Model) -> bool {
    model
        .parents
        .iter()
        .enumerate()
        .all(|(i, &p)| if i == 0 { p == BASE } else { p == i - 1 })
}

pub(crate) fn crba_poses(
    model: &Model,
    ws: &mut CrbaWs,
    poses: Xfs<f64>,
    m: &mut DMatrix<f64>,
) -> Result<(), DynError> {
    let n = model.dof();
    check_ws(ws.lanes.len(), model)?;
    check_mat("mass matrix", m, n, n)?;
    if !is_chain(model) {
        // The slice's fill: nalgebra's `fill` walks the entries one by one (a tenth of the
        // Panda's mass matrix time).
        m.as_mut_slice().fill(0.0);
    }
    let data = m.as_mut_slice();
    match &model.subtree_end {
        Some(ends) => {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { columns_avx2(model, ws, ends, poses, data) };
                return Ok(());
            }
            columns(model, ws, ends, poses, data);
        }
        // Column-major storage: entry (r, c) at r + c n.
        None => crba_lanes(model, &mut ws.lanes, poses, |r, c, v| {
            data[r + c * n] = v;
            data[c + r * n] = v;
        }),
    }
    Ok(())
}

#[inline(always)]
fn columns(model: &Model, ws: &mut CrbaWs, ends: &[usize], poses: Xfs<f64>, data: &mut [f64]) {
    let n = model.dof();
    crba_columns(
        model,
        &mut ws.lanes,
        &mut ws.cols,
        ends,
        poses,
        |r, c, v| {
            data[r + c * n] = v;
            data[c + r * n] = v;
        },
    );
}

/// [`columns`] with the four lanes in one AVX2 register (the same operations: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn columns_avx2(model: &Model, ws: &mut CrbaWs, ends: &[usize], poses: Xfs<f64>, data: &mut [f64]) {
    columns(model, ws, ends, poses, data)
}
