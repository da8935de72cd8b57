//! `usde identify`: an arm's dynamic parameters from its own logs (`usde_sim::identify`: the
//! filtered momentum regression, no acceleration), written as
//!
//! * `identified.urdf`: the input file with the identified inertials, friction and rotor
//!   inertia (`usde_urdf::write`);
//! * `identify.json` and `identify.md`: every parameter (nominal, least squares, consistent,
//!   standard error, how far the data determine it), the base parameters, the masses against
//!   the nominal ones, the rank and condition number, and the torque error per joint of the
//!   nominal and the identified model on each validation log (held out, or the training logs
//!   themselves when none is given, and said so);
//! * `validation.svg`/`.png`: measured against predicted torque (both filtered alike) on the
//!   first validation log.
//!
//! All or nothing.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use nalgebra::Vector3;
use serde::Serialize;
use usde_sim::identify::{self, Identification, Model, Options, Prediction};
use usde_sim::log::Log;
use usde_urdf::write::{with_dynamics, Dynamics};
use usde_urdf::UrdfArm;

use crate::estimate::{layout_of, read_log, shown};
use crate::figures;
use crate::output::Staging;
use usde_cli::args::ArmArgs;

/// What `usde identify` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    /// Each log: one file, or several of one loop joined on time (`a.csv+b.csv`).
    pub logs: &'a [String],
    pub validate: &'a [String],
    pub columns: Option<&'a str>,
    pub layout: Option<&'a Path>,
    pub options: Options,
    pub out: &'a Path,
}

#[derive(Serialize)]
struct Parameter {
    name: String,
    nominal: f64,
    least_squares: f64,
    identified: f64,
    std_error: f64,
    determined: f64,
    estimated: bool,
}

#[derive(Serialize)]
struct Absorbed {
    name: String,
    coefficient: f64,
}

#[derive(Serialize)]
struct Base {
    lead: String,
    absorbed: Vec<Absorbed>,
    value: f64,
    std_error: f64,
    /// Its share of the torque RMS.
    torque_share: f64,
}

#[derive(Serialize)]
struct Mass {
    link: String,
    nominal: f64,
    identified: f64,
}

#[derive(Serialize)]
struct Validation {
    log: String,
    /// Held out (false: one of the training logs).
    held_out: bool,
    rms_nominal: Vec<f64>,
    rms_identified: Vec<f64>,
}

#[derive(Serialize)]
struct Report {
    arm: String,
    joints: Vec<String>,
    bodies: Vec<String>,
    logs: Vec<String>,
    k: f64,
    armature: bool,
    friction: bool,
    coulomb_velocity: f64,
    rows: usize,
    parameters_estimated: usize,
    rank: usize,
    condition: f64,
    residual_rms: f64,
    torque_rms: f64,
    consistent_fit: String,
    parameters: Vec<Parameter>,
    base: Vec<Base>,
    masses: Vec<Mass>,
    validation: Vec<Validation>,
}

fn files(spec: &str) -> Vec<PathBuf> {
    spec.split('+').map(|s| PathBuf::from(s.trim())).collect()
}

