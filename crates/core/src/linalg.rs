//! Small dense symmetric positive definite routines that work in place (no allocation), for
//! the per-step solves of the controllers and estimators (`n <= ~10` rows).

use nalgebra::DMatrix;

/// Cholesky factorisation `A = L L^T` in place: the lower triangle of `a` becomes `L` (the
/// strict upper triangle is left as it was). Returns the index of the first non-positive
/// pivot when `A` is not (numerically) positive definite: `pivot <= tol * max(diag)`.
pub fn cholesky_in_place(a: &mut DMatrix<f64>, tol: f64) -> Result<(), usize> {
    let n = a.nrows();
    let d = a.as_mut_slice(); // column-major: (i, j) at i + j n
    let mut dmax = 0.0f64;
    for i in 0..n {
        dmax = dmax.max(d[i + i * n].abs());
    }
    for j in 0..n {
        let mut p = d[j + j * n];
        for k in 0..j {
            let l = d[j + k * n];
            p -= l * l;
        }
        if p.is_nan() || p <= tol * dmax || !p.is_finite() {
            return Err(j);
        }
        let l = p.sqrt();
        d[j + j * n] = l;
        let inv = 1.0 / l;
        for i in j + 1..n {
            let mut s = d[i + j * n];
            for k in 0..j {
                s -= d[i + k * n] * d[j + k * n];
            }
            d[i + j * n] = s * inv;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place (`b` becomes `x`) with the factor of [`cholesky_in_place`].
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let d = l.as_slice();
    let b = &mut b[..n];
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= d[i + k * n] * b[k];
        }
        b[i] = s / d[i + i * n];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= d[k + i * n] * b[k];
        }
        b[i] = s / d[i + i * n];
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
