//! `sacm.Model`: an arm (URDF, DH table, built-in) with its inertial parameters and payloads,
//! and its dynamics on one state or a batch of states (the GIL released over a batch).

use nalgebra::{DMatrix, Vector3};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use sacm_core::dynamics::{self as dy, Workspace};
use sacm_core::model::{Model, Payload};
use sacm_core::spatial::Se3;

use crate::convert::{batch_of, shape_text, value_error, values, Arg};

/// A manipulator: its structure, inertial parameters and payloads, and a workspace for its
/// dynamics. Units: SI (rad, m, kg, N m, s).
#[pyclass(name = "Model", module = "sacm")]
pub struct PyModel {
    pub model: Model,
    /// One-state calls' workspace (they hold the GIL, so the lock is never contended);
    /// batches make their own.
    ws: std::sync::Mutex<Workspace>,
}

impl PyModel {
    pub fn new(model: Model) -> Self {
        let ws = std::sync::Mutex::new(Workspace::new(&model));
        Self { model, ws }
    }

    /// The frame named `frame`, or the tip frame.
    fn frame(&self, frame: Option<&str>) -> PyResult<usize> {
        match frame {
            None => Ok(self.model.tip_frame()),
            Some(f) => self.model.frame_index(f).map_err(value_error),
        }
    }

