//! Detection of an abrupt change: a moving average of a non-negative residual against a
//! threshold that follows the residual's own quiet level.
//!
//! `m(t)` is the mean of the last `N = window / period` samples of the residual `r` (the
//! norm of the filtered tracking error `|edot + Lambda e|`, or the estimator's prediction
//! error). The baseline `b` is set to the mean of `r` since the detector was reset when it is
//! armed (the minimum dwell of the mode), then follows `m` with
//! time constant `baseline_time` while there is no alarm:
//! `b <- b + (h / baseline_time) (m - b)`. The alarm is `m > max(t, floor)` with the
//! threshold `t` by [`Threshold`]:
//!
//! - `Factor`: `t = factor b` (the thesis's relative threshold);
//! - `Spread { z }`: `t = b + z s`, where `s^2` is the variance of `m` about its baseline,
//!   learnt over the same samples as `b` (the window's averages once it is full; 0 when the
//!   detector is armed with a given baseline, [`ChangeDetector::arm_with`]) and then
//!   following `(m - b)^2` with the same time constant. With `z` the standard normal
//!   quantile of `1 - alpha`, a quiet `m` (mean `b`, spread `s`, near normal: an average of
//!   many samples) crosses it with probability `alpha` per window; `alpha` is the stated
//!   false-alarm rate times the window ([`z_for_false_alarm_rate`]).
//!
//! Buffers are allocated at construction; [`ChangeDetector::push`] does not allocate.

/// How the alarm threshold follows the residual's quiet level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Threshold {
    /// `factor` times the baseline.
    Factor,
    /// The baseline plus `z` times the average's quiet spread.
    Spread { z: f64 },
}

pub use crate::stats::normal_upper_quantile;

/// `z` of [`Threshold::Spread`] for `rate` false alarms per hour with a `window`-second
/// average: one window in `3600 / window` crosses, `alpha = rate window / 3600`.
pub fn z_for_false_alarm_rate(rate_per_hour: f64, window: f64) -> f64 {
    normal_upper_quantile(rate_per_hour * window / 3600.0)
}

/// Settings, fixed at construction.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectorConfig {
    /// Moving-average window, s.
    pub window: f64,
    /// Alarm when the average exceeds this many times the baseline...
    pub factor: f64,
    /// ...and this absolute floor (same unit as the residual).
    pub floor: f64,
    /// Time constant of the baseline, s.
    pub baseline_time: f64,
    /// How the threshold follows the baseline.
    pub threshold: Threshold,
}

/// Moving-average change detector (state: the window, its sum, the baseline).
#[derive(Clone, Debug)]
pub struct ChangeDetector {
    cfg: DetectorConfig,
    period: f64,
    buf: Vec<f64>,
    next: usize,
    filled: usize,
    sum: f64,
    baseline: Option<f64>,
    /// The average's variance about the baseline (`Threshold::Spread`).
    spread2: f64,
    learn_sum: f64,
    learn_n: u64,
    /// Sum and sum of squares of the full window's averages while learning.
    learn_m: (f64, f64, u64),
}

impl ChangeDetector {
    pub fn new(cfg: DetectorConfig, period: f64) -> Self {
        let n = ((cfg.window / period).round() as usize).max(1);
        Self {
            cfg,
            period,
            buf: vec![0.0; n],
            next: 0,
            filled: 0,
            sum: 0.0,
            baseline: None,
            spread2: 0.0,
            learn_sum: 0.0,
            learn_n: 0,
            learn_m: (0.0, 0.0, 0),
        }
    }
    /// Adds a sample; returns the moving average.
    pub fn push(&mut self, r: f64) -> f64 {
        if self.filled == self.buf.len() {
            self.sum -= self.buf[self.next];
        } else {
            self.filled += 1;
        }
        self.buf[self.next] = r;
        self.sum += r;
        self.next = (self.next + 1) % self.buf.len();
        if self.baseline.is_none() {
            self.learn_sum += r;
            self.learn_n += 1;
            if self.filled == self.buf.len() {
                let m = self.mean();
                self.learn_m.0 += m;
                self.learn_m.1 += m * m;
                self.learn_m.2 += 1;
            }
        }
        self.mean()
    }
    pub fn mean(&self) -> f64 {
        if self.filled == 0 {
            0.0
        } else {
            self.sum / self.filled as f64
        }
    }
    /// `max(factor b, floor)`, or `inf` before the detector is armed.
    pub fn threshold(&self) -> f64 {
        match self.baseline {
            Some(b) => match self.cfg.threshold {
                Threshold::Factor => self.cfg.factor * b,
                Threshold::Spread { z } => b + z * self.spread2.sqrt(),
            }
            .max(self.cfg.floor),
            None => f64::INFINITY,
        }
    }
    pub fn baseline(&self) -> Option<f64> {
        self.baseline
    }
    pub fn armed(&self) -> bool {
        self.baseline.is_some()
    }
    /// Arms the detector; the baseline is the mean of every sample since the last reset
    /// (the whole dwell, so one quiet or loud window does not set it).
    pub fn arm(&mut self) {
        let b = if self.learn_n > 0 {
            self.learn_sum / self.learn_n as f64
        } else {
            self.mean()
        };
        self.baseline = Some(b);
        // The averages' mean square about b (their variance plus their mean's offset).
        let (s1, s2, n) = self.learn_m;
        self.spread2 = if n > 0 {
            let n = n as f64;
            (s2 / n - 2.0 * b * s1 / n + b * b).max(0.0)
        } else {
            0.0
        };
    }
    /// One supervision step after [`ChangeDetector::push`]: `true` on alarm; without alarm
    /// the baseline follows the average.
    pub fn check(&mut self) -> bool {
        self.check_above(0.0)
    }
    /// [`ChangeDetector::check`] with the threshold at least `floor` (a floor that varies
    /// along the run).
    pub fn check_above(&mut self, floor: f64) -> bool {
        let m = self.mean();
        let thr = self.threshold().max(floor);
        if m > thr {
            return true;
        }
        if let Some(b) = &mut self.baseline {
            let a = (self.period / self.cfg.baseline_time).min(1.0);
            self.spread2 += a * ((m - *b).powi(2) - self.spread2);
            *b += a * (m - *b);
        }
        false
    }
    /// Arms the detector with a given baseline (a quiet level measured elsewhere; the
    /// spread stays what it was learnt or set).
    pub fn arm_with(&mut self, baseline: f64) {
        self.baseline = Some(baseline);
    }
    /// The average's quiet spread `s` ([`Threshold::Spread`]).
    pub fn spread(&self) -> f64 {
        self.spread2.sqrt()
    }
    /// Forgets the window and the baseline (disarmed).
    pub fn reset(&mut self) {
        self.buf.fill(0.0);
        self.next = 0;
        self.filled = 0;
        self.sum = 0.0;
        self.baseline = None;
        self.spread2 = 0.0;
        self.learn_sum = 0.0;
        self.learn_n = 0;
        self.learn_m = (0.0, 0.0, 0);
    }
    pub fn config(&self) -> &DetectorConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det() -> ChangeDetector {
        ChangeDetector::new(
            DetectorConfig {
                window: 0.01,
                factor: 4.0,
                floor: 0.1,
                baseline_time: 1.0,
                threshold: Threshold::Factor,
            },
            0.001,
        )
    }

