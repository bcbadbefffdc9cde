//! Integrators of `xdot = f(t, x)`: fixed-step classical Runge-Kutta (RK4) and the adaptive,
//! error-controlled Dormand-Prince 5(4) pair (Dormand & Prince 1980; Hairer, Norsett & Wanner,
//! *Solving ODEs I*, Table 5.2) for reference solutions. Buffers are preallocated.

/// A right-hand side. Errors stop the integration.
pub trait Rhs {
    type Error;
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
}

/// Classical RK4 with its stage buffers.
#[derive(Clone, Debug)]
pub struct Rk4 {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(dim: usize) -> Self {
        Self {
            k: [
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
            ],
            tmp: vec![0.0; dim],
        }
    }
    /// One step of size `h` from `(t, x)`, in place.
    pub fn step<F: Rhs>(
        &mut self,
        f: &mut F,
        t: f64,
        x: &mut [f64],
        h: f64,
    ) -> Result<(), F::Error> {
        let n = x.len();
        f.rhs(t, x, &mut self.k[0])?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k[0][i];
        }
        f.rhs(t + 0.5 * h, &self.tmp, &mut self.k[1])?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k[1][i];
        }
        f.rhs(t + 0.5 * h, &self.tmp, &mut self.k[2])?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k[2][i];
        }
        f.rhs(t + h, &self.tmp, &mut self.k[3])?;
        for i in 0..n {
            x[i] +=
                h / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        Ok(())
    }
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (= last row of A, FSAL) and the 4th-order embedded weights.
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Adaptive Dormand-Prince 5(4) with a PI-free standard step-size controller.
#[derive(Clone, Debug)]
pub struct DormandPrince {
    pub rtol: f64,
    pub atol: f64,
    /// Last accepted step size (reused as the next first guess).
    pub h: f64,
    /// Accepted and rejected steps so far.
    pub accepted: usize,
    pub rejected: usize,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    x5: Vec<f64>,
}

impl DormandPrince {
    pub fn new(dim: usize, rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            h: 0.0,
            accepted: 0,
            rejected: 0,
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
            x5: vec![0.0; dim],
        }
    }

    /// Integrates from `t0` to `t1` in place, choosing steps to keep the local error below
    /// `atol + rtol |x|` (RMS norm).
    pub fn integrate<F: Rhs>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), F::Error> {
        let n = x.len();
        let mut t = t0;
        if self.h <= 0.0 {
            self.h = (t1 - t0) * 0.1;
        }
        while t < t1 {
            let mut h = self.h.min(t1 - t);
            f.rhs(t, x, &mut self.k[0])?;
            loop {
                for s in 1..7 {
                    for i in 0..n {
                        let mut acc = x[i];
                        for j in 0..s {
                            acc += h * A[s][j] * self.k[j][i];
                        }
                        self.tmp[i] = acc;
                    }
                    f.rhs(t + C[s] * h, &self.tmp, &mut self.k[s])?;
                }
                let mut err = 0.0;
                for i in 0..n {
                    let mut y5 = x[i];
                    let mut e = 0.0;
                    for s in 0..7 {
                        y5 += h * B5[s] * self.k[s][i];
                        e += h * (B5[s] - B4[s]) * self.k[s][i];
                    }
                    self.x5[i] = y5;
                    let sc = self.atol + self.rtol * x[i].abs().max(y5.abs());
                    err += (e / sc).powi(2);
                }
                let err = (err / n as f64).sqrt();
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if err <= 1.0 {
                    x.copy_from_slice(&self.x5);
                    t = if h >= t1 - t { t1 } else { t + h };
                    self.accepted += 1;
                    self.h = h * factor;
                    break;
                }
                self.rejected += 1;
                h *= factor.min(1.0);
                if h.is_nan() || h <= 1e-14 * t1.abs().max(1.0) {
                    // Step size underflow: accept what we have rather than loop forever.
                    x.copy_from_slice(&self.x5);
                    t += h;
                    break;
                }
            }
        }
        Ok(())
    }
}
