//! Batched dynamics: many states per call, four at a time, one state per SIMD lane
//! ([`F4`]): the recursions of [`super::lanes`] (the same code as the single-state calls, so
//! each state's result is bit for bit the single-state generic recursion's). On x86-64 with
//! AVX2 the four lanes are one register (detected at run time); elsewhere two SSE2 ones.
//!
//! Layout: state `k`'s vectors at `k n .. (k + 1) n` of each flat slice (`N x n`, row-major),
//! the regressor's `n x 10 n` block of state `k` at `k n 10 n ..`, column-major like
//! [`nalgebra::DMatrix`]. The generated kernels of known structures are not used here.

use super::lanes::aba::{aba as aba_lanes, AbaLanes};
use super::lanes::regressor::{regressor as regressor_lanes, RegressorLanes};
use super::lanes::rnea::{rnea as rnea_lanes, RneaLanes, Xfs};
use super::lanes::F4;
use super::DynError;
use crate::model::{Model, PARAMS_PER_BODY};

/// Workspace of the batched algorithms (one per model; the batch size is free).
#[derive(Clone, Debug)]
pub struct BatchWs {
    rnea: RneaLanes<F4>,
    aba: AbaLanes<F4>,
    regressor: RegressorLanes<F4>,
    a: Vec<F4>,
    b: Vec<F4>,
    c: Vec<F4>,
    out: Vec<F4>,
    /// The four states' regressors, lane by lane (`n x 10 n`, column-major).
    y: Vec<F4>,
}

impl BatchWs {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            rnea: RneaLanes::new(n),
            aba: AbaLanes::new(n),
            regressor: RegressorLanes::new(n),
            a: vec![F4::default(); n],
            b: vec![F4::default(); n],
            c: vec![F4::default(); n],
            out: vec![F4::default(); n],
            y: vec![F4::default(); n * PARAMS_PER_BODY * n],
        }
    }
}

/// The number of states in `(name, slice)` inputs of `n` values each, all the same.
fn states(
    model: &Model,
    ws: &BatchWs,
    inputs: [(&'static str, &[f64]); 3],
) -> Result<usize, DynError> {
    let n = model.dof();
    if ws.a.len() != n {
        return Err(DynError::Workspace {
            got: ws.a.len(),
            expected: n,
        });
    }
    let count = inputs[0].1.len() / n.max(1);
    for (what, v) in inputs {
        if v.len() != count * n {
            return Err(DynError::Dimension {
                what,
                got: v.len().to_string(),
                expected: format!("{count} states x {n} joints = {}", count * n),
            });
        }
    }
    Ok(count)
}

fn check_out(what: &'static str, out: &[f64], expected: usize) -> Result<(), DynError> {
    if out.len() != expected {
        return Err(DynError::Dimension {
            what,
            got: out.len().to_string(),
            expected: expected.to_string(),
        });
    }
    Ok(())
}

/// States `first .. first + 4` of `src` into lanes (the last state repeated past the end).
#[inline(always)]
fn gather(src: &[f64], n: usize, first: usize, count: usize, dst: &mut [F4]) {
    for (j, d) in dst.iter_mut().enumerate() {
        for lane in 0..4 {
            let k = (first + lane).min(count - 1);
            d.0[lane] = src[k * n + j];
        }
    }
}

/// The lanes of real states back to `dst`.
#[inline(always)]
fn scatter(src: &[F4], n: usize, first: usize, count: usize, dst: &mut [f64]) {
    for (j, s) in src.iter().enumerate() {
        for lane in 0..(count - first).min(4) {
            dst[(first + lane) * n + j] = s.0[lane];
        }
    }
}

/// Runs `body` under AVX2 when the CPU has it (the same operations: no fused multiply-add is
/// formed, so the results are the same bits either way).
macro_rules! dispatch {
    ($name:ident, $avx:ident, ($($arg:ident: $ty:ty),*) -> $ret:ty $body:block) => {
        #[inline(always)]
        fn $name($($arg: $ty),*) -> $ret $body
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx($($arg: $ty),*) -> $ret {
            $name($($arg),*)
        }
    };
}

#[inline(always)]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

macro_rules! run {
    ($name:ident, $avx:ident, $($arg:expr),*) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx2() {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { $avx($($arg),*) }
            } else {
                $name($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $name($($arg),*)
        }
    }};
}

dispatch!(rnea_chunks, rnea_chunks_avx2, (model: &Model, ws: &mut BatchWs, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64], count: usize) -> () {
    let n = model.dof();
    let mut first = 0;
    while first < count {
        gather(q, n, first, count, &mut ws.a);
        gather(qd, n, first, count, &mut ws.b);
        gather(qdd, n, first, count, &mut ws.c);
        rnea_lanes(model, &mut ws.rnea, Xfs::At(&ws.a), Some(&ws.b), Some(&ws.c), true, &mut ws.out);
        scatter(&ws.out, n, first, count, tau);
        first += 4;
    }
});