/// Runs the identification and writes its files; returns a summary.
pub fn run(r: &Request) -> Result<String> {
    if r.arm.arm == "scara" {
        bail!("--arm: identification needs a URDF file (the paper's SCARA is models/scara.urdf)");
    }
    let urdf_path = Path::new(&r.arm.arm);
    let g = &r.arm.gravity.0;
    if g.len() != 3 || !g.iter().all(|x| x.is_finite()) {
        bail!("--gravity: needs three finite values x,y,z [m/s^2]");
    }
    let gravity = Vector3::new(g[0], g[1], g[2]);
    let text = usde_urdf::read_text(urdf_path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", urdf_path.display()))?;
    let arm = UrdfArm::open_text(
        &urdf_path.display().to_string(),
        &text,
        &r.arm.chain.selection(),
        r.arm.chain.strict,
    )?;
    for w in &arm.warnings {
        eprintln!("warning: {w}");
    }
    let layout = layout_of(r.columns, r.layout)?;
    let read = |specs: &[String]| -> Result<Vec<(String, Log)>> {
        let mut out = Vec::new();
        for spec in specs {
            let parts = files(spec);
            let name = shown(&parts);
            let log = read_log(&parts, &arm.joint_names, &layout)?;
            for odd in log.timing(5) {
                eprintln!("warning: {name}: {odd}");
            }
            out.push((name, log));
        }
        Ok(out)
    };
    let training = read(r.logs)?;
    let validation = read(r.validate)?;
    let logs: Vec<&Log> = training.iter().map(|(_, l)| l).collect();
    let id = identify::identify(&arm, gravity, &logs, &r.options)
        .map_err(|e| anyhow::anyhow!("{}: {e}", shown_all(&training)))?;
    let (checks, held_out) = if validation.is_empty() {
        (&training, false)
    } else {
        (&validation, true)
    };
    let mut rows = Vec::new();
    let mut first: Option<(Prediction, Prediction)> = None;
    for (name, log) in checks {
        let nominal = identify::predict(&id.nominal, gravity, log, &r.options)
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let identified = identify::predict(&id.identified, gravity, log, &r.options)
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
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
    let report = report(urdf_path, &r.options, &arm, &id, &training, rows);
    let urdf = with_dynamics(
        &text,
        &arm,
        &Dynamics {
            links: &id.identified.links,
            damping: &id.identified.viscous,
            friction: &id.identified.coulomb,
            rotor_inertia: &id.identified.armature,
        },
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot write the identified model: {e}",
            urdf_path.display()
        )
    })?;
    // The written file must read back as the identified model (else it is not written).
    let back = UrdfArm::load("identified.urdf", &urdf, &r.arm.chain.selection())?;
    if back.links.len() != id.identified.links.len() {
        bail!("the identified URDF does not read back as the identified arm");
    }

    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("identified.urdf", |w| w.write_all(urdf.as_bytes()))?;
    staging.write_with("identify.json", |w| {
        serde_json::to_writer_pretty(&mut *w, &report).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    staging.write_with("identify.md", |w| w.write_all(markdown(&report).as_bytes()))?;
    if let Some((nominal, identified)) = &first {
        let title = format!(
            "torque on {} ({}), filtered by k = {} s",
            report.validation[0].log,
            if held_out { "held out" } else { "training log" },
            r.options.k
        );
        let fig = figures::identify_figure(title, &arm.joint_names, nominal, identified);
        let (svg, png) = (
            staging.path("validation.svg")?,
            staging.path("validation.png")?,
        );
        figures::render(&fig, &svg, &png)?;
    }
    let written = staging.commit()?;
    let mut summary = format!(
        "{} rows from {} log(s); rank {} of {} estimated parameters, condition number {:.3e}; wrote {written} files to {}",
        id.rows,
        training.len(),
        id.rank,
        report.parameters_estimated,
        id.condition,
        r.out.display()
    );
    for v in &report.validation {
        summary += &format!(
            "\n{} ({}): torque RMS per joint [N m], nominal {} -> identified {}",
            v.log,
            if v.held_out { "held out" } else { "training" },
            list(&v.rms_nominal),
            list(&v.rms_identified)
        );
    }
    if !held_out {
        summary += "\n(no --validate log: the errors are on the training logs, not held out)";
    }
    Ok(summary)
}

fn shown_all(logs: &[(String, Log)]) -> String {
    logs.iter()
        .map(|l| l.0.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn report(
    urdf_path: &Path,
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
        arm: urdf_path.display().to_string(),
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

fn markdown(r: &Report) -> String {
    let mut s = format!(
        "# Identification of {}\n\n{} regression rows from {}; k = {} s; {} parameters estimated, \
         rank {} (the rest held at the URDF's values), condition number {:.3e}. Fit residual RMS \
         {:.3e} N m of a torque RMS {:.3e} N m. Consistent fit: {}.\n\n",
        r.arm,
        r.rows,
        r.logs.join(", "),
        r.k,
        r.parameters_estimated,
        r.rank,
        r.condition,
        r.residual_rms,
        r.torque_rms,
        r.consistent_fit
    );
    s += "## Torque error per joint [N m, RMS of the filtered torque]\n\n| log | model |";
    for j in &r.joints {
        s += &format!(" {j} |");
    }
    s += "\n|---|---|";
    s += &"---:|".repeat(r.joints.len());
    s += "\n";
    for v in &r.validation {
        let tag = if v.held_out { "held out" } else { "training" };
        for (model, e) in [
            ("nominal", &v.rms_nominal),
            ("identified", &v.rms_identified),
        ] {
            s += &format!("| {} ({tag}) | {model} |", v.log);
            for x in e {
                s += &format!(" {x:.3e} |");
            }
            s += "\n";
        }
    }
    s += "\n## Masses [kg]\n\n| link | nominal | identified |\n|---|---:|---:|\n";
    for m in &r.masses {
        s += &format!("| {} | {:.4} | {:.4} |\n", m.link, m.nominal, m.identified);
    }
    s += "\n## Base parameters\n\nEach is a standard parameter plus the combination of others it \
          absorbs; the share is the part of the torque RMS it carries.\n\n\
          | base parameter | value | std. error | torque share |\n|---|---:|---:|---:|\n";
    for b in &r.base {
        let mut name = b.lead.clone();
        for a in &b.absorbed {
            name += &format!(
                " {} {:.4} {}",
                if a.coefficient < 0.0 { "-" } else { "+" },
                a.coefficient.abs(),
                a.name
            );
        }
        s += &format!(
            "| {name} | {:.6e} | {:.2e} | {:.2e} |\n",
            b.value, b.std_error, b.torque_share
        );
    }
    s += "\n## Parameters\n\n`determined`: how far the data fix it (1: alone; 0: held at the \
          nominal). Standard errors treat the filtered rows as independent, so they are a lower \
          bound.\n\n| parameter | nominal | least squares | identified | std. error | determined |\n\
          |---|---:|---:|---:|---:|---:|\n";
    for p in &r.parameters {
        if !p.estimated {
            s += &format!("| {} | {:.6e} | held | held | | |\n", p.name, p.nominal);
            continue;
        }
        s += &format!(
            "| {} | {:.6e} | {:.6e} | {:.6e} | {:.2e} | {:.3} |\n",
            p.name, p.nominal, p.least_squares, p.identified, p.std_error, p.determined
        );
    }
    s
}
