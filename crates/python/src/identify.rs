//! `usde.identify`: the arm's model from its logs, as `usde identify` computes it.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use usde_sim::identify::{study, Options};
use usde_sim::log::Log;

use crate::{file_error, read_file, value_error, Error, UrdfError};

/// One log: a path, or a list of paths of one loop's files joined on time.
fn read_log(
    py: Python<'_>,
    item: &Bound<'_, PyAny>,
    names: &[String],
    layout: &usde_sim::log::Layout,
) -> PyResult<(String, Log)> {
    // A path (str or os.PathLike), or a sequence of them.
    let paths: Vec<std::path::PathBuf> = match item.extract::<std::path::PathBuf>() {
        Ok(path) => vec![path],
        Err(_) => item.extract().map_err(|_| {
            value_error("a log is a path, or a list of paths of one loop's files joined on time")
        })?,
    };
    for path in &paths {
        if let Some(e) = file_error(path) {
            return Err(e);
        }
    }
    let source =
        usde_sim::study::Source::files(&paths, layout.clone()).map_err(crate::log::raised)?;
    let (log, odd) = source.read(names).map_err(crate::log::raised)?;
    for w in &odd {
        crate::warn(py, w)?;
    }
    let shown = source.name();
    Ok((shown, log))
}

/// Identifies the arm of the URDF at `urdf` from `logs` (each a path, text or a ROS 2 bag, or a
/// list of paths of one loop's files joined on time), read in the layout `columns` or `layout`
/// as `usde.estimate` reads them, and checks the nominal and the identified model on the
/// `validate` logs (held out; the training logs when none). `k` [s] filters both sides of the
/// regression; `armature` and `friction` say whether rotor inertia and viscous + Coulomb
/// friction are identified. Returns identify.json's content as a dict ("parameters", "base",
/// "masses", "validation", "rank", "condition", ...) with "urdf": the identified URDF's text.
#[pyfunction]
#[pyo3(signature = (urdf, logs, validate=None, columns=None, layout=None, k=Options::default().k, armature=true, friction=true, coulomb_velocity=Options::default().coulomb_velocity, tip=None, root=None, lock=None, gravity=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn identify<'py>(
    py: Python<'py>,
    urdf: std::path::PathBuf,
    logs: Vec<Bound<'py, PyAny>>,
    validate: Option<Vec<Bound<'py, PyAny>>>,
    columns: Option<Bound<'py, PyAny>>,
    layout: Option<std::path::PathBuf>,
    k: f64,
    armature: bool,
    friction: bool,
    coulomb_velocity: f64,
    tip: Option<String>,
    root: Option<String>,
    lock: Option<BTreeMap<String, f64>>,
    gravity: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyDict>> {
    let g = usde_urdf::named::gravity(&gravity.unwrap_or([0.0, 0.0, -9.81]))
        .map_err(|e| value_error(format!("`gravity` {e}")))?;
    if logs.is_empty() {
        return Err(value_error("`logs`: give at least one log"));
    }
    let text = read_file(&urdf)?;
    let selection = usde_urdf::Selection {
        root,
        tip,
        lock: lock.unwrap_or_default().into_iter().collect(),
    };
    let name = urdf.display().to_string();
    let auto = usde_urdf::UrdfFriction::Auto;
    let arm = usde_urdf::NamedArm::open_text(&name, text, &selection, false, auto, g)
        .map_err(|e| UrdfError::new_err(crate::for_people(&e.to_string())))?;
    let layout = crate::log::layout(columns.as_ref(), layout)?;
    let mut training = Vec::new();
    for item in &logs {
        training.push(read_log(py, item, &arm.names, &layout)?);
    }
    let mut validation = Vec::new();
    for item in validate.iter().flatten() {
        validation.push(read_log(py, item, &arm.names, &layout)?);
    }
    let options = Options {
        k,
        armature,
        friction,
        coulomb_velocity,
    };
    let st = py
        .allow_threads(|| study(&arm, &training, &validation, &options))
        .map_err(value_error)?;
    for w in &st.warnings {
        crate::warn(py, w)?;
    }
    let json = serde_json::to_string(&st.report).map_err(|e| Error::new_err(e.to_string()))?;
    let out = py
        .import("json")?
        .call_method1("loads", (json,))?
        .downcast_into::<PyDict>()?;
    out.set_item("urdf", st.urdf)?;
    Ok(out)
}
