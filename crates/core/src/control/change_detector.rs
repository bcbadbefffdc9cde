//! Detection of an abrupt change: a moving average of a non-negative residual against a
//! threshold that follows the residual's own quiet level.
//!
//! `m(t)` is the mean of the last `N = window / period` samples of the residual `r` (the
//! norm of the filtered tracking error `|edot + Lambda e|`, or the estimator's prediction
//! error). The baseline `b` is set to the mean of `r` since the detector was reset when it is
//! armed (the minimum dwell of the mode), then follows `m` with
//! time constant `baseline_time` while there is no alarm:
//! `b <- b + (h / baseline_time) (m - b)`. The alarm is `m > max(factor b, floor)`.
//! Buffers are allocated at construction; [`ChangeDetector::push`] does not allocate.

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
    learn_sum: f64,
    learn_n: u64,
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
            learn_sum: 0.0,
            learn_n: 0,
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
        if self.baseline.is_none() {
            self.learn_sum += r;
            self.learn_n += 1;
        }
        self.next = (self.next + 1) % self.buf.len();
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
            Some(b) => (self.cfg.factor * b).max(self.cfg.floor),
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
        self.baseline = Some(if self.learn_n > 0 {
            self.learn_sum / self.learn_n as f64
        } else {
            self.mean()
        });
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
            *b += (self.period / self.cfg.baseline_time).min(1.0) * (m - *b);
        }
        false
    }
    /// Arms the detector with a given baseline (a quiet level measured elsewhere).
    pub fn arm_with(&mut self, baseline: f64) {
        self.baseline = Some(baseline);
    }
    /// Forgets the window and the baseline (disarmed).
    pub fn reset(&mut self) {
        self.buf.fill(0.0);
        self.next = 0;
        self.filled = 0;
        self.sum = 0.0;
        self.baseline = None;
        self.learn_sum = 0.0;
        self.learn_n = 0;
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
            },
            0.001,
        )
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
