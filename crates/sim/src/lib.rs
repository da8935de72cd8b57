//! # usde-sim
//!
//! The simulator around `usde-core`: a rigid-body plant integrated by fixed-step RK4 with the
//! paper's friction disturbance (28)-(30) and additive disturbances; continuous execution (plant,
//! filters and observer as one ODE) and sampled-data execution (zero-order-held torque, plant
//! sub-steps, sensor models); references; the true `eps`, `d` and `H` recorded beside every
//! estimate; the metrics (`rmse_e`, `max_abs_e_late`, `rms_est_err`); scenarios as TOML data and
//! their sweeps ([`scenario`], [`sweep`]); and the log wing: a robot's recorded log read in its own
//! layout, several files of one loop joined, or a ROS 2 bag ([`log`]), the estimator run alone
//! along it with its residual ([`offline`]), collision detection and its calibration
//! ([`detect`]), the arm's model identified from its logs ([`identify`]), and one study per log
//! command that the CLI and Python share ([`study`], [`identify::study`]).
//!
//! Results ([`Trace`], [`Metrics`]) are plain data, for the CLI and for bindings alike.

pub mod detect;
pub mod disturbance;
pub mod identify;
pub mod log;
pub mod metrics;
pub mod offline;
pub mod plant;
pub mod reference;
pub mod scenario;
pub mod sensor;
pub mod simulate;
pub mod study;
pub mod sweep;
pub mod trace;
pub use usde_urdf::words;

pub use metrics::Metrics;
pub use scenario::{
    files_beside, Budget, Kind, Parameters, RunResult, RunStatus, Scenario, ScenarioError, Work,
};
pub use simulate::{SimError, Stopped};
pub use trace::Trace;

/// `count` empty columns with room for `rows` values each (`vec![Vec::with_capacity(rows);
/// count]` would not do: a clone of an empty vector has no capacity, and a long log's column
/// then grows by doubling to up to twice its size).
pub(crate) fn columns<T>(count: usize, rows: usize) -> Vec<Vec<T>> {
    (0..count).map(|_| Vec::with_capacity(rows)).collect()
}
