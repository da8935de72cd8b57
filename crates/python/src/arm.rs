//! `usde.Arm`: the paper's SCARA or a serial arm from a URDF, and its dynamics.

use std::collections::BTreeMap;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::dynamic::DynArm;

use crate::{file_error, float_vec, floats, value_error, UrdfError};

/// A robot arm: the paper's SCARA or a serial arm from a URDF.
#[pyclass(module = "usde", frozen)]
pub(crate) struct Arm {
    pub(crate) arm: DynArm,
    pub(crate) names: Vec<String>,
    /// The default runaway limits on velocity (from a URDF's `<limit velocity>`), if any.
    pub(crate) velocity_limits: Option<Vec<f64>>,
    /// Root, tip and held joints of a URDF arm.
    chain: Option<ChainUsed>,
    /// The URDF arm, whose links a point is asked at (`jacobian`, `wrench`).
    urdf: Option<usde_urdf::UrdfArm>,
}

/// The root link, the tip link and the held joints (name, value) of a URDF arm.
type ChainUsed = (String, String, Vec<(String, f64)>);

#[pymethods]
impl Arm {
    /// The paper's SCARA (eq. 26, Table I; Christoffel Coriolis matrix; no gravity).
    #[staticmethod]
    fn scara() -> Self {
        let a = usde_urdf::NamedArm::scara();
        Arm {
            arm: a.arm,
            names: a.names,
            velocity_limits: a.velocity_limits,
            chain: None,
            urdf: None,
        }
    }