    #[test]
    fn normal_quantiles_match_the_tables() {
        // P(Z > z): 0.5 -> 0, 0.025 -> 1.959964, 1e-3 -> 3.090232, 1e-6 -> 4.753424,
        // 1e-9 -> 5.997807, 0.9 -> -1.281552.
        for (p, z) in [
            (0.5, 0.0),
            (0.025, 1.959963984540054),
            (1e-3, 3.090232306167813),
            (1e-6, 4.753424308822899),
            (1e-9, 5.997807015007687),
            (0.9, -1.2815515655446004),
        ] {
            let got = normal_upper_quantile(p);
            assert!((got - z).abs() < 1e-6, "p {p}: {got} vs {z}");
        }
    }

    #[test]
    fn spread_threshold_alarms_at_its_stated_rate_on_gaussian_noise() {
        // The average of 10 samples of N(1, 0.5^2) noise: the windows that cross b + z s
        // are about alpha of them (alpha = 0.01 here, z = 2.326).
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut gauss = || {
            // Box-Muller.
            let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let z = normal_upper_quantile(0.01);
        let mut d = ChangeDetector::new(
            DetectorConfig {
                window: 0.01,
                factor: 4.0,
                floor: 0.0,
                baseline_time: 1e9,
                threshold: Threshold::Spread { z },
            },
            0.001,
        );
        for _ in 0..20_000 {
            d.push(1.0 + 0.5 * gauss());
        }
        d.arm();
        // The spread of a 10-sample average: 0.5 / sqrt(10).
        assert!(
            (d.spread() / (0.5 / 10f64.sqrt()) - 1.0).abs() < 0.05,
            "{}",
            d.spread()
        );
        let (mut alarms, mut windows) = (0, 0);
        for k in 0..200_000 {
            d.push(1.0 + 0.5 * gauss());
            if k % 10 == 9 {
                windows += 1;
                alarms += d.check() as usize;
            }
        }
        let rate = alarms as f64 / windows as f64;
        // Binomial(20000, 0.01): sd 0.0007; 5 sd either side.
        assert!((rate - 0.01).abs() < 0.0035, "{rate}");
    }

    #[test]
    fn moving_average_is_the_mean_of_the_last_window() {
        let mut d = det();
        for k in 0..25 {
            d.push(k as f64);
        }
        // the last ten samples: 15..=24
        assert!((d.mean() - 19.5).abs() < 1e-12);
    }

    #[test]
    fn alarm_needs_both_the_factor_and_the_floor() {
        let mut d = det();
        for _ in 0..10 {
            d.push(0.01);
        }
        d.arm();
        // 4 x baseline = 0.04 but the floor is 0.1
        for _ in 0..10 {
            d.push(0.05);
        }
        assert!(!d.check());
        for _ in 0..10 {
            d.push(0.2);
        }
        assert!(d.check());
    }

    #[test]
    fn unarmed_detector_never_alarms() {
        let mut d = det();
        for _ in 0..10 {
            d.push(1e9);
        }
        assert!(!d.check());
        assert_eq!(d.threshold(), f64::INFINITY);
    }
}
