//! Physical consistency of an estimated rigid body, and the projection onto the consistent set.
//!
//! The pseudo-inertia of a body with mass `m`, first moment `h = m c` and rotational inertia
//! `I_O` about its frame origin (Wensing, Kim, Slotine 2017; Pinocchio's `PseudoInertia`):
//!
//! `J = [[Sigma, h], [h^T, m]]`, `Sigma = int r r^T dm = 1/2 tr(I_O) 1 - I_O`.
//!
//! `J >= 0` (positive semi-definite) is the closure of the set of bodies a non-negative mass
//! density can realise: it holds iff `m >= 0` and (for `m > 0`) the Schur complement
//! `Sigma_C = Sigma - h h^T / m` (the second moment about the centre of mass) is `>= 0`; the
//! principal moments of `I_C = tr(Sigma_C) 1 - Sigma_C` are `I_1 = s_2 + s_3` etc., so
//! `s_i >= 0` is exactly the triangle inequality `I_j + I_k >= I_i`, and `I_C >= 0` follows.
//! Drake's `SpatialInertia::IsPhysicallyValid` checks the same set through `m >= 0` and the
//! triangle inequalities of `I_C`. (A massless body must then carry no first moment.)
//!
//! The projection clips eigenvalues at zero: the nearest positive semi-definite matrix in the
//! Frobenius norm, so the metric is chosen by what is clipped. Two metrics:
//!
//! - [`ConsistencyProjection::scaled`]: clip `J_s = S J S`, `S = diag(1/L, 1/L, 1/L, 1)`, so
//!   `||dJ_s||_F^2 = ||dSigma||^2 / L^4 + 2 ||dh||^2 / L^2 + dm^2` (every entry in kg; a
//!   violation is shared between mass, first moment and second moment as `L` says).
//! - [`ConsistencyProjection::mass_and_com_first`] (the payload's): the limit `L -> infinity`
//!   of the first. Changing the second moment costs nothing against the mass and the first
//!   moment, so for `m > 0` the mass and the centre of mass are kept and the Schur complement
//!   `Sigma_C` alone is clipped: `Sigma' = h h^T / m + (Sigma_C)_+` (the Frobenius-nearest
//!   second moment about the centre of mass that a density realises); a non-positive mass
//!   makes the empty body. Why: a payload's mass and centre of mass are identified from
//!   gravity, which acts in every sample, its second moments only from accelerations, which
//!   are small in most motions; the projection moves what the data know least. (With a finite
//!   `L` of the tip link's size, 0.1 m, clipping moved the identified 1.500 kg of a Panda
//!   payload by 4 %.)
//!
//! The payload's projection also holds the mass inside a sphere of radius `R` about the frame
//! origin ([`ConsistencyProjection::within`]; the payload estimate's `R` is the arm's reach,
//! `Model::reach`): the necessary condition `tr(J Q) >= 0`
//! of Wensing, Kim and Slotine for a density supported in the sphere, `Q = diag(-1/R^2 1, 1)`,
//! i.e. `tr(Sigma) <= m R^2`, with the centre of mass within `R`. The centre of mass is
//! pulled radially onto the sphere where it lies outside, and the second moment about it is
//! the Frobenius-nearest one `>= 0` with trace `<= m R^2 - m |c|^2` (its eigenvalues lowered
//! by one amount and clipped at zero). Without it, a near-massless estimate (a dropped
//! payload's: 0.0002 kg with a centre of mass 30 m away) was consistent with an inertia of
//! 0.2 kg m^2 about the tip body, ten times the UR10's wrist; handed to the adaptive law with
//! realistic sensors, that wrist oscillated into its velocity limit 31 ms later.
//!
//! Both are closed-form, deterministic and allocate nothing (a 4 x 4 or 3 x 3 symmetric
//! eigendecomposition on the stack); the set is convex, so either projection is
//! non-expansive in its metric: the projected estimate is never farther from a consistent
//! truth than the estimate. (Where it acts: [`super::PayloadUnknowns`].)
//!
//! A point-mass payload (`m`, `h`; its inertia about the frame origin `-[h]x [h]x / m`
//! follows) is consistent iff `m > 0`, or `m = 0` and `h = 0`; that set is not closed
//! (`m -> 0` with `h` fixed sends the point to infinity), so the projection sends a
//! non-positive mass to the empty payload (no mass, no moment).

use nalgebra::{Matrix3, Matrix4, SymmetricEigen};

use crate::model::PARAMS_PER_BODY;
use crate::signals::ControlError;

/// Iterations the 4 x 4 symmetric eigensolver may take (it converges in a handful).
const EIGEN_ITERATIONS: usize = 200;

/// Relative level below which a negative eigenvalue is rounding, not a violation: the
/// backward error of the eigendecomposition and of forming `V diag(lambda) V^T` is a few
/// `n eps ||J||` each (`n <= 4`); this is that bound with a factor-of-four margin, so a
/// projected body (clipped to exactly zero, then re-formed) tests consistent again.
pub const ROUNDING_LEVEL: f64 = 16.0 * 4.0 * f64::EPSILON;

