//! The innovation gate (docs/FAULTS.md): a sample whose rows the estimate cannot explain is
//! refused before it reaches the estimate; a refusal that persists restarts the
//! identification; an identification restarted on a fault gives the estimate back when the
//! rows fit it again.
//!
//! Each sample's innovation `z = W theta - y` comes with its matrix `S = (a / h) I + W Gamma
//! W^T` (the least-squares update's own). With white rows of variance `sigma^2` and `Gamma`
//! the estimate's covariance over `sigma^2 h`, `z ~ N(0, sigma^2 h S)`, so `d^2 = z^T S^-1 z`
//! is `sigma^2 h` times a chi-square variable of `m` degrees of freedom. The scale `sigma^2 h`
//! is not known (model error, sensor noise and the filter all feed it), so the gate learns
//! its quiet level `L`, the mean of `d^2 / m`, and refuses a sample when
//!
//! `d^2 / m > L chi2_m(1 - alpha) / m`,
//!
//! `alpha` the stated probability that a quiet sample is refused. The level learns only from
//! samples where the estimate is confident, `tr(W Gamma W^T) <= m a / h` (the estimate's
//! share of `S` at most the noise's; with a broad prior `d^2` is small whatever the rows),
//! first over `level_time` from the start, then from every armed confident sample, a refused
//! one at the bound (a winsorised mean, so a level learnt low rises back within about
//! `level_time / (bound - 1)`; a run of refusals that ends in a restart gives back the level
//! it had, so a fault teaches it nothing). It never refuses an innovation within `relative_floor` of the
//! rows (their discretisation error).
//!
//! - An armed gate's refusal longer than `persistence` means the rows no longer fit the
//!   estimate, whatever the cause: [`Verdict::Restart`], the identification restarts.
//! - At the start and after any restart (this one, or a detected change) the gate is
//!   disarmed: the estimate may be off, and the identification's rows must reach it. It arms
//!   when the level is learnt and the samples have been confident and quiet (`d^2 / m <= L
//!   bound`) for `level_time` in a row. A non-finite innovation is refused in either state. Meanwhile it refuses only a sample whose innovation relative to
//!   its rows, `d^2 / (h |y|^2)` (`y` the rows before the model's known share is taken out),
//!   is beyond `bound` times the largest accepted since the restart at least `tau_c` ago
//!   (`correlation_time`, over blocks of `tau_c`, so from about `2 tau_c` after the restart
//!   on):
//!   the new identification's innovation decays from its largest, so such a
//!   sample is a new event (a fault, another change; the filtered rows rise smoothly, hence
//!   the comparison with a past), and a refusal longer than `tau_c` restarts the
//!   identification again (the identification is under way: nothing established is lost).
//! - Meanwhile the estimates of before the restart are held (`super::super::held`): if the
//!   rows fit one better than the current estimate by `bound` for longer than `tau_c`,
//!   the restart was a fault, not a change, and the held estimate and gain come back.

use crate::signals::ControlError;
use crate::stats::chi_square_upper_quantile;

/// The gate's configuration, fixed at construction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateConfig {
    /// Probability that a sample at the quiet level is refused (Gaussian rows), per sample.
    pub false_refusal: f64,
    /// Time constant of the quiet level's mean, s: the level is learnt over this much
    /// confident time from the start, and the gate arms after as long again of quiet
    /// confident samples (the disarmed envelope test acts from `2 correlation_time` on).
    pub level_time: f64,
    /// An armed gate's refusal lasting longer than this, s, restarts the identification.
    pub persistence: f64,
    /// The rows' correlation time `tau_c`, s: the disarmed gate's envelope compares with
    /// samples at least this old, its refusals restart after this long, and a held estimate
    /// comes back after fitting better for this long.
    pub correlation_time: f64,
    /// The rows' relative precision `eps`: a sample is never refused for an innovation
    /// within `eps |y|` (the rows' own discretisation error).
    pub relative_floor: f64,
}

