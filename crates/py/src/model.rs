//! `sacm.Model`: an arm (URDF, DH table, built-in) with its inertial parameters and payloads,
//! and its dynamics on one state or a batch of states (the GIL released over a batch).

use nalgebra::{DMatrix, Vector3};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacm_core::dynamics::{self as dy, Workspace};
use sacm_core::model::{Model, Payload};
use sacm_core::spatial::Se3;

use crate::convert::{shape_text, value_error, values};
pub use crate::eval::PARALLEL_FROM;
use crate::eval::{batch_error, rows_into};

/// A manipulator: its structure, inertial parameters and payloads, and a workspace for its
/// dynamics. Units: SI (rad, m, kg, N m, s).
#[pyclass(name = "Model", module = "sacm")]
pub struct PyModel {
    pub model: Model,
    /// One-state calls' workspace (they hold the GIL, so the lock is never contended);
    /// batches make their own.
    pub(crate) ws: std::sync::Mutex<Workspace>,
}

impl PyModel {
    pub fn new(model: Model) -> Self {
        let ws = std::sync::Mutex::new(Workspace::new(&model));
        Self { model, ws }
    }

    /// The frame named `frame`, or the tip frame.
    pub(crate) fn frame(&self, frame: Option<&str>) -> PyResult<usize> {
        match frame {
            None => Ok(self.model.tip_frame()),
            Some(f) => self.model.frame_index(f).map_err(value_error),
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
        let locks = crate::convert::locks(lock)?;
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
