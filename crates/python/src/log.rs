//! `usde.estimate`: the estimate of a recorded log (`usde_sim::offline`), as `usde estimate`
//! computes it: the log's samples through the real-time step, each row's torque applied until
//! the next.

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::Velocity;
use usde_core::dynamic::Config;
use usde_core::estimator::Quantity;

use crate::arm::Arm;
use crate::{read_file, value_error, LogError};

/// Estimates `eps` (kind "usde") or `d` ("mude", "gmo", "ndo") from the CSV log at `path`
/// (columns `t`, `q1..qn`, `tau1..taun` and optionally `dq1..` or `qd1..`, as `usde estimate`
/// reads them) for `arm`. `velocity_filter` [s] differentiates the positions instead of reading
/// velocities. Returns {"t": array, "estimate": array (rows x joints), "quantity": "eps_hat" or
/// "d_hat", "status": [code per row], "status_message": [message per row]}. A bad log raises
/// usde.LogError naming the line or column; a file that cannot be opened, the builtin error.
#[pyfunction]
#[pyo3(signature = (arm, path, kind, k=defaults::K, sigma=defaults::SIGMA, velocity_filter=None))]
pub(crate) fn estimate<'py>(
    py: Python<'py>,
    arm: &Arm,
    path: std::path::PathBuf,
    kind: &str,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = kind
        .parse::<Kind>()
        .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?;
    if kind.quantity() == Quantity::Nothing {
        return Err(value_error(format!(
            "`kind` = {kind:?}: it estimates nothing"
        )));
    }
    let text = read_file(&path)?;
    let name = path.display().to_string();
    let n = arm.arm.dof();
    let log = usde_sim::offline::Log::from_csv(&name, &text, n)
        .map_err(|e| LogError::new_err(e.to_string()))?;
    let velocity = match (velocity_filter, &log.qd) {
        (Some(filter), _) => Velocity::FromPosition { filter },
        (None, Some(_)) => Velocity::Measured,
        (None, None) => {
            return Err(LogError::new_err(format!(
                "{name}: the log has no velocity columns (dq1.. or qd1..): pass velocity_filter"
            )))
        }
    };
    let config = Config {
        k,
        sigma,
        velocity,
        ..Config::new(kind, n, defaults::PERIOD)
    };
    let est = usde_sim::offline::estimate(&arm.arm, &config, &log)
        .map_err(|e| LogError::new_err(e.to_string()))?;
    let rows = log.len();
    let mut flat = Vec::with_capacity(rows * n);
    for i in 0..rows {
        for j in 0..n {
            flat.push(est.estimate[j][i]);
        }
    }
    let out = PyDict::new(py);
    out.set_item("t", log.t.clone().into_pyarray(py))?;
    out.set_item(
        "estimate",
        flat.into_pyarray(py)
            .reshape([rows, n])
            .map_err(value_error)?,
    )?;
    let quantity = if kind.quantity() == Quantity::LumpedDynamics {
        "eps_hat"
    } else {
        "d_hat"
    };
    out.set_item("quantity", quantity)?;
    out.set_item(
        "status",
        est.status.iter().map(|s| s.code()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "status_message",
        est.status
            .iter()
            .map(|s| s.describe(&arm.names).to_string())
            .collect::<Vec<_>>(),
    )?;
    Ok(out)
}
