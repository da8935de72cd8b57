//! The `usde._usde` extension module: a thin layer over `usde_core::dynamic` (arms and the
//! real-time controller) and `usde_sim` (scenarios). It converts numpy arrays and Python values,
//! maps typed errors to Python exceptions with the CLI's one-line messages, and adds no logic.
//!
//! * `arm.rs`: `Arm` (the SCARA or a URDF arm, its dynamics);
//! * `controller.rs`: `Controller` (the hardware step);
//! * `scenario.rs`: `simulate`, `RunResult` and the sweep behind `usde.sweep`;
//! * `log.rs`: `estimate`, the estimate of a recorded log;
//! * `identify.rs`: `identify`, the arm's model from its logs;
//! * here: the exceptions and the conversions every module shares.
//!
//! Exceptions: `usde.Error` (a `ValueError`) is the base of every error about a value, with
//! `usde.UrdfError`, `usde.ScenarioError` and `usde.LogError` below it; a file that cannot be opened raises
//! the builtin its cause names (`FileNotFoundError`, `IsADirectoryError`, `PermissionError`,
//! else `OSError`).

mod arm;
mod controller;
mod detector;
mod guide;
mod identify;
mod log;
mod scenario;

use std::path::Path;

use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyFloat, PyInt, PyList, PyTuple};
use usde_core::dof::MAX_DOF;

pyo3::create_exception!(
    usde,
    Error,
    PyValueError,
    "A value usde refused: an argument, a URDF, a scenario. Its message names the value."
);
pyo3::create_exception!(usde, UrdfError, Error, "A URDF that is not a usable arm.");
pyo3::create_exception!(
    usde,
    ScenarioError,
    Error,
    "A scenario that cannot be loaded, or a run that diverged."
);
pyo3::create_exception!(
    usde,
    LogError,
    Error,
    "A recorded log that cannot be read or estimated: its message names the line or column."
);

pub(crate) use usde_sim::words::for_people;

/// A `usde.Error` with the message of `e`.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    Error::new_err(for_people(&e.to_string()))
}

/// A `UserWarning` with `text` (control bytes escaped, cut to a screen), pointing at the caller.
pub(crate) fn warn(py: Python<'_>, text: &str) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    let text = std::ffi::CString::new(for_people(text)).unwrap_or_default();
    PyErr::warn(py, &category, &text, 1)
}

/// Why `path` cannot be read, as the builtin exception its cause names, or `None` if it can be
/// opened.
pub(crate) fn file_error(path: &Path) -> Option<PyErr> {
    let shown = path.display();
    if path.is_dir() {
        return Some(PyIsADirectoryError::new_err(format!(
            "{shown}: is a folder, not a file"
        )));
    }
    let e = std::fs::File::open(path).err()?;
    let message = format!("{shown}: cannot read: {e}");
    Some(match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    })
}

/// The text of the file at `path` (at most the loaders' 16 MiB), or the exception of
/// [`file_error`].
pub(crate) fn read_file(path: &Path) -> PyResult<String> {
    if let Some(e) = file_error(path) {
        return Err(e);
    }
    usde_urdf::read_text(path)
        .map_err(|e| PyOSError::new_err(format!("{}: cannot read: {e}", path.display())))
}

/// Whether `a` is complex: a complex numpy array or scalar, or a Python `complex`.
pub(crate) fn is_complex(a: &Bound<'_, PyAny>) -> PyResult<bool> {
    if a.is_instance_of::<PyComplex>() {
        return Ok(true);
    }
    match a.getattr("dtype") {
        Ok(dtype) => Ok(dtype.getattr("kind")?.extract::<String>()? == "c"),
        Err(_) => Ok(false),
    }
}

/// Up to [`MAX_DOF`] numbers read from a 1-D numpy array of any stride (a view, a column of a
/// 2-D array, a reversed array: read where they lie) or from a sequence, held on the stack.
pub(crate) struct Floats {
    buf: [f64; MAX_DOF],
    n: usize,
}

impl Floats {
    /// The numbers.
    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.buf[..self.n]
    }
}

/// The argument `name` as `n <= MAX_DOF` real numbers: a 1-D float array of any stride, or any
/// sequence of real numbers. Complex values are refused (their imaginary part would be lost).
pub(crate) fn floats(name: &str, a: &Bound<'_, PyAny>, n: usize) -> PyResult<Floats> {
    let count = |got: usize| value_error(format!("`{name}` needs {n} entries, got {got}"));
    let mut buf = [0.0; MAX_DOF];
    // A float64 array first: it is what a loop passes every tick, and it cannot be complex (the
    // complex check's attribute lookups cost more than the tick's Rust step).
    if let Ok(arr) = a.extract::<PyReadonlyArray1<'_, f64>>() {
        if arr.len() != n || n > MAX_DOF {
            return Err(count(arr.len()));
        }
        for (b, x) in buf.iter_mut().zip(arr.as_array().iter()) {
            *b = *x;
        }
        return Ok(Floats { buf, n });
    }
    // A list or tuple has no dtype (asking raises, which costs more than the tick): its items
    // are checked one by one below.
    let sequence = a.is_instance_of::<PyList>() || a.is_instance_of::<PyTuple>();
    if !sequence && is_complex(a)? {
        return Err(value_error(format!(
            "`{name}`: complex values are not accepted (expected {n} real numbers)"
        )));
    }
    let expected = || value_error(format!("`{name}`: expected {n} numbers"));
    let items: Vec<Bound<'_, PyAny>> = a
        .try_iter()
        .map_err(|_| expected())?
        .collect::<PyResult<_>>()
        .map_err(|_| expected())?;
    if items.len() != n || n > MAX_DOF {
        return Err(count(items.len()));
    }
    for (b, x) in buf.iter_mut().zip(&items) {
        // A float (numpy's float64 is one) or an int is real; anything else is asked.
        let real = x.is_instance_of::<PyFloat>() || x.is_instance_of::<PyInt>();
        if !real && is_complex(x)? {
            return Err(value_error(format!(
                "`{name}`: complex values are not accepted (expected {n} real numbers)"
            )));
        }
        *b = x.extract::<f64>().map_err(|_| expected())?;
    }
    Ok(Floats { buf, n })
}

/// As [`floats`], as a `Vec`.
pub(crate) fn float_vec(name: &str, a: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    Ok(floats(name, a, n)?.as_slice().to_vec())
}

/// The file a URDF's `<mesh filename>` names, resolved as the 3-D view resolves it
/// (`package://` under a folder named after the package above the URDF or on
/// `ROS_PACKAGE_PATH`, `file://`, or relative to the URDF's folder); None if no such file exists.
/// For `usde.mujoco`.
#[pyfunction]
fn _resolve_mesh(urdf: std::path::PathBuf, filename: &str) -> Option<std::path::PathBuf> {
    usde_urdf::view::resolve_mesh(&urdf, filename)
}

#[pymodule]
fn _usde(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arm::Arm>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<detector::Detector>()?;
    m.add_class::<guide::Guide>()?;
    m.add_class::<scenario::RunResult>()?;
    m.add_function(wrap_pyfunction!(scenario::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::_sweep, m)?)?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("UrdfError", m.py().get_type::<UrdfError>())?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("LogError", m.py().get_type::<LogError>())?;
    m.add_function(wrap_pyfunction!(log::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(log::detect, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(_resolve_mesh, m)?)?;
    let kinds: Vec<&str> = usde_core::compose::Kind::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    m.add("KINDS", pyo3::types::PyTuple::new(m.py(), kinds)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