    /// Evaluates the function `make()` returns on every state of `args` (each `(n,)` or
    /// `(N, n)`, all alike), writing `out_shape` values per state; the result has a leading
    /// `N` axis for a batch. The GIL is released while it runs; a batch of more than
    /// [`PARALLEL_FROM`] states is split into chunks run on the cores (rayon, one workspace
    /// per chunk: every state's result is the same bits as alone). With `batched`, a batch
    /// runs it on each chunk instead: the batched recursions, four states per SIMD register,
    /// whose states are the single-state recursion's bits, and equal to rounding the
    /// generated kernel that a single-state call on a known structure runs.
    fn eval<'py, F, M>(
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
type BatchFn<'a> = dyn Fn(&Model, &mut dy::BatchWs, usize, &[&[f64]; 3], &mut [f64]) -> Result<(), String>
    + Sync
    + 'a;

/// A batch error with the state counted from the whole batch.
fn batch_error(e: dy::DynError, from: usize) -> String {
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
fn rows_into(m: &DMatrix<f64>, out: &mut [f64]) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

fn pose_into(p: &Se3, out: &mut [f64]) {
    for i in 0..3 {
        for j in 0..3 {
            out[4 * i + j] = p.rot[(i, j)];
        }
        out[4 * i + 3] = p.trans[i];
    }
    out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

fn vec3(v: Option<Vec<f64>>, name: &str) -> PyResult<Vector3<f64>> {
    match v {
        None => Ok(Vector3::zeros()),
        Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
            Ok(Vector3::new(v[0], v[1], v[2]))
        }
        Some(v) => Err(value_error(format!(
            "{name} is {v:?}, expected 3 finite numbers (m)"
        ))),
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file. `lock`: joints fixed at a position, `{"joint": value}` (rad or m).
    #[staticmethod]
    #[pyo3(signature = (path, lock=None))]
    fn from_urdf(path: &str, lock: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut locks = Vec::new();
        if let Some(d) = lock {
            for (k, v) in d.iter() {
                let name: String = k.extract().map_err(|_| {
                    value_error(format!("a key of lock is {k}, expected a joint name"))
                })?;
                let x: f64 = v.extract().map_err(|_| {
                    value_error(format!(
                        "lock[{name:?}] is {v}, expected a number (rad or m)"
                    ))
                })?;
                locks.push((name, x));
            }
        }
        let opts = sacm_io::urdf::UrdfOptions {
            locks,
            ..Default::default()
        };
        sacm_io::urdf::load_urdf_file(path, &opts)
            .map(Self::new)
            .map_err(value_error)
    }

    /// A built-in arm: `thesis-arm` (and its parameter sets), `puma560`, ... (`sacm model list`).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        sacm_core::model::builtin::builtin(name)
            .map(Self::new)
            .map_err(value_error)
    }

    /// Loads a DH table (TOML, the format of `models/dh/puma560.toml`).
    #[staticmethod]
    fn from_dh(path: &str) -> PyResult<Self> {
        sacm_io::dh_toml::load_dh_file(path)
            .map(Self::new)
            .map_err(value_error)
    }

    /// A built-in name, a `.urdf` or a DH `.toml` path (what `sacm model show` takes).
    #[staticmethod]
    fn load(spec: &str) -> PyResult<Self> {
        sacm_io::load_model(spec, &[])
            .map(Self::new)
            .map_err(value_error)
    }

    /// The model's name (the URDF robot's, or the built-in's).
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Degrees of freedom (movable joints).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The generated kernel a single-state `rnea` / `aba` runs on this structure (e.g.
    /// `"puma560"`), or None (the generic recursions; batches always run the batched ones).
    #[getter]
    fn generated_kernel(&self) -> Option<&'static str> {
        self.model.generated_kernel()
    }

    /// The movable joints, in the order of every state vector.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// The bodies each joint moves (URDF links), in joint order.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.body.clone()).collect()
    }

    /// Every named frame (`fk` and `jacobian` take one).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The tip (end-effector) frame's name: the default of `fk` and `jacobian`.
    #[getter]
    fn tip_frame(&self) -> String {
        self.model.frames()[self.model.tip_frame()].name.clone()
    }

    /// The inertial parameters, `(10 * bodies,)`, payloads included, per body in Pinocchio's
    /// order: `m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz` (body frame, about
    /// its origin; kg, kg m, kg m^2).
    #[getter]
    fn get_parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model.parameters())
    }

    #[setter]
    fn set_parameters(&mut self, pi: &Bound<'_, PyAny>) -> PyResult<()> {
        let (v, shape) = values(pi, "parameters")?;
        let p = self.model.n_parameters();
        if shape != [p] {
            return Err(value_error(format!(
                "parameters has shape {}, expected ({p},): 10 per body",
                shape_text(&shape)
            )));
        }
        self.model.set_parameters(&v).map_err(value_error)
    }

    /// Attaches a rigid payload to `body` (default: the tip frame's body): `mass` kg, centre
    /// of mass `com` (m, body frame, default the origin), inertia about it `inertia` (3x3,
    /// kg m^2, body axes, default zero: a point mass).
    #[pyo3(signature = (name, mass, com=None, inertia=None, body=None))]
    fn attach_payload(
        &mut self,
        name: &str,
        mass: f64,
        com: Option<Vec<f64>>,
        inertia: Option<Vec<Vec<f64>>>,
        body: Option<&str>,
    ) -> PyResult<()> {
        let b = match body {
            None => self.model.frames()[self.model.tip_frame()].body,
            Some(s) => self.model.body_index(s).map_err(value_error)?,
        };
        if !(mass.is_finite() && mass > 0.0) {
            return Err(value_error(format!(
                "mass is {mass}, expected a positive number (kg)"
            )));
        }
        let c = vec3(com, "com")?;
        let mut i = nalgebra::Matrix3::zeros();
        if let Some(rows) = inertia {
            if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
                return Err(value_error(format!(
                    "inertia is {rows:?}, expected a 3x3 matrix (kg m^2)"
                )));
            }
            for (r, row) in rows.iter().enumerate() {
                for (k, x) in row.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(value_error(format!(
                            "inertia[{r}][{k}] is {x}, expected a finite number (kg m^2)"
                        )));
                    }
                    i[(r, k)] = *x;
                }
            }
        }
        let p = Payload::rigid(name, b, mass, c, i, Se3::identity());
        self.model
            .attach_payload(p)
            .map(|_| ())
            .map_err(value_error)
    }

    /// Removes the payload named `name`.
    fn detach_payload(&mut self, name: &str) -> PyResult<()> {
        self.model
            .detach_payload(name)
            .map(|_| ())
            .map_err(value_error)
    }

    /// Names of the attached payloads (`attach_payload`).
    #[getter]
    fn payloads(&self) -> Vec<String> {
        self.model
            .payloads()
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    /// Inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)`, N m (the motor armature
    /// included where the model has one; joint damping and friction are the plant's, not
    /// the rigid-body dynamics', as in Pinocchio). `q` rad (m for a prismatic joint), `qd`
    /// rad/s, `qdd` rad/s^2: one state `(n,)` each, or a batch `(N, n)` each (result
    /// `(N, n)`).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        let batched =
            |m: &Model, ws: &mut dy::BatchWs, from: usize, s: &[&[f64]; 3], o: &mut [f64]| {
                dy::rnea_batch(m, ws, s[0], s[1], s[2], o).map_err(|e| batch_error(e, from))
            };
        self.eval(
            py,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            &[n],
            || {
                |m, ws, s, o| {
                    dy::rnea(m, &mut ws.rnea, s[0], s[1], s[2], o).map_err(|e| e.to_string())
                }
            },
            Some(&batched),
        )
    }

    /// The joint-space mass matrix `M(q)`, `(n, n)` (`(N, n, n)` for a batch), kg m^2;
    /// `q` rad (m), `(n,)` or `(N, n)`.
    fn crba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        self.eval(
            py,
            &[("q", q)],
            &[n, n],
            || {
                let mut m = DMatrix::zeros(n, n);
                move |md: &Model, ws: &mut Workspace, s: &[&[f64]; 3], o: &mut [f64]| {
                    dy::crba(md, &mut ws.crba, s[0], &mut m).map_err(|e| e.to_string())?;
                    rows_into(&m, o);
                    Ok(())
                }
            },
            None,
        )
    }

    /// Forward dynamics: `qdd` (rad/s^2) for the joint torques `tau` (N m) at `q` (rad),
    /// `qd` (rad/s); `(n,)` each or `(N, n)` each.
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        let batched =
            |m: &Model, ws: &mut dy::BatchWs, from: usize, s: &[&[f64]; 3], o: &mut [f64]| {
                dy::aba_batch(m, ws, s[0], s[1], s[2], o).map_err(|e| batch_error(e, from))
            };
        self.eval(
            py,
            &[("q", q), ("qd", qd), ("tau", tau)],
            &[n],
            || {
                |m, ws, s, o| {
                    dy::aba(m, &mut ws.aba, s[0], s[1], s[2], o).map_err(|e| e.to_string())
                }
            },
            Some(&batched),
        )
    }

    /// The gravity torque `g(q)`, N m; `q` rad, `(n,)` or `(N, n)`.
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        self.eval(
            py,
            &[("q", q)],
            &[n],
            || {
                |m, ws, s, o| {
                    dy::gravity_torque(m, &mut ws.rnea, s[0], o).map_err(|e| e.to_string())
                }
            },
            None,
        )
    }

    /// `C(q, qd) qd + g(q)`, N m; `q` rad, `qd` rad/s, `(n,)` or `(N, n)` each.
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        self.eval(
            py,
            &[("q", q), ("qd", qd)],
            &[n],
            || {
                |m, ws, s, o| {
                    dy::nonlinear_effects(m, &mut ws.rnea, s[0], s[1], o).map_err(|e| e.to_string())
                }
            },
            None,
        )
    }

    /// The Coriolis matrix `C(q, qd)` with `Mdot - 2 C` skew, `(n, n)` (`(N, n, n)`),
    /// N m s/rad; `q` rad, `qd` rad/s.
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        self.eval(
            py,
            &[("q", q), ("qd", qd)],
            &[n, n],
            || {
                let mut c = DMatrix::zeros(n, n);
                move |m: &Model, ws: &mut Workspace, s: &[&[f64]; 3], o: &mut [f64]| {
                    dy::coriolis_matrix(m, &mut ws.coriolis, s[0], s[1], &mut c)
                        .map_err(|e| e.to_string())?;
                    rows_into(&c, o);
                    Ok(())
                }
            },
            None,
        )
    }

    /// The joint-torque regressor `Y(q, qd, qdd)` (`q` rad, `qd` rad/s, `qdd` rad/s^2),
    /// `(n, 10 * bodies)` (`(N, n, 10 * bodies)`): `rnea = Y @
    /// parameters` (the armature term `armature * qdd` aside).
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.dof();
        let p = self.model.n_parameters();
        // Column-major blocks from the batch, row-major per state for numpy.
        let batched =
            |m: &Model, ws: &mut dy::BatchWs, from: usize, s: &[&[f64]; 3], o: &mut [f64]| {
                let mut y = vec![0.0; o.len()];
                dy::regressor_batch(m, ws, s[0], s[1], s[2], &mut y)
                    .map_err(|e| batch_error(e, from))?;
                for (src, dst) in y.chunks(n * p).zip(o.chunks_mut(n * p)) {
                    for i in 0..n {
                        for j in 0..p {
                            dst[i * p + j] = src[i + j * n];
                        }
                    }
                }
                Ok(())
            };
        self.eval(
            py,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            &[n, p],
            || {
                let mut y = DMatrix::zeros(n, p);
                move |m: &Model, ws: &mut Workspace, s: &[&[f64]; 3], o: &mut [f64]| {
                    dy::joint_torque_regressor(m, &mut ws.regressor, s[0], s[1], s[2], &mut y)
                        .map_err(|e| e.to_string())?;
                    rows_into(&y, o);
                    Ok(())
                }
            },
            Some(&batched),
        )
    }

    /// Kinetic energy `qd^T M(q) qd / 2`, J (a float; `(N,)` for a batch); `q` rad, `qd`
    /// rad/s.
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.eval(
            py,
            &[("q", q), ("qd", qd)],
            &[],
            || {
                |m, ws, s, o| {
                    o[0] = dy::kinetic_energy(m, &mut ws.rnea, s[0], s[1])
                        .map_err(|e| e.to_string())?;
                    Ok(())
                }
            },
            None,
        )
    }

    /// Potential energy in gravity (zero at the base's height), J; `q` rad.
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.eval(
            py,
            &[("q", q)],
            &[],
            || {
                |m, ws, s, o| {
                    o[0] = dy::potential_energy(m, &mut ws.kinematics, s[0])
                        .map_err(|e| e.to_string())?;
                    Ok(())
                }
            },
            None,
        )
    }

    /// The world pose of `frame` (default: the tip frame), a 4x4 homogeneous transform (m).
    #[pyo3(signature = (q, frame=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let f = self.frame(frame)?;
        self.eval(
            py,
            &[("q", q)],
            &[4, 4],
            || {
                move |m: &Model, ws: &mut Workspace, s: &[&[f64]; 3], o: &mut [f64]| {
                    dy::forward_kinematics(m, &mut ws.kinematics, s[0])
                        .map_err(|e| e.to_string())?;
                    pose_into(&dy::frame_pose(m, &ws.kinematics, f), o);
                    Ok(())
                }
            },
            None,
        )
    }

    /// The geometric Jacobian of `frame`'s origin (default: the tip frame), `(6, n)`: rows 0-2
    /// its linear velocity, rows 3-5 its angular velocity, world axes (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED`).
    #[pyo3(signature = (q, frame=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let f = self.frame(frame)?;
        let n = self.model.dof();
        self.eval(
            py,
            &[("q", q)],
            &[6, n],
            || {
                let mut j = DMatrix::zeros(6, n);
                move |m: &Model, ws: &mut Workspace, s: &[&[f64]; 3], o: &mut [f64]| {
                    dy::forward_kinematics(m, &mut ws.kinematics, s[0])
                        .map_err(|e| e.to_string())?;
                    dy::frame_jacobian(m, &ws.kinematics, f, &mut j).map_err(|e| e.to_string())?;
                    rows_into(&j, o);
                    Ok(())
                }
            },
            None,
        )
    }

    /// The benchmark's peer (python/bench/overhead.py): ns per Rust `rnea` call on this
    /// state, the median of `passes` timed passes of `calls` calls, no Python in the loop.
    #[pyo3(signature = (q, qd, qdd, calls=10000, passes=21))]
    fn _rust_rnea_ns(
        &self,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: &Bound<'_, PyAny>,
        calls: usize,
        passes: usize,
    ) -> PyResult<f64> {
        let (q, _) = values(q, "q")?;
        let (qd, _) = values(qd, "qd")?;
        let (qdd, _) = values(qdd, "qdd")?;
        let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
        let mut tau = vec![0.0; self.model.dof()];
        let mut times = Vec::with_capacity(passes);
        for _ in 0..passes.max(1) {
            let t0 = std::time::Instant::now();
            for _ in 0..calls.max(1) {
                dy::rnea(
                    &self.model,
                    &mut ws.rnea,
                    std::hint::black_box(&q),
                    &qd,
                    &qdd,
                    &mut tau,
                )
                .map_err(value_error)?;
                std::hint::black_box(&tau);
            }
            times.push(t0.elapsed().as_secs_f64() * 1e9 / calls.max(1) as f64);
        }
        times.sort_by(f64::total_cmp);
        Ok(times[times.len() / 2])
    }

    fn __repr__(&self) -> String {
        format!(
            "sacm.Model({:?}, dof={}, joints={:?})",
            self.model.name(),
            self.model.dof(),
            self.model.joint_names()
        )
    }
}