impl GateConfig {
    pub(crate) fn check(&self) -> Result<(), ControlError> {
        let bad = |field: &str, value: f64, expected: &str| {
            Err(ControlError::Config {
                field: format!("gate.{field}"),
                value: value.to_string(),
                expected: expected.into(),
            })
        };
        let p = self.false_refusal;
        if !(p > 0.0 && p < 1.0) {
            return bad("false_refusal", p, "a probability in (0, 1)");
        }
        if !(self.relative_floor.is_finite() && self.relative_floor >= 0.0) {
            return bad(
                "relative_floor",
                self.relative_floor,
                "a finite number >= 0",
            );
        }
        for (field, v) in [
            ("level_time", self.level_time),
            ("persistence", self.persistence),
            ("correlation_time", self.correlation_time),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v, "a finite time > 0 s");
            }
        }
        Ok(())
    }
}

/// What the gate decided on a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Accept,
    Refuse,
    /// Refused for longer than `persistence`: the caller restarts the identification.
    Restart,
}

/// Running counts of the gate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GateCounters {
    /// Samples refused.
    pub refusals: u64,
    /// Identifications restarted by a persistent refusal.
    pub restarts: u64,
    /// Restarts undone: the rows fit the estimate of before the restart again.
    pub restores: u64,
}

/// The gate's evolving state.
#[derive(Clone, Debug)]
pub(crate) struct Gate {
    cfg: GateConfig,
    /// `chi2_m(1 - alpha) / m`.
    bound: f64,
    m: f64,
    /// The quiet level `L` (mean of `d^2 / m`).
    level: f64,
    /// Confident time learnt so far, s.
    learnt: f64,
    /// Refusing (the level learnt, no restart since, or quiet since).
    armed: bool,
    /// Time quiet in a row while disarmed after a restart, s.
    quiet_for: f64,
    /// Since the last restart: the largest accepted `d^2 / (h |y|^2)` over blocks of
    /// `correlation_time` that ended at least as long ago (`envelope`), over the block before
    /// the current one and over the current one; the current block's time.
    envelope: f64,
    last_block_max: f64,
    block_max: f64,
    block_time: f64,
    /// Blocks closed since the restart; the envelope holds at least one.
    blocks: u32,
    envelope_ready: bool,
    /// Time refused in a row, s, and the level and learnt time when that run began.
    refused_for: f64,
    level_before_run: (f64, f64),
    counters: GateCounters,
}

impl Gate {
    pub(crate) fn new(cfg: GateConfig, m: usize) -> Result<Self, ControlError> {
        cfg.check()?;
        Ok(Self {
            bound: chi_square_upper_quantile(cfg.false_refusal, m) / m.max(1) as f64,
            m: m.max(1) as f64,
            cfg,
            level: 0.0,
            learnt: 0.0,
            armed: false,
            quiet_for: 0.0,
            envelope: 0.0,
            last_block_max: 0.0,
            block_max: 0.0,
            block_time: 0.0,
            blocks: 0,
            envelope_ready: false,
            refused_for: 0.0,
            level_before_run: (0.0, 0.0),
            counters: GateCounters::default(),
        })
    }

    /// Whether `u` (a mean square per row, as `d^2 / m`) is within the quiet bound, the
    /// level or the floor `floor` (never before the level is learnt).
    pub(crate) fn quiet(&self, u: f64, floor: f64) -> bool {
        self.learnt >= self.cfg.level_time && u <= self.bound * self.level.max(floor)
    }

    /// `chi2_m(1 - alpha) / m`.
    pub(crate) fn bound(&self) -> f64 {
        self.bound
    }

    pub(crate) fn config(&self) -> &GateConfig {
        &self.cfg
    }

