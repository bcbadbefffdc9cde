"""Type stubs of the extension module (the Rust core's bindings). Units: SI (rad, m, kg,
N m, s). Arrays are float64; a state is `(n,)`, a batch of states `(N, n)`."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
Array = npt.NDArray[np.float64]

__version__: str

class Model:
    """A manipulator: structure, inertial parameters, payloads; its dynamics on one state or
    a batch (the GIL released over a batch, batches of 2048 states or more on every core)."""

    @staticmethod
    def from_urdf(path: str, lock: Optional[Dict[str, float]] = None) -> "Model":
        """Loads a URDF; `lock`: joints fixed at a position (rad or m)."""
    @staticmethod
    def builtin(name: str) -> "Model":
        """`thesis-arm`, `thesis-arm-4.79`, `-4.81`, `-5.40`, `puma560`, `puma560-rigid`."""
    @staticmethod
    def from_dh(path: str) -> "Model":
        """A DH table in TOML (models/dh/puma560.toml's format)."""
    @staticmethod
    def load(spec: str) -> "Model":
        """A built-in name, a `.urdf` or a DH `.toml` path."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def generated_kernel(self) -> Optional[str]:
        """The generated kernel a single-state rnea / aba runs (None: the recursions)."""
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def body_names(self) -> List[str]:
        """The body (URDF link) each joint moves, in joint order."""
    @property
    def frame_names(self) -> List[str]: ...
    @property
    def tip_frame(self) -> str:
        """The default frame of `fk` and `jacobian`."""
    @property
    def parameters(self) -> Array:
        """`(10 * bodies,)`, Pinocchio's order per body: m, m c (3), I_xx, I_xy, I_yy, I_xz,
        I_yz, I_zz (body frame, about its origin; kg, kg m, kg m^2), payloads included."""
    @parameters.setter
    def parameters(self, pi: ArrayLike) -> None: ...
    @property
    def payloads(self) -> List[str]: ...
    def attach_payload(
        self,
        name: str,
        mass: float,
        com: Optional[Sequence[float]] = None,
        inertia: Optional[Sequence[Sequence[float]]] = None,
        body: Optional[str] = None,
    ) -> None:
        """A rigid payload on `body` (default: the tip frame's body): mass kg, centre of mass
        m (body frame), inertia about it kg m^2 (body axes; default a point mass)."""
    def detach_payload(self, name: str) -> None: ...
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Inverse dynamics, N m: `(n,)`, or `(N, n)` for a batch (batches run the batched
        recursions, four states per SIMD register)."""
    def crba(self, q: ArrayLike) -> Array:
        """Mass matrix, kg m^2: `(n, n)`, or `(N, n, n)`."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """Forward dynamics: joint accelerations for torques `tau` (N m)."""
    def gravity(self, q: ArrayLike) -> Array:
        """Gravity torque g(q), N m."""
    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """C(q, qd) qd + g(q), N m."""
    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """Coriolis matrix C(q, qd) (Mdot - 2C skew), `(n, n)`."""
    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Joint-torque regressor Y, `(n, 10 * bodies)`: rnea = Y @ parameters."""
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> Union[float, Array]:
        """J; `(N,)` for a batch."""
    def potential_energy(self, q: ArrayLike) -> Union[float, Array]:
        """J (zero at the base's height); `(N,)` for a batch."""
    def fk(self, q: ArrayLike, frame: Optional[str] = None) -> Array:
        """World pose of `frame` (default: the tip), 4x4 homogeneous (m)."""
    def jacobian(self, q: ArrayLike, frame: Optional[str] = None) -> Array:
        """`(6, n)`: linear then angular velocity of `frame`'s origin, world axes."""
    def _rust_rnea_ns(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, calls: int = ...,
                      passes: int = ...) -> float:
        """Benchmark peer: ns per Rust rnea call on this state."""

class _Controller:
    """Common methods of the controller classes. Every class also takes `guard={...}`: the
    measurement guard's settings (`enabled`, `window`, `max_speed`, `position_tolerance`,
    `velocity_noise`, `safe_rate`, `rejoin`; all derived when absent, docs/FAULTS.md)."""

    def step(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        q_d: ArrayLike,
        qd_d: ArrayLike,
        qdd_d: ArrayLike,
        tau_measured: Optional[ArrayLike] = None,
        qdd: Optional[ArrayLike] = None,
    ) -> Array:
        """One period at `t` (s, on the grid t0 + k period): measured q (rad or m), qd; the
        reference q_d, qd_d, qdd_d; `tau_measured` the torque applied over the last period
        (N m; None: the own last command); `qdd` measured accelerations. A non-finite or
        implausible measurement is not an error: the measurement guard refuses it (the last
        command held, the safe mode beyond its window; docs/FAULTS.md). Returns the torque
        (N m) to apply until the next instant, always finite."""
    def reset(self) -> None: ...
    def events(self) -> List[Dict[str, Any]]:
        """`t`, `kind`, `detail` and the typed fields of each event so far."""
    def estimate(self) -> Dict[str, Any]:
        """Parameter name to value, and `payload` (mass, com, inertia, exports) where a
        payload is estimated."""
    @property
    def config(self) -> Dict[str, Any]:
        """The configuration as built, every derived default filled in (the measurement
        guard's under `guard`)."""
    @property
    def mode(self) -> Optional[str]:
        """`"safe"` in the measurement guard's safe mode; else `"pd"` or `"adaptive"` for the
        supervisor, None for other controllers."""
    def view(self) -> Dict[str, float]:
        """The controller's recorded state (the run's controller columns)."""
    def _rust_step_ns(self, t0: float, q: Sequence[float], qd: Sequence[float],
                      q_d: Sequence[float], qd_d: Sequence[float], qdd_d: Sequence[float],
                      steps: int = ...) -> float:
        """Benchmark peer: ns per Rust step on one state."""

class Supervisor(_Controller):
    """The switching supervisor. Keywords: the scenario's [controller] keys for
    kind = "supervisor" (pd, estimator, adaptive, detection, switch_back, identification,
    start, blend, hand_back, pause_estimator, model), nested sections as dicts."""

    def __init__(self, model: Model, /, period: float = 0.001, q0: Optional[ArrayLike] = None,
                 acceleration_measured: bool = False, **config: Any) -> None: ...

class PD(_Controller):
    """PD regulator (Eq. 5.23): kp, kv, ki, integral_limit, gravity_compensation, model,
    estimator."""

    def __init__(self, model: Model, /, period: float = 0.001, q0: Optional[ArrayLike] = None,
                 acceleration_measured: bool = False, **config: Any) -> None: ...

class ComputedTorque(_Controller):
    """Computed torque (Eqs. 4.20-4.26): lambda, model, estimator."""

    def __init__(self, model: Model, /, period: float = 0.001, q0: Optional[ArrayLike] = None,
                 acceleration_measured: bool = False, **config: Any) -> None: ...

class Adaptive(_Controller):
    """Adaptive computed torque: law ("composite", "slotine-li", "craig-hsu-sastry",
    "thesis"), lambda, gamma, estimate, bounds, composite, ..."""

    def __init__(self, model: Model, /, period: float = 0.001, q0: Optional[ArrayLike] = None,
                 acceleration_measured: bool = False, **config: Any) -> None: ...

class _Estimator:
    def update(self, t: float, q: ArrayLike, qd: ArrayLike, tau: ArrayLike,
               qdd: Optional[ArrayLike] = None) -> None:
        """One sample one period after the last: q, qd and the torque applied over the
        period that just ended (N m)."""
    def estimate(self) -> Dict[str, Any]: ...
    def reset(self) -> None: ...
    @property
    def config(self) -> Dict[str, Any]: ...

class TorqueEstimator(_Estimator):
    def __init__(self, model: Model, /, period: float = 0.001, **config: Any) -> None: ...

class EnergyEstimator(_Estimator):
    def __init__(self, model: Model, /, period: float = 0.001, **config: Any) -> None: ...

class Scenario:
    """A scenario resolved as `sacm run` resolves it, for the host's own loop."""

    def __init__(self, name_or_path: str,
                 set: Optional[Union[Dict[str, Any], List[str]]] = None) -> None: ...
    @property
    def config(self) -> Dict[str, Any]: ...
    @property
    def model(self) -> Model: ...
    @property
    def period(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def q0(self) -> Array: ...
    @property
    def qd0(self) -> Array: ...
    def reference(self, t: float) -> Tuple[Array, Array, Array]:
        """(q_d, qd_d, qdd_d) at t."""
    def controller(self) -> Union[Supervisor, PD, ComputedTorque, Adaptive]:
        """A fresh controller of the scenario's kind and resolved configuration."""

def run(name_or_path: str, set: Optional[Union[Dict[str, Any], List[str]]] = None,
        out: Optional[str] = None, stream: bool = False) -> Dict[str, Any]: ...
def list_scenarios() -> List[Dict[str, Any]]: ...
def reproduce(out: Optional[str] = None, quick: bool = False) -> Dict[str, Any]: ...
def sweep_plan(path: str) -> Tuple[List[str], str, List[str]]: ...
def run_case_json(case: str, success: str) -> str: ...
def sweep_table(rows: List[str], axes: List[str]) -> bytes: ...
def sweep_local(path: str, jobs: Optional[int] = None) -> bytes: ...
def identify(
    model: str,
    log: str,
    lock: Optional[Dict[str, float]] = None,
    estimate: str = "all",
    friction: str = "viscous+coulomb",
    offsets: bool = True,
    train: float = 0.5,
    cutoff: str = "auto",
    order: int = 4,
    consistent: bool = True,
    columns: Optional[Dict[str, str]] = None,
    degrees: bool = False,
    torque_scale: float = 1.0,
    time_scale: float = 1.0,
    torque_timing: Optional[str] = None,
    out: Optional[str] = None,
) -> Dict[str, Any]: ...
def replay(
    scenario: str,
    model: str,
    log: str,
    lock: Optional[Dict[str, float]] = None,
    set: Optional[Union[Dict[str, Any], List[str]]] = None,
    reference: str = "log",
    columns: Optional[Dict[str, str]] = None,
    degrees: bool = False,
    torque_scale: float = 1.0,
    time_scale: float = 1.0,
    torque_timing: Optional[str] = None,
) -> Dict[str, Any]: ...
