//! Typed events: what a controller, the plant's events or the runner report, as fields a
//! program reads (never text to parse), beside a human-readable `detail`.

use super::Mode;

/// Why the supervisor switched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchReason {
    /// Adaptive -> PD: the detection signal crossed its threshold.
    ChangeDetected,
    /// PD -> adaptive: the estimate is stationary and the switch-back criterion holds.
    Converged,
    /// Adaptive -> PD: the measurement guard's safe mode ended (the arm resumes in the robust
    /// mode; not a detection).
    SafeMode,
}

impl SwitchReason {
    pub fn name(self) -> &'static str {
        match self {
            SwitchReason::ChangeDetected => "change-detected",
            SwitchReason::Converged => "converged",
            SwitchReason::SafeMode => "safe-mode",
        }
    }
}

/// A plant change the runner applied (the scenario's events).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantChange {
    /// The last body with its payload became a point mass `m` (kg) at `e` (m), misaligned by
    /// `delta` (rad).
    Payload {
        body: usize,
        m: f64,
        e: f64,
        delta: f64,
    },
    /// A payload of `mass` (kg) attached to `body`.
    Attach { body: usize, mass: f64 },
    /// A payload of `mass` (kg) detached from `body`.
    Detach { body: usize, mass: f64 },
    /// `body`'s mass drifts at `rate` kg/s until `until` s.
    MassDrift { body: usize, rate: f64, until: f64 },
    /// New friction on `joint` (every joint when `None`): N m s/rad and N m.
    Friction {
        joint: Option<usize>,
        viscous: f64,
        coulomb: f64,
    },
}

/// The typed content of an event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventData {
    /// No typed fields (the detail says it all).
    None,
    /// A mode switch of the supervisor, with the values that decided it (`NaN` where a value
    /// does not apply: the detection signal at a switch back, the criterion at a detection).
    Switch {
        from: Mode,
        to: Mode,
        reason: SwitchReason,
        /// The detection signal and its threshold (change detected).
        signal: f64,
        threshold: f64,
        /// The estimate's movement over the window against its tolerance, and the
        /// prediction error against its quiet level (converged).
        spread_ratio: f64,
        residual_ratio: f64,
        /// The switch-back criterion's name, value and limit (converged).
        criterion: &'static str,
        value: f64,
        limit: f64,
    },
    /// The identification phase after PD -> adaptive ended: the tracking gain from now on.
    IdentificationDone,
    /// The estimator's innovation gate refused its rows beyond the gate's persistence and
    /// restarted the identification (docs/FAULTS.md).
    IdentificationRestarted,
    /// The gate gave back the estimate and gain of before the last restart: the rows fit
    /// them again, so the restart was a fault, not a change (docs/FAULTS.md).
    EstimateRestored,
    /// A guard acted (`guard`: which one, e.g. `h-hat-positive-definite`).
    Guard { guard: &'static str },
    /// A plant change.
    Plant(PlantChange),
    /// The measurement guard refused a sample (the first of a run of refused samples):
    /// `reason` one of [`super::Invalid`]'s names, `joint` 0-based (`None`: the whole sample).
    SensorInvalid {
        reason: &'static str,
        joint: Option<usize>,
    },
    /// The sensors are valid again after `invalid_for` seconds of refused samples.
    SensorValid { invalid_for: f64 },
    /// The guard's safe mode was entered (`reason`: the refusal that lasted beyond the window,
    /// or `non-finite-torque`) or left (`sensors-valid`).
    SafeMode { entered: bool, reason: &'static str },
    /// A fault the runner injected started or ended (`kind`: the scenario's fault kind,
    /// `joint` 0-based, `None`: every joint).
    Fault {
        kind: &'static str,
        joint: Option<usize>,
        start: bool,
    },
    /// The run stopped before its horizon (`diverged`: the state left its bounds; else a
    /// step failed).
    Stop { diverged: bool },
}

/// Something a controller wants logged (a mode switch, a guard that acted).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerEvent {
    /// Short kind (`switch`, `tracking`, `guard`); the runner records it as
    /// `controller:<kind>`.
    pub kind: &'static str,
    /// Human-readable.
    pub detail: String,
    pub data: EventData,
}
