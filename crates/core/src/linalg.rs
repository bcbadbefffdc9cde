//! Small dense symmetric positive definite routines that work in place (no allocation), for
//! the per-step solves of the controllers and estimators (`n <= ~10` rows).

use nalgebra::DMatrix;

/// Cholesky factorisation `A = L L^T` in place: the lower triangle of `a` becomes `L` (the
/// strict upper triangle is left as it was). Returns the index of the first non-positive
/// pivot when `A` is not (numerically) positive definite: `pivot <= tol * max(diag)`.
pub fn cholesky_in_place(a: &mut DMatrix<f64>, tol: f64) -> Result<(), usize> {
    let n = a.nrows();
    let mut dmax = 0.0f64;
    for i in 0..n {
        dmax = dmax.max(a[(i, i)].abs());
    }
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= tol * dmax || !d.is_finite() {
            return Err(j);
        }
        let l = d.sqrt();
        a[(j, j)] = l;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / l;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place (`b` becomes `x`) with the factor of [`cholesky_in_place`].
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Copies the lower triangle of `a` onto its upper triangle.
pub fn mirror_lower(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in j + 1..n {
            a[(j, i)] = a[(i, j)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_against_nalgebra() {
        let m = DMatrix::from_fn(4, 4, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let a = &m * m.transpose() + DMatrix::identity(4, 4);
        let b = [1.0, -2.0, 0.5, 3.0];
        let mut l = a.clone();
        cholesky_in_place(&mut l, 1e-14).unwrap();
        let mut x = b;
        cholesky_solve_in_place(&l, &mut x);
        let want = a
            .clone()
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_row_slice(&b));
        for i in 0..4 {
            assert!(
                (x[i] - want[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                x[i],
                want[i]
            );
        }
    }

    #[test]
    fn reports_indefinite_pivot() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(cholesky_in_place(&mut a, 1e-14), Err(1));
    }
}
