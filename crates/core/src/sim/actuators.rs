//! Actuators: per-joint torque limits, with saturation counted.

/// Torque limits and saturation counts.
#[derive(Clone, Debug)]
pub struct Actuators {
    /// `|tau_i| <= limit_i` (N m); `None`: unlimited.
    pub limit: Option<Vec<f64>>,
    /// Control periods during which each joint was saturated.
    pub saturated_steps: Vec<u64>,
}

impl Actuators {
    pub fn new(n: usize, limit: Option<Vec<f64>>) -> Self {
        Self {
            limit,
            saturated_steps: vec![0; n],
        }
    }
    /// Applied torque from the commanded one; returns whether any joint saturated.
    pub fn apply(&mut self, cmd: &[f64], out: &mut [f64]) -> bool {
        let mut any = false;
        for i in 0..cmd.len() {
            out[i] = match &self.limit {
                Some(l) if cmd[i].abs() > l[i] => {
                    self.saturated_steps[i] += 1;
                    any = true;
                    cmd[i].clamp(-l[i], l[i])
                }
                _ => cmd[i],
            };
        }
        any
    }
}
