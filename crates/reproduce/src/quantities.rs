//! The quantities read off a run and compared with the thesis's figures.

use sacm_core::sim::metrics::Summary;
use sacm_core::sim::RunOutput;

/// What is read off a run.
#[derive(Clone, Copy)]
pub(crate) enum Q {
    /// Largest tip-path deviation after the first event, mm.
    MaxDeviation,
    /// Identification time of `link3.m` after its last change, s.
    IdTime,
    /// Steady-state error of the mass estimate, kg (absolute mean).
    SteadyError,
    /// Steady-state error of the mass estimate, % of the truth.
    RelError,
    /// Range (max - min) of the mass estimate over the last 2 s, kg.
    MassRange,
    /// 1 when the run reached its horizon bounded, else 0.
    Bounded,
    /// Tip-path error, RMS over the run, mm.
    TipRms,
    /// Detection delay of the k-th change, ms.
    Detection(usize),
    /// From the k-th change back to adaptive mode, s.
    Back(usize),
    /// Switches to PD without a change.
    FalseAlarms,
    /// Mean tip-path error over the steady-state window, mm.
    SteadyTip,
}

impl Q {
    pub(crate) fn name(self) -> String {
        match self {
            Q::MaxDeviation => "max tip-path deviation after the change".into(),
            Q::IdTime => "identification time of the mass".into(),
            Q::SteadyError => "steady-state mass error |mean|".into(),
            Q::RelError => "steady-state mass error".into(),
            Q::MassRange => "mass estimate range over the last 2 s".into(),
            Q::Bounded => "bounded to the horizon (1 yes, 0 no)".into(),
            Q::TipRms => "tip-path error RMS".into(),
            Q::Detection(k) => format!("detection delay, change {}", k + 1),
            Q::Back(k) => format!("back to adaptive after change {}", k + 1),
            Q::FalseAlarms => "false alarms".into(),
            Q::SteadyTip => "steady-state tip-path error".into(),
        }
    }
    pub(crate) fn unit(self) -> &'static str {
        match self {
            Q::MaxDeviation | Q::TipRms | Q::SteadyTip => "mm",
            Q::IdTime | Q::Back(_) => "s",
            Q::SteadyError | Q::MassRange => "kg",
            Q::RelError => "%",
            Q::Bounded | Q::FalseAlarms => "1",
            Q::Detection(_) => "ms",
        }
    }
    /// Higher is better only for "bounded".
    pub(crate) fn higher_is_better(self) -> bool {
        matches!(self, Q::Bounded)
    }
    pub(crate) fn read(self, out: &RunOutput, s: &Summary) -> Option<f64> {
        let mass = s.identification.iter().find(|i| i.unit == "kg");
        match self {
            Q::MaxDeviation => s.events.first().map(|e| e.max_deviation_mm),
            Q::IdTime => mass.and_then(|m| m.time),
            Q::SteadyError => mass.map(|m| m.steady_error_mean.abs()),
            Q::RelError => mass.map(|m| 100.0 * m.steady_error_mean.abs() / m.truth.abs()),
            Q::MassRange => {
                let name = format!("hat_{}", mass?.param);
                let t = out.tape.column("t")?;
                let h = out.tape.column(&name)?;
                let end = *t.last()?;
                let lo = t.partition_point(|&x| x < end - 2.0);
                let (a, b) = h[lo..]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    });
                Some(b - a)
            }
            Q::Bounded => Some(if out.stop.is_horizon() { 1.0 } else { 0.0 }),
            Q::TipRms => Some(s.tip_error_rms_mm),
            Q::Detection(k) => s
                .switching
                .as_ref()?
                .changes
                .get(k)?
                .detection_delay
                .map(|d| 1e3 * d),
            Q::Back(k) => s.switching.as_ref()?.changes.get(k)?.back_to_adaptive_after,
            Q::FalseAlarms => s.switching.as_ref().map(|w| w.false_alarms as f64),
            Q::SteadyTip => Some(s.steady_tip_error_mean_mm),
        }
    }
}
