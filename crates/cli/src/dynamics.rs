//! `usde dynamics`: the rigid-body terms of any URDF arm at one state, as JSON (its fields are stable: they may grow, not change):
//! `{"joints": [..], "chain": {"root", "tip", "held"}, "M": [[..]], "C": [[..]], "g": [..],
//! "Mdot": [[..]], "tau": [..]}`, with `C` the Christoffel form and `tau` the inverse dynamics at
//! `--qdd` (zero when absent), each body's standard `parameters` and the regressors `Y`, `Y_p`,
//! `Y_H` (the momentum regressor, `Y_H pi = M q'`) at the state; `held` maps every joint off the arm to the value it is held at.

use std::path::Path;

use anyhow::{bail, Result};
use serde::Serialize;
use usde_core::model::{RobotModel, BODY_PARAMETERS};
use usde_core::{Matrix, Vector};
use usde_urdf::{with_dof, Selection, UrdfArm, MAX_DOF};

/// The state the terms are asked at, as the flags gave it.
pub struct State {
    /// `--q`.
    pub q: Vec<f64>,
    /// `--qd`, zero when absent.
    pub qd: Option<Vec<f64>>,
    /// `--qdd`, zero when absent.
    pub qdd: Option<Vec<f64>>,
    /// `--gravity`.
    pub gravity: Vec<f64>,
}

/// The chain that was used.
#[derive(Serialize)]
struct ChainUsed {
    root: String,
    tip: String,
    held: serde_json::Map<String, serde_json::Value>,
}

#[derive(Serialize)]
struct Terms {
    joints: Vec<String>,
    chain: ChainUsed,
    #[serde(rename = "M")]
    m: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    g: Vec<f64>,
    #[serde(rename = "Mdot")]
    m_dot: Vec<Vec<f64>>,
    tau: Vec<f64>,
    /// Each body's ten standard parameters, root to tip, in Pinocchio's order (`m`, `m c`, the
    /// inertia about the body frame's origin: xx, xy, yy, xz, yz, zz).
    parameters: Vec<f64>,
    /// The regressors at the state, each `n x 10 n`: `Y pi = tau`, `Y_p pi = M q'`,
    /// `Y_H pi = g - C^T q'`.
    #[serde(rename = "Y")]
    y: Vec<Vec<f64>>,
    #[serde(rename = "Y_p")]
    y_p: Vec<Vec<f64>>,
    #[serde(rename = "Y_H")]
    y_h: Vec<Vec<f64>>,
}

/// A regressor's columns as rows of an `N x 10 N` matrix.
fn regressor_rows<const N: usize>(y: &[[Vector<N>; BODY_PARAMETERS]; N]) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| y.iter().flatten().map(|column| column[i]).collect())
        .collect()
}

fn rows<const N: usize>(m: &Matrix<N>) -> Vec<Vec<f64>> {
    (0..N).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// Checks a flag's list: its length (one per joint in `names`) and that every entry is finite.
fn vector<const N: usize>(flag: &str, v: &[f64], names: &[String]) -> Result<Vector<N>> {
    if v.len() != N {
        bail!(
            "{flag}: needs {N} values, one per arm joint ({}), got {}",
            names.join(", "),
            v.len()
        );
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!(
            "{flag}: value {} ({}) is not finite ({})",
            i + 1,
            names[i],
            v[i]
        );
    }
    Ok(Vector::<N>::from_column_slice(v))
}

/// Computes the terms of the URDF file `urdf` and returns them as JSON, with the loader's
/// warnings (refused instead if `strict`).
pub fn run(
    urdf: &Path,
    selection: &Selection,
    strict: bool,
    state: &State,
) -> Result<(String, Vec<String>)> {
    let text = usde_urdf::read_text(urdf)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", urdf.display()))?;
    run_text(&urdf.display().to_string(), &text, selection, strict, state)
}

/// As [`run`], on URDF text; `file` names it in errors.
pub fn run_text(
    file: &str,
    text: &str,
    selection: &Selection,
    strict: bool,
    state: &State,
) -> Result<(String, Vec<String>)> {
    let arm = UrdfArm::open_text(file, text, selection, strict)?;
    let g =
        usde_urdf::named::gravity(&state.gravity).map_err(|e| anyhow::anyhow!("--gravity: {e}"))?;
    let chain_used = ChainUsed {
        root: arm.root.clone(),
        tip: arm.tip.clone(),
        held: arm
            .held
            .iter()
            .map(|(name, v)| (name.clone(), serde_json::json!(v)))
            .collect(),
    };
    let terms = with_dof!(arm.dof(), N => {
        let chain = arm.chain::<N>(g)?;
        let q = vector::<N>("--q", &state.q, &arm.joint_names)?;
        let or_zero = |flag: &str, v: &Option<Vec<f64>>| match v {
            Some(v) => vector::<N>(flag, v, &arm.joint_names),
            None => Ok(Vector::<N>::zeros()),
        };
        let qd = or_zero("--qd", &state.qd)?;
        let qdd = or_zero("--qdd", &state.qdd)?;
        let y = chain.regressors(&q, &qd, Some(&qdd));
        Terms {
            joints: arm.joint_names.clone(),
            chain: chain_used,
            m: rows(&chain.mass_matrix(&q)),
            c: rows(&chain.coriolis_matrix(&q, &qd)),
            g: chain.gravity(&q).iter().copied().collect(),
            m_dot: rows(&chain.mass_matrix_dot(&q, &qd)),
            tau: chain.rnea(&q, &qd, &qdd).iter().copied().collect(),
            parameters: chain.parameters().concat(),
            y: regressor_rows(&y.torque),
            y_p: regressor_rows(&y.momentum),
            y_h: regressor_rows(&y.bias),
        }
    }, bail!("{file}: {} moving joints; 1 to {MAX_DOF} are supported", arm.dof()));
    // JSON has no NaN or infinity (serde_json would print null): refuse rather than mislead.
    let named: [(&str, Vec<f64>); 9] = [
        ("M", terms.m.concat()),
        ("C", terms.c.concat()),
        ("g", terms.g.clone()),
        ("Mdot", terms.m_dot.concat()),
        ("tau", terms.tau.clone()),
        ("parameters", terms.parameters.clone()),
        ("Y", terms.y.concat()),
        ("Y_p", terms.y_p.concat()),
        ("Y_H", terms.y_h.concat()),
    ];
    for (name, values) in &named {
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            bail!(
                "{file}: `{name}` is not finite at these --q/--qd/--qdd (entry {i} overflowed in double precision)"
            );
        }
    }
    Ok((serde_json::to_string(&terms)?, arm.warnings))
}
