//! `usde.Guide`: hand guiding, the admittance closed on the tool wrench (`usde_core::guiding`).

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::dynamic::DynGuide;
use usde_core::guiding::Admittance;

use crate::arm::Arm;
use crate::{float_vec, value_error};

/// Guide(arm, q, link=None, offset=None, mass=(5.0, 0.1), damping=(50.0, 2.0),
///       dead_band=(3.0, 0.3), max_speed=(0.25, 0.5), ik_damping=(0.05, 0.1))
///
/// Hand guiding: the tool at `offset` [m] of `link` (default: the tip's origin) follows the
/// admittance M_a v' + D_a v = band(F) under the wrench F there (force then moment, world axes:
/// `Controller.wrench` with `wrench_at(link, offset, frame="world")`), translation then rotation
/// in each pair: `mass` [kg, kg m^2], `damping` [N s/m, N m s/rad], a dead band on |f| [N] and
/// |m| [N m] (set it above the estimate's noise with no push), the tool's speed held under
/// `max_speed` [m/s, rad/s] (0.25 m/s: ISO 10218-1's reduced speed). The joints follow by a
/// damped least squares at the reference pose, starting from `q`, damped per singular direction
/// of the tool's Jacobian from `epsilon` down to `lambda` at 0 (`ik_damping` = (lambda,
/// epsilon)): a singularity stops the tool with the joints' speed bounded. `step` returns the
/// joint reference a Controller tracks.
#[pyclass(module = "usde")]
pub(crate) struct Guide {
    inner: DynGuide,
}

fn pair(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let v = float_vec(name, v, 2)?;
    Ok([v[0], v[1]])
}

#[pymethods]
impl Guide {
    #[new]
    #[pyo3(signature = (arm, q, link=None, offset=None, mass=None, damping=None, dead_band=None,
        max_speed=None, ik_damping=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        arm: &Arm,
        q: Bound<'_, PyAny>,
        link: Option<String>,
        offset: Option<Bound<'_, PyAny>>,
        mass: Option<Bound<'_, PyAny>>,
        damping: Option<Bound<'_, PyAny>>,
        dead_band: Option<Bound<'_, PyAny>>,
        max_speed: Option<Bound<'_, PyAny>>,
        ik_damping: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut p = Admittance::default();
        if let Some(v) = mass {
            p.mass = pair("mass", &v)?;
        }
        if let Some(v) = damping {
            p.damping = pair("damping", &v)?;
        }
        if let Some(v) = dead_band {
            p.dead_band = pair("dead_band", &v)?;
        }
        if let Some(v) = max_speed {
            p.max_speed = pair("max_speed", &v)?;
        }
        if let Some(v) = ik_damping {
            p.ik_damping = crate::arm::damping_of(Some(&v))?;
        }
        let q = float_vec("q", &q, arm.arm.dof())?;
        let at = arm.point(link.as_deref(), offset.as_ref())?;
        let inner = DynGuide::new(&arm.arm, at, p, &q).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// One sample under `wrench` (6 values, force then moment in the world's axes, or
    /// `Controller.wrench`'s dict) held over `dt` [s]: returns `(q_d, qd_d, qdd_d)`. A wrench
    /// that is not finite stops the tool where its reference is.
    #[pyo3(signature = (wrench, dt=1e-3))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        wrench: Bound<'_, PyAny>,
        dt: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let w = match wrench.downcast::<PyDict>() {
            Ok(d) => {
                let get = |k: &str| -> PyResult<Vec<f64>> {
                    let v = d.get_item(k)?.ok_or_else(|| {
                        value_error(format!(
                            "`wrench` has no {k:?} (a dict as Controller.wrench gives)"
                        ))
                    })?;
                    float_vec(k, &v, 3)
                };
                [get("force")?, get("torque")?].concat()
            }
            Err(_) => float_vec("wrench", &wrench, 6)?,
        };
        let mut six = [0.0; 6];
        six.copy_from_slice(&w);
        self.inner.step(&six, dt).map_err(value_error)?;
        self.reference(py)
    }

    /// The joint reference after the last step: `(q_d, qd_d, qdd_d)`.
    #[allow(clippy::type_complexity)]
    fn reference<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let (q, qd, qdd) = self.inner.reference();
        Ok((
            q.to_vec().into_pyarray(py),
            qd.to_vec().into_pyarray(py),
            qdd.to_vec().into_pyarray(py),
        ))
    }

    /// Holds the pose `q` with the tool at rest.
    fn hold(&mut self, q: Bound<'_, PyAny>) -> PyResult<()> {
        let q = float_vec("q", &q, self.inner.dof())?;
        self.inner.hold(&q).map_err(value_error)
    }

    /// The commanded tool twist after the last step (linear [m/s] then angular [rad/s], world).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.twist().to_vec().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        format!(
            "Guide(mass={:?}, damping={:?}, dead_band={:?}, max_speed={:?}, ik_damping=[{}, {}])",
            p.mass, p.damping, p.dead_band, p.max_speed, p.ik_damping.lambda, p.ik_damping.epsilon
        )
    }
}