/// The pseudo-inertia `J` of the 10 parameters `p` (Pinocchio order: `m, mc_x, mc_y, mc_z,
/// I_xx, I_xy, I_yy, I_xz, I_yz, I_zz`, about the frame origin).
pub fn pseudo_inertia(p: &[f64; PARAMS_PER_BODY]) -> Matrix4<f64> {
    let i = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let half_trace = 0.5 * (p[4] + p[6] + p[9]);
    let s = Matrix3::from_diagonal_element(half_trace) - i;
    Matrix4::new(
        s[(0, 0)],
        s[(0, 1)],
        s[(0, 2)],
        p[1],
        s[(1, 0)],
        s[(1, 1)],
        s[(1, 2)],
        p[2],
        s[(2, 0)],
        s[(2, 1)],
        s[(2, 2)],
        p[3],
        p[1],
        p[2],
        p[3],
        p[0],
    )
}

/// The 10 parameters of a pseudo-inertia (`I_O = tr(Sigma) 1 - Sigma`).
pub fn from_pseudo_inertia(j: &Matrix4<f64>) -> [f64; PARAMS_PER_BODY] {
    let tr = j[(0, 0)] + j[(1, 1)] + j[(2, 2)];
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        tr - j[(0, 0)],
        -j[(0, 1)],
        tr - j[(1, 1)],
        -j[(0, 2)],
        -j[(1, 2)],
        tr - j[(2, 2)],
    ]
}

/// The metric of a [`ConsistencyProjection`] (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConsistencyMetric {
    /// Clip the eigenvalues of `S J S` with the length `L`, m.
    Scaled { length: f64 },
    /// Keep the mass and the centre of mass; clip the second moment about the centre of mass.
    MassAndComFirst,
}

/// The projection onto the physically consistent rigid bodies in one of the metrics of the
/// module doc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConsistencyProjection {
    metric: ConsistencyMetric,
    /// The radius of the sphere about the frame origin that holds the body's mass, m
    /// (infinite: no bound; [`ConsistencyProjection::within`]).
    radius: f64,
}

/// `V diag(max(lambda, 0)) V^T`, symmetric by construction.
fn clipped<const D: usize>(
    lam: &nalgebra::SVector<f64, D>,
    v: &nalgebra::SMatrix<f64, D, D>,
) -> nalgebra::SMatrix<f64, D, D> {
    let mut out = nalgebra::SMatrix::<f64, D, D>::zeros();
    for r in 0..D {
        for c in r..D {
            let mut s = 0.0;
            for k in 0..D {
                s += lam[k].max(0.0) * v[(r, k)] * v[(c, k)];
            }
            out[(r, c)] = s;
            out[(c, r)] = s;
        }
    }
    out
}

impl ConsistencyProjection {
    /// Eigenvalue clipping of the scaled pseudo-inertia with the length `length` (m, finite
    /// and `> 0`).
    pub fn scaled(length: f64) -> Result<Self, ControlError> {
        if length.is_finite() && length > 0.0 {
            Ok(Self {
                metric: ConsistencyMetric::Scaled { length },
                radius: f64::INFINITY,
            })
        } else {
            Err(ControlError::Config {
                field: "consistency length".into(),
                value: length.to_string(),
                expected: "a finite length > 0 (m)".into(),
            })
        }
    }

    /// Mass and centre of mass kept, the second moment about the centre of mass clipped (the
    /// payload's metric).
    pub fn mass_and_com_first() -> Self {
        Self {
            metric: ConsistencyMetric::MassAndComFirst,
            radius: f64::INFINITY,
        }
    }

    /// The same with the mass held inside the sphere of `radius` (m) about the frame origin
    /// (the mass-and-centre-of-mass metric only): the centre of mass within `radius`, and the
    /// second moment `tr(Sigma) <= m radius^2` (Wensing, Kim and Slotine's bounding-volume
    /// condition `tr(J Q) >= 0` for a sphere), so a near-massless body has a near-zero
    /// inertia, not the inertia of a speck metres away.
    pub fn within(self, radius: f64) -> Self {
        Self { radius, ..self }
    }

    pub fn metric(&self) -> ConsistencyMetric {
        self.metric
    }

    /// `J >= 0` up to the rounding of the eigendecomposition ([`ROUNDING_LEVEL`]): exactly
    /// the bodies [`ConsistencyProjection::project`] leaves alone.
    pub fn is_consistent(&self, p: &[f64; PARAMS_PER_BODY]) -> bool {
        let mut q = *p;
        !self.project(&mut q)
    }

    /// Projects `p` onto the consistent bodies; a non-finite body becomes the empty one.
    /// Returns whether it acted; a consistent `p` is left bit for bit. No allocation.
    pub fn project(&self, p: &mut [f64; PARAMS_PER_BODY]) -> bool {
        if !p.iter().all(|x| x.is_finite()) {
            *p = [0.0; PARAMS_PER_BODY];
            return true;
        }
        match self.metric {
            ConsistencyMetric::Scaled { length } => project_scaled(p, length),
            ConsistencyMetric::MassAndComFirst => project_mass_and_com_first(p, self.radius),
        }
    }
}