    /// An arm from the URDF file `path`, with `gravity` [m/s^2] in the frame of the file's root
    /// link: the path from link `root` (default: the file's root) to link `tip` (needed when the
    /// file is a tree with several ends); every other joint is held at 0 or at `lock[joint]`
    /// (mimic joints follow their master) and its links are carried. Implausible inertias are
    /// `UserWarning`s, errors when `strict`. `friction` says whether each joint's `<dynamics
    /// damping friction>` is known friction of the model (`friction(qd)`, subtracted by the
    /// MUDE, GMO, NDO and controller (23)): "auto" (the default) takes it only from a file that
    /// `usde identify` wrote (a published URDF's damping is a simulator hint, not a
    /// measurement; a UserWarning says what was left out), "use" (or True) from any file,
    /// "ignore" (or False) never.
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, root=None, lock=None, gravity=None, strict=false, friction=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        tip: Option<String>,
        root: Option<String>,
        lock: Option<BTreeMap<String, f64>>,
        gravity: Option<Bound<'_, PyAny>>,
        strict: bool,
        friction: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let source = match friction {
            None => usde_urdf::UrdfFriction::Auto,
            Some(f) => match f.extract::<bool>() {
                Ok(true) => usde_urdf::UrdfFriction::Use,
                Ok(false) => usde_urdf::UrdfFriction::Ignore,
                Err(_) => f
                    .extract::<String>()
                    .map_err(|_| {
                        value_error("`friction`: expected \"auto\", \"use\", \"ignore\" or a bool")
                    })?
                    .parse::<usde_urdf::UrdfFriction>()
                    .map_err(value_error)?,
            },
        };
        let g = match gravity {
            None => vec![0.0, 0.0, -9.81],
            Some(g) => floats("gravity", &g, 3)?.as_slice().to_vec(),
        };
        let g = usde_urdf::named::gravity(&g).map_err(|e| value_error(format!("`gravity` {e}")))?;
        if let Some(e) = file_error(&path) {
            return Err(e);
        }
        let selection = usde_urdf::Selection {
            root,
            tip,
            lock: lock.unwrap_or_default().into_iter().collect(),
        };
        let urdf_error =
            |e: usde_urdf::UrdfError| UrdfError::new_err(crate::for_people(&e.to_string()));
        let a =
            usde_urdf::NamedArm::open(&path, &selection, strict, source, g).map_err(urdf_error)?;
        for w in a.warnings.iter().chain(&a.note) {
            crate::warn(py, &format!("{}: {w}", path.display()))?;
        }
        let chain = a
            .urdf
            .as_ref()
            .map(|u| (u.root.clone(), u.tip.clone(), u.held.clone()));
        Ok(Arm {
            arm: a.arm,
            names: a.names,
            velocity_limits: a.velocity_limits,
            chain,
            urdf: a.urdf,
        })
    }

    /// The chain used, for a URDF arm: `{"root": link, "tip": link, "held": {joint: value}}`;
    /// None for the SCARA.
    #[getter]
    fn chain<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some((root, tip, held)) = &self.chain else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("root", root)?;
        d.set_item("tip", tip)?;
        let h = PyDict::new(py);
        for (name, v) in held {
            h.set_item(name, v)?;
        }
        d.set_item("held", h)?;
        Ok(Some(d))
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// The joints' names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The inertia matrix `M(q)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let z = vec![0.0; n];
        Ok(self.terms(py, &float_vec("q", &q, n)?, &z, &z)?.0)
    }

    /// The Christoffel Coriolis matrix `C(q, qd)` (`M' - 2C` skew-symmetric).
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let (q, qd) = (float_vec("q", &q, n)?, float_vec("qd", &qd, n)?);
        Ok(self.terms(py, &q, &qd, &vec![0.0; n])?.1)
    }

    /// The time derivative `M'(q, qd)` of the inertia matrix.
    fn mass_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let (q, qd) = (float_vec("q", &q, n)?, float_vec("qd", &qd, n)?);
        let mut out = vec![0.0; n * n];
        self.arm
            .mass_matrix_dot(&q, &qd, &mut out)
            .map_err(value_error)?;
        out.into_pyarray(py).reshape([n, n]).map_err(value_error)
    }

    /// The gravity torque `G(q)`.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.arm.dof();
        let z = vec![0.0; n];
        Ok(self.terms(py, &float_vec("q", &q, n)?, &z, &z)?.2)
    }

    /// Inverse dynamics `M(q) qdd + C(q, qd) qd + G(q)` (rigid bodies and rotor inertia; add
    /// `friction(qd)` for the model's whole torque).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
        qdd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.arm.dof();
        let (q, qd, qdd) = (
            float_vec("q", &q, n)?,
            float_vec("qd", &qd, n)?,
            float_vec("qdd", &qdd, n)?,
        );
        Ok(self.terms(py, &q, &qd, &qdd)?.3)
    }

    /// The model's known joint friction `f(qd) = damping qd + friction tanh(qd / v_c)` from the
    /// URDF's `<dynamics>` (zeros without it), the torque it takes from the drive: the MUDE, GMO,
    /// NDO and controller (23) subtract it; `rnea` does not include it.
    fn friction<'py>(
        &self,
        py: Python<'py>,
        qd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.arm.dof();
        let qd = float_vec("qd", &qd, n)?;
        let mut out = vec![0.0; n];
        self.arm.friction(&qd, &mut out).map_err(value_error)?;
        Ok(out.into_pyarray(py))
    }

    /// The geometric Jacobian of a point at `q`: the origin of link `link` (default: the tip)
    /// moved by `offset` [m] in that link's frame (a tool centre point). 6 x dof, rows the
    /// point's linear velocity then the link's angular velocity in the root frame, so that a
    /// force `f` at the point and a moment `m` make the joint torque `J^T [f, m]`.
    #[pyo3(signature = (q, link=None, offset=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        link: Option<String>,
        offset: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let q = float_vec("q", &q, n)?;
        let at = self.point(link.as_deref(), offset.as_ref())?;
        let mut j = vec![0.0; 6 * n];
        self.arm
            .point_jacobian(&q, &at, &mut j)
            .map_err(value_error)?;
        j.into_pyarray(py).reshape([6, n]).map_err(value_error)
    }

    /// The wrench at a point (as `jacobian` takes it) whose joint torque is `tau_ext` (an
    /// estimator's external torque: `Controller.residual`): a damped least squares on the
    /// Jacobian's singular directions (`usde_core::wrench`; `damping` = (lambda, epsilon), by
    /// default (0.01, 0.01)), in `frame` "world" (the root's axes) or "link", less `tare`
    /// (force then torque, in that frame). A dict: `force` [N], `torque` [N m],
    /// `singular_values` (largest first; 0 for a direction the arm cannot feel there),
    /// `directions` (6 x 6, their columns) and `damped`.
    #[pyo3(signature = (q, tau_ext, link=None, offset=None, frame="world", tare=None, damping=None))]
    #[allow(clippy::too_many_arguments)]
    fn wrench<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        tau_ext: Bound<'_, PyAny>,
        link: Option<String>,
        offset: Option<Bound<'_, PyAny>>,
        frame: &str,
        tare: Option<Bound<'_, PyAny>>,
        damping: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.arm.dof();
        let (q, tau) = (float_vec("q", &q, n)?, float_vec("tau_ext", &tau_ext, n)?);
        let at = self.point(link.as_deref(), offset.as_ref())?;
        let (frame, damping) = (frame_of(frame)?, damping_of(damping.as_ref())?);
        let mut t = [0.0; 6];
        if let Some(tare) = tare {
            t.copy_from_slice(&float_vec("tare", &tare, 6)?);
        }
        let w = self
            .arm
            .wrench(&q, &at, &tau, &damping, frame, &t)
            .map_err(value_error)?;
        wrench_dict(py, &w)
    }

    fn __repr__(&self) -> String {
        format!("Arm(dof={}, joints={:?})", self.arm.dof(), self.names)
    }
}