    /// A sample of period `h` with `d2 = z^T S^-1 z`; `confident`: `tr(W Gamma W^T) <= m a / h`;
    /// `scale`: `h |y|^2 / m`, the rows' own size in the units of `d^2 / m`.
    pub(crate) fn judge(&mut self, d2: f64, confident: bool, h: f64, scale: f64) -> Verdict {
        let u = d2 / self.m;
        let eps = self.cfg.relative_floor;
        let floor = eps * eps * scale;
        if !u.is_finite() {
            // A non-finite innovation never reaches the estimate, armed or not.
            let persistence = if self.armed {
                self.cfg.persistence
            } else {
                self.cfg.correlation_time
            };
            return self.refuse(false, h, floor, persistence);
        }
        // The innovation relative to the rows' size (scale-free: motion from rest or a
        // brisker motion grows both).
        let r = if u == 0.0 {
            0.0
        } else {
            u / scale.max(f64::MIN_POSITIVE)
        };
        if !self.armed {
            // Disarmed (from the start, and after each restart): the identification's
            // innovation decays from its largest; one beyond the bound times the largest of
            // at least `correlation_time` ago is a new event (a fault, another change). The
            // filtered rows respond smoothly, so the comparison is with a past long enough
            // for a fault's rise to show.
            self.track_envelope(h);
            // False for a NaN, which is refused.
            let within = r <= self.bound * self.envelope.max(eps * eps);
            if self.envelope_ready && !within {
                return self.refuse(false, h, floor, self.cfg.correlation_time);
            }
            self.block_max = self.block_max.max(r);
            self.refused_for = 0.0;
            if !self.learnt() && confident {
                self.learn(u, h);
            }
            // Armed once the level is learnt and the samples have been quiet for as long.
            self.quiet_for = if confident && self.quiet(u, floor) {
                self.quiet_for + h
            } else {
                0.0
            };
            self.armed = self.quiet_for >= self.cfg.level_time;
            return Verdict::Accept;
        }
        if !self.quiet(u, floor) {
            return self.refuse(confident, h, floor, self.cfg.persistence);
        }
        self.refused_for = 0.0;
        if confident {
            self.learn(u, h);
        }
        Verdict::Accept
    }

    /// Closes the current block of the envelope when it has lasted `correlation_time`.
    fn track_envelope(&mut self, h: f64) {
        self.block_time += h;
        if self.block_time >= self.cfg.correlation_time {
            // The block before this one is at least `correlation_time` old: it joins the
            // envelope.
            if self.blocks > 0 {
                self.envelope = self.envelope.max(self.last_block_max);
                self.envelope_ready = true;
            }
            self.blocks += 1;
            self.last_block_max = self.block_max;
            self.block_max = 0.0;
            self.block_time = 0.0;
        }
    }

    /// A refused sample; a confident one teaches the level at the bound (`learn`, from the
    /// floor when the level is below it); a refusal longer than `persistence` restarts, and
    /// then the level goes back to what it was before the run (a fault teaches it nothing).
    fn refuse(&mut self, learn: bool, h: f64, floor: f64, persistence: f64) -> Verdict {
        if self.refused_for == 0.0 {
            self.level_before_run = (self.level, self.learnt);
        }
        self.counters.refusals += 1;
        self.refused_for += h;
        if learn {
            self.learn(self.bound * self.level.max(floor), h);
        }
        if self.refused_for > persistence {
            self.counters.restarts += 1;
            self.refused_for = 0.0;
            (self.level, self.learnt) = self.level_before_run;
            return Verdict::Restart;
        }
        Verdict::Refuse
    }

    /// The mean of the samples learnt over the first `level_time`, then an exponential mean
    /// of that time constant.
    fn learn(&mut self, u: f64, h: f64) {
        let w = h / (self.learnt + h).min(self.cfg.level_time);
        self.level += w * (u - self.level);
        self.learnt += h;
    }

    /// A new identification: the refusal run ends; once the level is learnt the gate is
    /// disarmed until the samples are quiet again (module doc). The level is kept.
    pub(crate) fn restart(&mut self) {
        self.refused_for = 0.0;
        self.quiet_for = 0.0;
        self.clear_envelope();
        self.armed = false;
    }

    fn clear_envelope(&mut self) {
        self.envelope = 0.0;
        self.last_block_max = 0.0;
        self.block_max = 0.0;
        self.block_time = 0.0;
        self.blocks = 0;
        self.envelope_ready = false;
    }

    /// Whether the quiet level is learnt (a restart from now on holds the estimate).
    pub(crate) fn learnt(&self) -> bool {
        self.learnt >= self.cfg.level_time
    }

    /// The estimate of before the restart came back: armed at once.
    pub(crate) fn restored(&mut self) {
        self.counters.restores += 1;
        self.refused_for = 0.0;
        self.quiet_for = 0.0;
        self.armed = self.learnt >= self.cfg.level_time;
    }

    pub(crate) fn armed(&self) -> bool {
        self.armed
    }

    /// Back to the initial state (no level learnt).
    pub(crate) fn reset(&mut self) {
        self.level = 0.0;
        self.learnt = 0.0;
        self.armed = false;
        self.quiet_for = 0.0;
        self.clear_envelope();
        self.refused_for = 0.0;
        self.counters = GateCounters::default();
    }