fn project_scaled(p: &mut [f64; PARAMS_PER_BODY], length: f64) -> bool {
    let unscale = |k: usize| if k < 3 { length } else { 1.0 };
    let mut j = pseudo_inertia(p);
    for r in 0..4 {
        for c in 0..4 {
            j[(r, c)] /= unscale(r) * unscale(c);
        }
    }
    let Some(e) = SymmetricEigen::try_new(j, f64::EPSILON, EIGEN_ITERATIONS) else {
        *p = [0.0; PARAMS_PER_BODY];
        return true;
    };
    let lam = &e.eigenvalues;
    let big = lam.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if big == 0.0 || -lam.min() <= ROUNDING_LEVEL * big {
        return false;
    }
    let mut j = clipped(lam, &e.eigenvectors);
    for r in 0..4 {
        for c in 0..4 {
            j[(r, c)] *= unscale(r) * unscale(c);
        }
    }
    *p = from_pseudo_inertia(&j);
    true
}

fn project_mass_and_com_first(p: &mut [f64; PARAMS_PER_BODY], radius: f64) -> bool {
    let m = p[0];
    let mut h = nalgebra::Vector3::new(p[1], p[2], p[3]);
    if m < 0.0 || (m == 0.0 && h != nalgebra::Vector3::zeros()) {
        *p = [0.0; PARAMS_PER_BODY];
        return true;
    }
    let j = pseudo_inertia(p);
    let sigma: Matrix3<f64> = j.fixed_view::<3, 3>(0, 0).into_owned();
    // The first moment's share h h^T / m (none for the massless body).
    let share = |h: &nalgebra::Vector3<f64>| {
        if m > 0.0 {
            h * h.transpose() / m
        } else {
            Matrix3::zeros()
        }
    };
    // The second moment about the centre of mass, then the centre within the sphere.
    let sigma_c = sigma - share(&h);
    let mut moved = false;
    if m > 0.0 && h.norm() > m * radius {
        h *= m * radius / h.norm();
        moved = true;
    }
    let hh = share(&h);
    let Some(e) = SymmetricEigen::try_new(sigma_c, f64::EPSILON, EIGEN_ITERATIONS) else {
        *p = [0.0; PARAMS_PER_BODY];
        return true;
    };
    // Rounding of Sigma_C is relative to the terms it is the difference of.
    let scale = sigma.abs().max().max(hh.abs().max());
    let negative = -e.eigenvalues.min() > ROUNDING_LEVEL * scale;
    // The room the sphere leaves for the second moment about the centre of mass.
    let room = (m * radius * radius - hh.trace()).max(0.0);
    let over = e.eigenvalues.map(|l| l.max(0.0)).sum() > room + ROUNDING_LEVEL * scale;
    if !negative && !moved && !over {
        return false;
    }
    // The Frobenius-nearest second moment that is >= 0 with trace <= room: the eigenvalues
    // lowered by one amount and clipped at zero (the projection onto a simplex).
    let lam = if over {
        let mut sorted = [e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]];
        sorted.sort_unstable_by(|a, b| b.total_cmp(a));
        // (With no room at all every eigenvalue goes to zero: the first candidate.)
        let (mut shift, mut sum) = (sorted[0] - room, 0.0);
        for (k, l) in sorted.iter().enumerate() {
            sum += l;
            let t = (sum - room) / (k + 1) as f64;
            if *l > t {
                shift = t;
            }
        }
        e.eigenvalues.map(|l| l - shift)
    } else {
        e.eigenvalues
    };
    let s = hh + clipped(&lam, &e.eigenvectors);
    let mut jp = j;
    jp.fixed_view_mut::<3, 3>(0, 0).copy_from(&s);
    for k in 0..3 {
        jp[(k, 3)] = h[k];
        jp[(3, k)] = h[k];
    }
    *p = from_pseudo_inertia(&jp);
    true
}

/// Point-mass payload `p = [m, h_x, h_y, h_z]`: consistent iff `m > 0`, or the empty payload.
pub fn point_mass_is_consistent(p: &[f64; 4]) -> bool {
    p.iter().all(|x| x.is_finite()) && (p[0] > 0.0 || p == &[0.0; 4])
}

/// Projects a point-mass payload: a non-positive (or non-finite) mass becomes the empty
/// payload (module doc). Returns whether it acted.
pub fn project_point_mass(p: &mut [f64; 4]) -> bool {
    if point_mass_is_consistent(p) {
        return false;
    }
    *p = [0.0; 4];
    true
}

/// The inertia about the frame origin of a point mass with mass `m` and first moment `h`:
/// `m [c]x^T [c]x = (|h|^2 1 - h h^T) / m`, in the order `I_xx, I_xy, I_yy, I_xz, I_yz,
/// I_zz`; zero for `m <= 0` (no point mass).
pub fn point_mass_second_moment(m: f64, h: [f64; 3]) -> [f64; 6] {
    if m.is_nan() || m <= 0.0 {
        return [0.0; 6];
    }
    let [x, y, z] = h;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    [
        (yy + zz) / m,
        -x * y / m,
        (xx + zz) / m,
        -x * z / m,
        -y * z / m,
        (xx + yy) / m,
    ]
}
