//! `Model`'s evaluation of a dynamics function on one state or a batch: the inputs read and
//! checked, the GIL released over a batch, batches split over the cores, and the batched
//! recursions run where a call has them.

use nalgebra::DMatrix;
use numpy::PyArray1;
use pyo3::prelude::*;
use rayon::prelude::*;
use sacm_core::dynamics::{self as dy, Workspace};
use sacm_core::model::Model;

use crate::convert::{batch_of, shape_text, value_error, Arg};
use crate::model::PyModel;

impl PyModel {
    /// Evaluates the function `make()` returns on every state of `args` (each `(n,)` or
    /// `(N, n)`, all alike), writing `out_shape` values per state; the result has a leading
    /// `N` axis for a batch. The GIL is released while it runs; a batch of more than
    /// [`PARALLEL_FROM`] states is split into chunks run on the cores (rayon, one workspace
    /// per chunk: every state's result is the same bits as alone). With `batched`, a batch
    /// runs it on each chunk instead: the batched recursions, four states per SIMD register,
    /// whose states are the single-state recursion's bits, and equal to rounding the
    /// generated kernel that a single-state call on a known structure runs.
    pub(crate) fn eval<'py, F, M>(
        &self,
        py: Python<'py>,
        args: &[(&str, &Bound<'py, PyAny>)],
        out_shape: &[usize],
        make: M,
        batched: Option<&BatchFn>,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: FnMut(&Model, &mut Workspace, &[&[f64]; 3], &mut [f64]) -> Result<(), String>,
        M: Fn() -> F + Sync + Send,
    {
        let n = self.model.dof();
        let held = args
            .iter()
            .map(|(name, a)| Arg::new(a, name))
            .collect::<PyResult<Vec<_>>>()?;
        let mut inputs = Vec::with_capacity(args.len());
        let mut batch = None;
        for (k, ((name, _), a)) in args.iter().zip(&held).enumerate() {
            let (v, shape) = a.values(name)?;
            let b = batch_of(&shape, n, name)?;
            if k > 0 && b != batch {
                return Err(value_error(format!(
                    "{name} has shape {}, expected the shape of {} ({})",
                    shape_text(&shape),
                    args[0].0,
                    match batch {
                        None => format!("({n},)"),
                        Some(m) => format!("({m}, {n})"),
                    }
                )));
            }
            batch = b;
            inputs.push(v);
        }
        let states = batch.unwrap_or(1);
        let per: usize = out_shape.iter().product();
        let len = states.saturating_mul(per);
        let mut out: Vec<f64> = Vec::new();
        out.try_reserve_exact(len).map_err(|_| {
            pyo3::exceptions::PyMemoryError::new_err(format!(
                "the result of {states} states needs {len} numbers: more memory than there is"
            ))
        })?;
        out.resize(len, 0.0);
        let model = &self.model;
        let inputs = &inputs;
        let batched = batched.filter(|_| batch.is_some());
        // States [from, from + out.len() / per) into `out`.
        let run = |ws: &mut Workspace, from: usize, out: &mut [f64]| -> Result<(), String> {
            if let Some(b) = batched {
                let count = out.len() / per.max(1);
                let empty: &[f64] = &[];
                let mut s = [empty; 3];
                for (a, v) in inputs.iter().enumerate() {
                    s[a] = &v[from * n..(from + count) * n];
                }
                return b(model, &mut dy::BatchWs::new(model), from, &s, out);
            }
            let mut f = make();
            let empty: &[f64] = &[];
            for (j, o) in out.chunks_mut(per.max(1)).enumerate() {
                let k = from + j;
                let mut s = [empty; 3];
                for (a, v) in inputs.iter().enumerate() {
                    s[a] = &v[k * n..(k + 1) * n];
                }
                f(model, ws, &s, o).map_err(|e| match batch {
                    Some(_) => format!("state {k}: {e}"),
                    None => e,
                })?;
            }
            Ok(())
        };
        // One state: no GIL release (it costs more than the call); a batch without the GIL.
        if batch.is_none() {
            let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
            run(&mut ws, 0, &mut out).map_err(value_error)?;
        } else {
            py.detach(|| -> Result<(), String> {
                if states < PARALLEL_FROM || per == 0 {
                    return run(&mut Workspace::new(model), 0, &mut out);
                }
                let chunk = states
                    .div_ceil(4 * rayon::current_num_threads())
                    .max(PARALLEL_FROM / 4);
                out.par_chunks_mut(chunk * per)
                    .enumerate()
                    .try_for_each(|(c, o)| run(&mut Workspace::new(model), c * chunk, o))
            })
            .map_err(value_error)?;
        }
        let mut shape: Vec<usize> = Vec::with_capacity(out_shape.len() + 1);
        if let Some(b) = batch {
            shape.push(b);
        }
        shape.extend_from_slice(out_shape);
        if shape.is_empty() {
            return Ok(out[0].into_pyobject(py)?.into_any());
        }
        if batch.is_none() && shape.len() == 1 {
            // One state: numpy's own small allocation (cheaper than handing it the Vec).
            return Ok(PyArray1::from_slice(py, &out).into_any());
        }
        if shape.len() == 1 {
            return Ok(PyArray1::from_vec(py, out).into_any());
        }
        let a = numpy::ndarray::ArrayD::from_shape_vec(numpy::ndarray::IxDyn(&shape), out)
            .expect("the output holds the product of its shape");
        Ok(numpy::PyArray::from_owned_array(py, a).into_any())
    }
}

/// A batched evaluation: `(model, workspace, index of the first state, inputs, outputs)`.
pub(crate) type BatchFn<'a> = dyn Fn(&Model, &mut dy::BatchWs, usize, &[&[f64]; 3], &mut [f64]) -> Result<(), String>
    + Sync
    + 'a;

/// A batch error with the state counted from the whole batch.
pub(crate) fn batch_error(e: dy::DynError, from: usize) -> String {
    match e {
        dy::DynError::SingularState {
            state,
            joint,
            value,
        } => format!(
            "state {}: the articulated inertia of joint '{joint}' is {value:e}, expected > 0 \
             (singular mass matrix)",
            from + state
        ),
        e => e.to_string(),
    }
}

/// Batches of at least this many states run on every core.
pub const PARALLEL_FROM: usize = 2048;

/// Copies a column-major matrix into row-major `out`.
pub(crate) fn rows_into(m: &DMatrix<f64>, out: &mut [f64]) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}
