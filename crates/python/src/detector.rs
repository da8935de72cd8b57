//! `usde.Detector`: the collision detector of `usde_core::detect`, one tick at a time.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::dynamic::{DynContact, DynDetector};

use crate::{floats, value_error};

/// Detector(base, velocity=None, torque=None, min_duration=0.003, release=0.8)
///
/// The collision detector `usde detect` runs, one tick at a time on a residual (the `residual`
/// of a Controller of any kind): the band `base + velocity |qd| + torque |tau|` per
/// joint (`velocity`, `torque` None: zero slopes), a contact confirmed after `min_duration` [s]
/// above it and ended after as long below `release` times it. `usde.detect(...)["band"]` is a
/// calibrated band to build it from.
#[pyclass(module = "usde")]
pub(crate) struct Detector {
    inner: DynDetector,
}

fn contact<'py>(py: Python<'py>, c: &DynContact, n: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("onset", c.onset)?;
    d.set_item("detected", c.detected)?;
    d.set_item("end", c.end)?;
    d.set_item("link", c.link)?;
    d.set_item(
        "joints",
        (0..n).map(|j| c.joints >> j & 1 == 1).collect::<Vec<_>>(),
    )?;
    d.set_item("peak", c.peak[..n].to_vec().into_pyarray(py))?;
    d.set_item("external", c.external[..n].to_vec().into_pyarray(py))?;
    d.set_item("external_at", c.external_at)?;
    Ok(d)
}

#[pymethods]
impl Detector {
    #[new]
    #[pyo3(signature = (base, velocity=None, torque=None, min_duration=0.003, release=usde_sim::detect::RELEASE))]
    fn new(
        base: Bound<'_, PyAny>,
        velocity: Option<Bound<'_, PyAny>>,
        torque: Option<Bound<'_, PyAny>>,
        min_duration: f64,
        release: f64,
    ) -> PyResult<Self> {
        let n = base
            .len()
            .map_err(|_| value_error("`base`: expected a sequence of numbers"))?;
        let base = floats("base", &base, n)?;
        let velocity = velocity.map(|v| floats("velocity", &v, n)).transpose()?;
        let torque = torque.map(|v| floats("torque", &v, n)).transpose()?;
        let inner = DynDetector::new(
            base.as_slice(),
            velocity.as_ref().map(|v| v.as_slice()),
            torque.as_ref().map(|v| v.as_slice()),
            min_duration,
            release,
        )
        .map_err(value_error)?;
        Ok(Detector { inner })
    }

    /// One tick at time `t` [s]: the residual `r`, and the velocity `qd` and torque `tau` the
    /// band is scheduled on (None: zeros). Returns {"in_contact", "started", "ended"}, with
    /// "ended" the contact that ended at this tick ({"onset", "detected", "end", "link",
    /// "joints", "peak", "external", "external_at"}) or None.
    #[pyo3(signature = (t, r, qd=None, tau=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        r: Bound<'py, PyAny>,
        qd: Option<Bound<'py, PyAny>>,
        tau: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.dof();
        let zeros = [0.0; usde_core::dof::MAX_DOF];
        let r = floats("r", &r, n)?;
        let qd = qd.map(|v| floats("qd", &v, n)).transpose()?;
        let tau = tau.map(|v| floats("tau", &v, n)).transpose()?;
        let x = self
            .inner
            .step(
                t,
                r.as_slice(),
                qd.as_ref().map_or(&zeros[..n], |v| v.as_slice()),
                tau.as_ref().map_or(&zeros[..n], |v| v.as_slice()),
            )
            .map_err(value_error)?;
        let out = PyDict::new(py);
        out.set_item("in_contact", x.in_contact)?;
        out.set_item("started", x.started)?;
        match &x.ended {
            Some(c) => out.set_item("ended", contact(py, c, n)?)?,
            None => out.set_item("ended", py.None())?,
        }
        Ok(out)
    }

    /// The contact under way, ended at the last tick (at the end of a run), or None.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let n = self.inner.dof();
        self.inner.finish().map(|c| contact(py, &c, n)).transpose()
    }

    /// Back to no contact (the parameters stay).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn __repr__(&self) -> String {
        format!("Detector(dof={})", self.inner.dof())
    }
}