    pub(crate) fn counters(&self) -> GateCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate() -> Gate {
        let cfg = GateConfig {
            false_refusal: 1e-3,
            level_time: 0.1,
            persistence: 0.0105,
            correlation_time: 0.0105,
            relative_floor: 0.0,
        };
        Gate::new(cfg, 3).unwrap()
    }

    #[test]
    fn learns_arms_refuses_restarts_and_rearms() {
        let mut g = gate();
        let h = 1e-3;
        // Rows of unit size (the floor is zero: relative_floor 0).
        let judge = |g: &mut Gate, d2: f64| g.judge(d2, true, h, 1.0);
        // An unconfident sample teaches nothing; the level is learnt over level_time, then
        // the gate arms after as long again of quiet samples.
        assert_eq!(g.judge(1e9, false, h, 1.0), Verdict::Accept);
        for _ in 0..250 {
            assert_eq!(judge(&mut g, 3.0), Verdict::Accept);
        }
        assert!(g.armed() && (g.level - 1.0).abs() < 1e-12);
        // chi2_3(0.999) = 16.27: d2 = 15 passes, 20 does not.
        assert_eq!(judge(&mut g, 15.0), Verdict::Accept);
        assert_eq!(judge(&mut g, 20.0), Verdict::Refuse);
        assert_eq!(judge(&mut g, 3.0), Verdict::Accept);
        // A persistent refusal (beyond 10.5 ms) restarts the identification.
        let v: Vec<_> = (0..11).map(|_| judge(&mut g, 1e3)).collect();
        assert!(v[..10].iter().all(|v| *v == Verdict::Refuse), "{v:?}");
        assert_eq!(v[10], Verdict::Restart);
        // A refused confident sample raised the level (winsorised).
        let level = g.level;
        assert!(level > 1.0);
        // Disarmed after the restart: nothing is refused while the innovation stays within
        // the bound of its largest since the restart, a jump beyond it is.
        g.restart();
        assert!(!g.armed());
        for _ in 0..30 {
            assert_eq!(judge(&mut g, 3.0), Verdict::Accept);
        }
        let v: Vec<_> = (0..11).map(|_| judge(&mut g, 1e3)).collect();
        assert!(v[..10].iter().all(|v| *v == Verdict::Refuse), "{v:?}");
        assert_eq!(v[10], Verdict::Restart);
        assert_eq!(
            g.counters(),
            GateCounters {
                refusals: 23,
                restarts: 2,
                restores: 0
            }
        );
        // Re-armed after level_time of quiet samples; the level learnt nothing meanwhile.
        g.restart();
        let mut n = 0;
        while !g.armed() && n < 200 {
            assert_eq!(judge(&mut g, 3.0), Verdict::Accept);
            n += 1;
        }
        assert!((100..=101).contains(&n), "armed after {n} samples");
        assert!((g.level - level).abs() < 1e-12 * level);
        assert_eq!(judge(&mut g, f64::NAN), Verdict::Refuse);
    }

    #[test]
    fn the_floor_keeps_innovations_within_the_rows_precision() {
        let mut g = Gate::new(
            GateConfig {
                relative_floor: 0.01,
                ..gate().cfg
            },
            3,
        )
        .unwrap();
        let h = 1e-3;
        for _ in 0..250 {
            g.judge(3e-12, true, h, 1.0);
        }
        assert!(g.armed());
        // 1e6 times the level, but within the rows' precision (1 % of unit rows): kept.
        assert_eq!(g.judge(3e-6, true, h, 1.0), Verdict::Accept);
        assert_eq!(g.judge(3e-3, true, h, 1.0), Verdict::Refuse);
    }

    #[test]
    fn bad_configurations_are_named() {
        let mut cfg = gate().cfg;
        cfg.false_refusal = 1.0;
        let e = Gate::new(cfg, 3).unwrap_err().to_string();
        assert!(e.contains("gate.false_refusal"), "{e}");
        cfg.false_refusal = 1e-3;
        cfg.persistence = f64::NAN;
        let e = Gate::new(cfg, 3).unwrap_err().to_string();
        assert!(e.contains("gate.persistence"), "{e}");
    }
}
