//! An identification as a study: the logs identified, the models checked on validation logs,
//! the identified URDF written, and the report that `usde identify` writes as identify.json and
//! `usde.identify` returns.

#![allow(missing_docs)]

use serde::Serialize;
use usde_urdf::write::{with_dynamics, Dynamics};
use usde_urdf::{NamedArm, UrdfArm};

use super::{fail, identify, predict, Identification, IdentifyError, Model, Options, Prediction};
use crate::log::Log;

/// One parameter of `theta`.
#[derive(Debug, Clone, Serialize)]
pub struct Parameter {
    pub name: String,
    pub nominal: f64,
    pub least_squares: f64,
    pub identified: f64,
    pub std_error: f64,
    pub determined: f64,
    pub estimated: bool,
}

/// A parameter a base parameter absorbs, with its coefficient.
#[derive(Debug, Clone, Serialize)]
pub struct Absorbed {
    pub name: String,
    pub coefficient: f64,
}

/// A base parameter, by name.
#[derive(Debug, Clone, Serialize)]
pub struct Base {
    pub lead: String,
    pub absorbed: Vec<Absorbed>,
    pub value: f64,
    pub std_error: f64,
    /// Its share of the torque RMS.
    pub torque_share: f64,
}

/// A body's mass, nominal and identified \[kg\].
#[derive(Debug, Clone, Serialize)]
pub struct Mass {
    pub link: String,
    pub nominal: f64,
    pub identified: f64,
}

/// The torque error per joint of both models on one log [N m, RMS of the filtered torque].
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    pub log: String,
    /// Held out (false: one of the training logs).
    pub held_out: bool,
    pub rms_nominal: Vec<f64>,
    pub rms_identified: Vec<f64>,
}

/// What `usde identify` writes to identify.json (and `usde.identify` returns).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub arm: String,
    pub joints: Vec<String>,
    pub bodies: Vec<String>,
    pub logs: Vec<String>,
    pub k: f64,
    pub armature: bool,
    pub friction: bool,
    pub coulomb_velocity: f64,
    pub rows: usize,
    pub parameters_estimated: usize,
    pub rank: usize,
    pub condition: f64,
    pub residual_rms: f64,
    pub torque_rms: f64,
    pub consistent_fit: String,
    pub parameters: Vec<Parameter>,
    pub base: Vec<Base>,
    pub masses: Vec<Mass>,
    pub validation: Vec<Validation>,
}

/// An identification with everything written from it.
pub struct Study {
    pub identification: Identification,
    pub report: Report,
    /// The identified URDF: the input file with the model replaced.
    pub urdf: String,
    /// The nominal and the identified model's prediction on the first validation log.
    pub first: Option<(Prediction, Prediction)>,
    /// Whether the validation logs were held out (else the training logs were used).
    pub held_out: bool,
    /// What a reader must know before trusting the model (a consistent fit that stopped before
    /// converging): the front ends print these as warnings.
    pub warnings: Vec<String>,
}

/// Identifies `named` (a URDF arm: its file is what the identified model is written into) from
/// the `training` logs and checks both models on the `validation` logs (on the training logs if
/// there are none).
pub fn study(
    named: &NamedArm,
    training: &[(String, Log)],
    validation: &[(String, Log)],
    options: &Options,
) -> Result<Study, IdentifyError> {
    let (Some(arm), Some(source)) = (&named.urdf, &named.source) else {
        return fail("identification needs a URDF file (the paper's SCARA is models/scara.urdf)");
    };
    let (urdf_name, gravity) = (source.file.as_str(), named.gravity);
    let logs: Vec<&Log> = training.iter().map(|(_, l)| l).collect();
    let names = training
        .iter()
        .map(|l| l.0.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let id = identify(arm, gravity, &logs, options)
        .map_err(|e| IdentifyError(format!("{names}: {e}")))?;
    let (checks, held_out) = if validation.is_empty() {
        (training, false)
    } else {
        (validation, true)
    };
    let mut rows = Vec::new();
    let mut first = None;
    for (name, log) in checks {
        let at = |e: IdentifyError| IdentifyError(format!("{name}: {e}"));
        let nominal = predict(&id.nominal, gravity, log, options).map_err(at)?;
        let identified = predict(&id.identified, gravity, log, options).map_err(at)?;
        rows.push(Validation {
            log: name.clone(),
            held_out,
            rms_nominal: nominal.rms(),
            rms_identified: identified.rms(),
        });
        if first.is_none() {
            first = Some((nominal, identified));
        }
    }
    let urdf = with_dynamics(
        &source.text,
        arm,
        &Dynamics {
            links: &id.identified.links,
            damping: &id.identified.viscous,
            friction: &id.identified.coulomb,
            rotor_inertia: &id.identified.armature,
        },
    )
    .map_err(|e| {
        IdentifyError(format!(
            "{urdf_name}: cannot write the identified model: {e}"
        ))
    })?;
    let report = report(urdf_name, options, arm, &id, training, rows);
    let mut warnings = Vec::new();
    if !id.fit_converged {
        warnings.push(format!(
            "the physically consistent fit did not converge: it {}",
            id.consistent_fit
        ));
    }
    Ok(Study {
        warnings,
        identification: id,
        report,
        urdf,
        first,
        held_out,
    })
}

fn report(
    urdf_name: &str,
    options: &Options,
    arm: &UrdfArm,
    id: &Identification,
    training: &[(String, Log)],
    validation: Vec<Validation>,
) -> Report {
    let bodies: Vec<String> = arm.body_links.iter().map(|m| m[0].clone()).collect();
    let names = Model::names(&bodies, &arm.joint_names);
    let (nom, ls, cons) = (
        id.nominal.theta(),
        id.least_squares.theta(),
        id.identified.theta(),
    );
    Report {
        arm: urdf_name.to_string(),
        joints: arm.joint_names.clone(),
        bodies: bodies.clone(),
        logs: training.iter().map(|l| l.0.clone()).collect(),
        k: options.k,
        armature: options.armature,
        friction: options.friction,
        coulomb_velocity: options.coulomb_velocity,
        rows: id.rows,
        parameters_estimated: id.free.iter().filter(|f| **f).count(),
        rank: id.rank,
        condition: id.condition,
        residual_rms: id.residual_rms,
        torque_rms: id.torque_rms,
        consistent_fit: id.consistent_fit.clone(),
        parameters: (0..names.len())
            .map(|c| Parameter {
                name: names[c].clone(),
                nominal: nom[c],
                least_squares: ls[c],
                identified: cons[c],
                std_error: id.std_error[c],
                determined: id.determined[c],
                estimated: id.free[c],
            })
            .collect(),
        base: id
            .base
            .iter()
            .map(|b| Base {
                lead: names[b.lead].clone(),
                absorbed: b
                    .absorbed
                    .iter()
                    .map(|&(c, w)| Absorbed {
                        name: names[c].clone(),
                        coefficient: w,
                    })
                    .collect(),
                value: b.value,
                std_error: b.std_error,
                torque_share: b.value.abs() * b.sensitivity / id.torque_rms.max(f64::MIN_POSITIVE),
            })
            .collect(),
        masses: bodies
            .iter()
            .enumerate()
            .map(|(b, link)| Mass {
                link: link.clone(),
                nominal: id.nominal.links[b].mass,
                identified: id.identified.links[b].mass,
            })
            .collect(),
        validation,
    }
}
