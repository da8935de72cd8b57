//! `usde dynamics`: the rigid-body terms of any URDF arm at one state, as JSON (SPEC section 6):
//! `{"M": [[..]], "C": [[..]], "g": [..], "Mdot": [[..]], "tau": [..]}`, with `C` the Christoffel
//! form and `tau` the inverse dynamics at `--qdd` (zero when absent).

use std::path::Path;

use anyhow::{bail, Result};
use nalgebra::Vector3;
use serde::Serialize;
use usde_core::model::RobotModel;
use usde_core::{Matrix, Vector};
use usde_urdf::{with_dof, UrdfArm, MAX_DOF};

#[derive(Serialize)]
struct Terms {
    #[serde(rename = "M")]
    m: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    g: Vec<f64>,
    #[serde(rename = "Mdot")]
    m_dot: Vec<Vec<f64>>,
    tau: Vec<f64>,
}

fn rows<const N: usize>(m: &Matrix<N>) -> Vec<Vec<f64>> {
    (0..N).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// Checks a flag's list: its length and that every entry is finite.
fn vector<const N: usize>(flag: &str, v: &[f64]) -> Result<Vector<N>> {
    if v.len() != N {
        bail!(
            "{flag}: needs {N} values (one per moving joint), got {}",
            v.len()
        );
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("{flag}: value {} is not finite ({})", i + 1, v[i]);
    }
    Ok(Vector::<N>::from_column_slice(v))
}

/// Computes the terms and returns them as JSON.
pub fn run(
    urdf: &Path,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
    gravity: &[f64],
) -> Result<String> {
    let arm = UrdfArm::from_file(urdf)?;
    if gravity.len() != 3 || !gravity.iter().all(|x| x.is_finite()) {
        bail!("--gravity: needs three finite values x,y,z [m/s^2]");
    }
    let g = Vector3::new(gravity[0], gravity[1], gravity[2]);
    let terms = with_dof!(arm.dof(), N => {
        let chain = arm.chain::<N>(g)?;
        let q = vector::<N>("--q", q)?;
        let qd = vector::<N>("--qd", qd)?;
        let qdd = match qdd {
            Some(a) => vector::<N>("--qdd", a)?,
            None => Vector::<N>::zeros(),
        };
        Terms {
            m: rows(&chain.mass_matrix(&q)),
            c: rows(&chain.coriolis_matrix(&q, &qd)),
            g: chain.gravity(&q).iter().copied().collect(),
            m_dot: rows(&chain.mass_matrix_dot(&q, &qd)),
            tau: chain.rnea(&q, &qd, &qdd).iter().copied().collect(),
        }
    }, bail!("{}: {} moving joints; 1 to {MAX_DOF} are supported", urdf.display(), arm.dof()));
    // JSON has no NaN or infinity (serde_json would print null): refuse rather than mislead.
    let named: [(&str, Vec<f64>); 5] = [
        ("M", terms.m.concat()),
        ("C", terms.c.concat()),
        ("g", terms.g.clone()),
        ("Mdot", terms.m_dot.concat()),
        ("tau", terms.tau.clone()),
    ];
    for (name, values) in &named {
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            bail!(
                "{}: `{name}` is not finite at these --q/--qd/--qdd (entry {i} overflowed in double precision)",
                urdf.display()
            );
        }
    }
    Ok(serde_json::to_string(&terms)?)
}
