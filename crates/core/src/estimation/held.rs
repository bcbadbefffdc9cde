//! The estimates held at a restart while the innovation gate is disarmed (module
//! `least_squares::gate`): given back, with their gain, if the rows fit one of them for longer
//! than the rows' correlation time, either better than the current estimate by the gate's
//! bound (`chi2_m(1 - alpha) / m`, a ratio of mean squares as the gate's own test: it holds
//! whatever the rows' error level, noise, discretisation or the motion's regime), or within
//! the gate's quiet bound and no worse than the current estimate (its level or its floor:
//! the restart was a fault the current estimate was spared, and the held gain's information
//! is worth keeping).
//!
//! Two are held: the **established** estimate (the one of the last restart made while the
//! gate was armed: the estimate the data had confirmed), and the **latest** (the one of a
//! later restart made while disarmed: an identification in progress that a fault or another
//! change interrupted). A fault during tracking is undone by the first, a fault during an
//! identification by the second.

use nalgebra::DMatrix;

use super::LeastSquares;

#[derive(Clone, Debug)]
struct Slot {
    theta: Vec<f64>,
    gamma: DMatrix<f64>,
    active: bool,
    /// Time since the restart, and time the rows fitted this estimate in a row, s.
    since: f64,
    quiet_for: f64,
}

impl Slot {
    fn new(p: usize) -> Self {
        Self {
            theta: vec![0.0; p],
            gamma: DMatrix::zeros(p, p),
            active: false,
            since: 0.0,
            quiet_for: 0.0,
        }
    }

    fn hold(&mut self, theta: &[f64], gamma: &DMatrix<f64>) {
        self.theta.copy_from_slice(theta);
        self.gamma.copy_from(gamma);
        self.active = true;
        self.since = 0.0;
        self.quiet_for = 0.0;
    }

    /// Whether the rows `w`, `y` have fitted this estimate, better than the current one (whose
    /// squared residual on them is `current`) by the gate's bound, or within the gate's quiet
    /// bound and no worse than the current one, for longer than `tau_c` (the gate's
    /// correlation time), counted from `tau_c` after the restart on (the filtered rows have
    /// refilled).
    fn fitted(
        &mut self,
        w: &DMatrix<f64>,
        y: &[f64],
        h: f64,
        current: f64,
        ls: &LeastSquares,
    ) -> bool {
        let (Some(persistence), Some(bound)) = (ls.gate_correlation_time(), ls.gate_bound()) else {
            return false;
        };
        if !self.active {
            return false;
        }
        self.since += h;
        if self.since < persistence {
            return false;
        }
        let held = residual(w, y, &self.theta);
        // Better by the bound; or quiet and no worse than the current estimate (rows that
        // carry little, at rest, fit any estimate: the current one has then not moved away).
        let fits = bound * held < current
            || (held <= current && ls.gate_quiet(h * held / y.len().max(1) as f64, h));
        self.quiet_for = if fits { self.quiet_for + h } else { 0.0 };
        self.quiet_for > persistence
    }
}

/// `|W theta - y|^2` over the rows of `y`.
fn residual(w: &DMatrix<f64>, y: &[f64], theta: &[f64]) -> f64 {
    let mut sq = 0.0;
    for (i, yi) in y.iter().enumerate() {
        let mut z = -yi;
        for (k, t) in theta.iter().enumerate() {
            z += w[(i, k)] * t;
        }
        sq += z * z;
    }
    sq
}

/// The two held estimates (module doc). Preallocated; nothing allocates after `new`.
#[derive(Clone, Debug)]
pub(crate) struct HeldEstimates {
    established: Slot,
    latest: Slot,
}

impl HeldEstimates {
    pub(crate) fn new(p: usize) -> Self {
        Self {
            established: Slot::new(p),
            latest: Slot::new(p),
        }
    }

    /// At a restart: holds `theta` and `gamma` as the established estimate when the gate
    /// was `armed` (or none is held), else as the latest.
    pub(crate) fn hold(&mut self, theta: &[f64], gamma: &DMatrix<f64>, armed: bool) {
        if armed || !self.established.active {
            self.established.hold(theta, gamma);
            self.latest.active = false;
        } else {
            self.latest.hold(theta, gamma);
            // The filters restart: both count from this restart on.
            self.established.since = 0.0;
            self.established.quiet_for = 0.0;
        }
    }

    pub(crate) fn active(&self) -> bool {
        self.established.active || self.latest.active
    }

    /// Checks this sample's rows against each held estimate; when one has fitted long
    /// enough, writes it and its gain into `theta` and `ls`, lets both go and returns true.
    pub(crate) fn restore(
        &mut self,
        w: &DMatrix<f64>,
        y: &[f64],
        h: f64,
        theta: &mut [f64],
        ls: &mut LeastSquares,
    ) -> bool {
        // The current estimate's residual, once for both.
        let current = residual(w, y, theta);
        let latest = self.latest.fitted(w, y, h, current, ls);
        let established = self.established.fitted(w, y, h, current, ls);
        let slot = if latest {
            &self.latest
        } else if established {
            &self.established
        } else {
            return false;
        };
        theta.copy_from_slice(&slot.theta);
        ls.restore(&slot.gamma);
        self.release();
        true
    }

    /// The new identification is established: nothing is held any more.
    pub(crate) fn release(&mut self) {
        self.established.active = false;
        self.latest.active = false;
    }
}
