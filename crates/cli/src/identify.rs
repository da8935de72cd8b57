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
use usde_sim::identify::{self, Options, Report};
use usde_sim::log::Log;
use usde_urdf::UrdfArm;

use crate::estimate::{flagged, warn};
use crate::figures;
use crate::output::Staging;
use usde_cli::args::{ArmArgs, LayoutArgs};

/// What `usde identify` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    /// Each log: one file, or several of one loop joined on time (`a.csv+b.csv`).
    pub logs: &'a [String],
    pub validate: &'a [String],
    pub layout: &'a LayoutArgs,
    pub options: Options,
    pub out: &'a Path,
}

fn files(spec: &str) -> Vec<PathBuf> {
    spec.split('+').map(|s| PathBuf::from(s.trim())).collect()
}

/// Runs the identification and writes its files; returns a summary.
pub fn run(r: &Request) -> Result<String> {
    let named = crate::load_arm(r.arm)?;
    let names = &named.names;
    let layout = crate::estimate::layout(r.layout)?;
    let read = |specs: &[String]| -> Result<Vec<(String, Log)>> {
        let mut out = Vec::new();
        for spec in specs {
            let source = crate::estimate::source(&files(spec), layout.clone())?;
            let (log, odd) = source.read(names).map_err(flagged)?;
            warn(&odd);
            out.push((source.name(), log));
        }
        Ok(out)
    };
    let training = read(r.logs)?;
    let validation = read(r.validate)?;
    let st = identify::study(&named, &training, &validation, &r.options)?;
    warn(&st.warnings);
    let urdf_path = Path::new(&r.arm.arm);
    // The written file must read back as the identified arm (else it is not written).
    let back = UrdfArm::load("identified.urdf", &st.urdf, &r.arm.chain.selection())?;
    if back.links.len() != st.identification.identified.links.len() {
        bail!("the identified URDF does not read back as the identified arm");
    }
    let (id, report, held_out) = (&st.identification, &st.report, st.held_out);
    // Written into --out, its meshes must still be found from there.
    let urdf =
        &usde_urdf::view::with_meshes_from(&st.urdf, urdf_path, &r.out.join("identified.urdf"));
    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("identified.urdf", |w| w.write_all(urdf.as_bytes()))?;
    staging.write_with("identify.json", |w| {
        serde_json::to_writer_pretty(&mut *w, report).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    staging.write_with("identify.md", |w| w.write_all(markdown(report).as_bytes()))?;
    // The training log's motion on the arm, in 3-D.
    let view = training
        .first()
        .zip(named.urdf.as_ref())
        .map(|((name, log), arm)| {
            let run = figures::view3d::Run {
                label: name,
                t: &log.t,
                q: &log.q,
            };
            figures::view3d::data(&arm.scene, urdf_path, std::slice::from_ref(&run), None)
        });
    if let Some((nominal, identified)) = &st.first {
        let title = format!(
            "torque on {} ({}), filtered by k = {} s",
            report.validation[0].log,
            if held_out { "held out" } else { "training log" },
            r.options.k
        );
        let fig = figures::identify_figure(title, names, nominal, identified);
        let (svg, png) = (
            staging.path("validation.svg")?,
            staging.path("validation.png")?,
        );
        figures::render(&fig, &svg, &png)?;
        figures::html::write_index(
            &mut staging,
            "usde identify".into(),
            format!("{}.", data_words(id.rows, names.len(), training.len())),
            std::slice::from_ref(&fig),
            Some(markdown(report)),
            view,
        )?;
    } else {
        figures::html::write_index(
            &mut staging,
            "usde identify".into(),
            format!("{}.", data_words(id.rows, names.len(), training.len())),
            &[],
            Some(markdown(report)),
            view,
        )?;
    }
    let written = staging.commit()?;
    let mut summary = format!(
        "{}; rank {} of {} estimated parameters, condition number {:.3e}; wrote {written} files to {}",
        data_words(id.rows, names.len(), training.len()),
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

/// What the fit was made of, in words: `40031 samples from 1 log (280217 regression rows, one
/// per sample and joint)`.
fn data_words(rows: usize, joints: usize, logs: usize) -> String {
    let samples = rows / joints.max(1);
    let logs = if logs == 1 {
        "1 log".to_string()
    } else {
        format!("{logs} logs")
    };
    format!("{samples} samples from {logs} ({rows} regression rows, one per sample and joint)")
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn markdown(r: &Report) -> String {
    let mut s = format!(
        "# Identification of {}\n\n{} samples ({} regression rows, one per sample and joint) \
         from {}; k = {} s; {} parameters estimated, \
         rank {} (the rest held at the URDF's values), condition number {:.3e}. Fit residual RMS \
         {:.3e} N m of a torque RMS {:.3e} N m. Consistent fit: {}.\n\n",
        r.arm,
        r.rows / r.joints.len().max(1),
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
