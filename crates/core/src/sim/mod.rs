//! The closed-loop simulator: a plant with its own true parameters, sensors, a controller in
//! the loop at its own rate with zero-order hold, actuators, disturbances, timed events, and a
//! runner that owns the loop (injected sensor and actuator faults on the way) and returns a typed stop reason with everything recorded so far.

pub mod actuators;
pub mod disturbance;
pub mod events;
pub mod fault_metrics;
pub mod faults;
pub mod friction_loss;
pub mod implicit;
pub mod integrator;
pub mod integrator_choice;
pub mod limits;
pub mod metrics;
mod metrics_acc;
pub mod plant;
pub mod replay;
pub mod runner;
pub mod sensors;
pub mod tape;
pub mod trajectory;

pub use runner::{Divergence, RunOutput, SimConfig, Simulation, StopReason};