type Terms<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

impl Arm {
    /// The body and the point in its frame for a link (default: the tip) and an offset in the
    /// link's frame.
    pub(crate) fn point(
        &self,
        link: Option<&str>,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<usde_core::dynamic::Point> {
        let offset = match offset {
            None => [0.0; 3],
            Some(o) => {
                let v = float_vec("offset", o, 3)?;
                [v[0], v[1], v[2]]
            }
        };
        let Some(urdf) = &self.urdf else {
            return Err(value_error(
                "the paper's SCARA model has no geometry: open models/scara.urdf for a point's \
                 Jacobian or a wrench",
            ));
        };
        urdf.point_at(link, offset).map_err(value_error)
    }

    fn terms<'py>(
        &self,
        py: Python<'py>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> PyResult<Terms<'py>> {
        let n = self.arm.dof();
        let (mut m, mut c, mut g, mut tau) = (
            vec![0.0; n * n],
            vec![0.0; n * n],
            vec![0.0; n],
            vec![0.0; n],
        );
        self.arm
            .dynamics(q, qd, qdd, &mut m, &mut c, &mut g, &mut tau)
            .map_err(value_error)?;
        let square = |v: Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
            v.into_pyarray(py).reshape([n, n]).map_err(value_error)
        };
        Ok((
            square(m)?,
            square(c)?,
            g.into_pyarray(py),
            tau.into_pyarray(py),
        ))
    }
}

/// "world" or "link".
pub(crate) fn frame_of(frame: &str) -> PyResult<usde_core::wrench::Frame> {
    use usde_core::wrench::Frame;
    match frame {
        "world" => Ok(Frame::World),
        "link" => Ok(Frame::Link),
        other => Err(value_error(format!(
            "`frame` {other:?}: expected \"world\" or \"link\""
        ))),
    }
}

/// `(lambda, epsilon)`, or the default.
pub(crate) fn damping_of(
    damping: Option<&Bound<'_, PyAny>>,
) -> PyResult<usde_core::wrench::Damping> {
    Ok(match damping {
        None => usde_core::wrench::Damping::default(),
        Some(d) => {
            let d = float_vec("damping", d, 2)?;
            usde_core::wrench::Damping {
                lambda: d[0],
                epsilon: d[1],
            }
        }
    })
}

/// A wrench as the bindings give it: `force`, `torque`, `singular_values`, `directions`
/// (6 x 6) and `damped`.
pub(crate) fn wrench_dict<'py>(
    py: Python<'py>,
    w: &usde_core::wrench::Wrench,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("force", w.force.as_slice().to_vec().into_pyarray(py))?;
    out.set_item("torque", w.torque.as_slice().to_vec().into_pyarray(py))?;
    out.set_item(
        "singular_values",
        w.singular_values.to_vec().into_pyarray(py),
    )?;
    let dirs: Vec<f64> = (0..6)
        .flat_map(|r| (0..6).map(move |c| (r, c)))
        .map(|(r, c)| w.directions[(r, c)])
        .collect();
    out.set_item("directions", dirs.into_pyarray(py).reshape([6, 6])?)?;
    out.set_item("damped", w.damped)?;
    Ok(out)
}