dispatch!(aba_chunks, aba_chunks_avx2, (model: &Model, ws: &mut BatchWs, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64], count: usize) -> Result<(), DynError> {
    let n = model.dof();
    let mut first = 0;
    while first < count {
        gather(q, n, first, count, &mut ws.a);
        gather(qd, n, first, count, &mut ws.b);
        gather(tau, n, first, count, &mut ws.c);
        aba_lanes(model, &mut ws.aba, &ws.a, &ws.b, &ws.c, &mut ws.out).map_err(|(joint, lane, value)| {
            DynError::SingularState {
                state: (first + lane).min(count - 1),
                joint: model.joints()[joint].name.clone(),
                value,
            }
        })?;
        scatter(&ws.out, n, first, count, qdd);
        first += 4;
    }
    Ok(())
});

dispatch!(regressor_chunks, regressor_chunks_avx2, (model: &Model, ws: &mut BatchWs, q: &[f64], qd: &[f64], qdd: &[f64], y: &mut [f64], count: usize) -> () {
    let n = model.dof();
    let block = n * PARAMS_PER_BODY * n;
    let mut first = 0;
    while first < count {
        gather(q, n, first, count, &mut ws.a);
        gather(qd, n, first, count, &mut ws.b);
        gather(qdd, n, first, count, &mut ws.c);
        let yl = &mut ws.y;
        regressor_lanes(model, &mut ws.regressor, Xfs::At(&ws.a), &ws.b, &ws.c, None, |r, c, v: F4| {
            yl[r + c * n] = v;
        });
        // Each state's block written in order.
        for lane in 0..(count - first).min(4) {
            let out = &mut y[(first + lane) * block..(first + lane + 1) * block];
            for (o, v) in out.iter_mut().zip(yl.iter()) {
                *o = v.0[lane];
            }
        }
        first += 4;
    }
});

/// Inverse dynamics of `N` states: `tau = M qdd + C qd + g` (`N x n` each, row-major).
pub fn rnea_batch(
    model: &Model,
    ws: &mut BatchWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), DynError> {
    let count = states(model, ws, [("q", q), ("qd", qd), ("qdd", qdd)])?;
    check_out("tau", tau, count * model.dof())?;
    run!(
        rnea_chunks,
        rnea_chunks_avx2,
        model,
        ws,
        q,
        qd,
        qdd,
        tau,
        count
    );
    Ok(())
}

/// Forward dynamics of `N` states: `qdd` from `tau` at `(q, qd)` (`N x n` each). A singular
/// joint is reported with its state's index.
pub fn aba_batch(
    model: &Model,
    ws: &mut BatchWs,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), DynError> {
    let count = states(model, ws, [("q", q), ("qd", qd), ("tau", tau)])?;
    check_out("qdd", qdd, count * model.dof())?;
    run!(
        aba_chunks,
        aba_chunks_avx2,
        model,
        ws,
        q,
        qd,
        tau,
        qdd,
        count
    )
}

/// Joint-torque regressors of `N` states: state `k`'s `n x 10 n` block (column-major) at
/// `y[k n 10 n ..]`.
pub fn regressor_batch(
    model: &Model,
    ws: &mut BatchWs,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    y: &mut [f64],
) -> Result<(), DynError> {
    let count = states(model, ws, [("q", q), ("qd", qd), ("qdd", qdd)])?;
    let n = model.dof();
    check_out("regressor", y, count * n * PARAMS_PER_BODY * n)?;
    run!(
        regressor_chunks,
        regressor_chunks_avx2,
        model,
        ws,
        q,
        qd,
        qdd,
        y,
        count
    );
    Ok(())
}
