//! `usde detect`: collision detection along a log. The residual of a chosen estimator (the GMO's
//! by default, as industrial arms use) is computed as `usde estimate` computes it, and core's
//! detector ([`usde_core::detect::Detector`], the one a drive runs per tick) runs over it with
//! thresholds that are static, or calibrated from a contact-free log (its extreme, or a band
//! scheduled on `|q'|` and `|tau|`), times a stated margin ([`usde_sim::detect`]).

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use usde_core::compose::Kind;
use usde_core::dynamic::DynArm;
use usde_core::estimator::Quantity;
use usde_sim::detect::{BandValues, Calibration, Contact, Found, Residual};

use crate::estimate::{open, shown, warn_if_coarse, LogSpec};
use crate::figures;
use crate::output::Staging;
use usde_cli::args::ArmArgs;

/// Where the thresholds come from.
pub enum Thresholds<'a> {
    /// Per joint (one value: every joint).
    Static(&'a [f64]),
    /// From the contact-free logs `logs` (experiments, each one file or one loop's files, each
    /// in the command's layout or its own), calibrated as one.
    Calibrated {
        logs: &'a [LogSpec],
        how: Calibration,
        margin: f64,
    },
}

/// What `usde detect` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    pub log: &'a LogSpec,
    pub columns: Option<&'a str>,
    pub layout: Option<&'a Path>,
    pub estimator: Kind,
    pub k: f64,
    pub sigma: f64,
    pub velocity_filter: Option<f64>,
    pub thresholds: Thresholds<'a>,
    pub min_duration: f64,
    pub release: f64,
    /// The estimator's start-up [s], left out of a calibration and of the detection.
    pub settle: f64,
    pub out: &'a Path,
}

fn residual(
    r: &Request,
    arm: &DynArm,
    names: &[String],
    spec: &LogSpec,
) -> Result<(Residual, usde_sim::log::Log)> {
    let files = &spec.files;
    // A log's own layout replaces the command's.
    let (columns, layout) = match &spec.layout {
        Some(own) => (None, Some(own.as_path())),
        None => (r.columns, r.layout),
    };
    let (log, config) = open(
        files,
        names,
        columns,
        layout,
        r.estimator,
        r.k,
        r.sigma,
        r.velocity_filter,
    )?;
    let residual =
        Residual::of(arm, &config, &log).map_err(|e| anyhow::anyhow!("{}: {e}", shown(files)))?;
    warn_if_coarse(&shown(files), &log.t, &config);
    Ok((residual, log))
}

#[derive(Serialize)]
struct Report<'a> {
    log: String,
    estimator: &'a str,
    k: f64,
    thresholds: String,
    margin: Option<f64>,
    calibrated_on: Option<String>,
    min_duration: f64,
    release: f64,
    settle: f64,
    band: BandJson<'a>,
    joints: &'a [String],
    rows: usize,
    seconds: f64,
    contacts: Vec<ContactJson<'a>>,
}

#[derive(Serialize)]
struct BandJson<'a> {
    base: &'a [f64],
    velocity: &'a [f64],
    torque: &'a [f64],
}

#[derive(Serialize)]
struct ContactJson<'a> {
    onset: f64,
    detected: f64,
    end: f64,
    link: usize,
    link_joint: &'a str,
    joints: Vec<&'a str>,
    peak: &'a [f64],
    external: &'a [f64],
}

/// Runs the detection and writes its files; returns a summary.
pub fn run(r: &Request) -> Result<String> {
    let (arm, names, urdf) = crate::load_arm(r.arm)?;
    let n = arm.dof();
    if r.estimator.quantity() == Quantity::Nothing {
        let residuals: Vec<&str> = Kind::ALL
            .iter()
            .filter(|k| k.quantity() != Quantity::Nothing)
            .map(|k| k.name())
            .collect();
        bail!(
            "--estimator {}: it estimates nothing a collision could show in; choose {}",
            r.estimator,
            residuals.join(", ")
        );
    }
    if !(r.settle.is_finite() && r.settle >= 0.0) {
        bail!(
            "--settle: must be finite and not negative [s], got {}",
            r.settle
        );
    }
    let (band, margin, calibrated_on, scheme) = match &r.thresholds {
        Thresholds::Static(values) => {
            let base = match values.len() {
                1 => vec![values[0]; n],
                m if m == n => values.to_vec(),
                m => bail!("--threshold: {m} values for {n} joints (give one, or one per joint)"),
            };
            (BandValues::fixed(base), None, None, "static".to_string())
        }
        Thresholds::Calibrated { logs, how, margin } => {
            let mut free = Vec::with_capacity(logs.len());
            for log in *logs {
                free.push(residual(r, &arm, &names, log)?.0);
            }
            let named: Vec<String> = logs.iter().map(LogSpec::shown).collect();
            let experiments: Vec<(&str, &Residual)> =
                named.iter().map(String::as_str).zip(&free).collect();
            let band = Residual::experiments(&experiments, r.settle)
                .and_then(|x| x.calibrate(*how, *margin, 0.0))
                .map_err(|e| anyhow::anyhow!("--calibrate: {e}"))?;
            if let Some(w) = usde_sim::detect::release_warning(*margin, r.release) {
                eprintln!("warning: --release: {w}");
            }
            let scheme = match how {
                Calibration::Extreme => "calibrated (extreme)",
                Calibration::Scheduled => "calibrated (scheduled on |q'| and |tau|)",
            };
            (
                band,
                Some(*margin),
                Some(named.join(", ")),
                scheme.to_string(),
            )
        }
    };
    let shown_log = r.log.shown();
    let (whole, log) = residual(r, &arm, &names, r.log)?;
    let x = whole.settled(r.settle);
    if x.t.is_empty() {
        bail!(
            "{shown_log}: no rows after its first {} s (--settle)",
            r.settle
        );
    }
    let found: Found = x
        .detect(&band, r.min_duration, r.release)
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    let report = Report {
        log: shown_log.clone(),
        estimator: r.estimator.name(),
        k: r.k,
        thresholds: scheme.clone(),
        margin,
        calibrated_on: calibrated_on.clone(),
        min_duration: r.min_duration,
        release: r.release,
        settle: r.settle,
        band: BandJson {
            base: &band.base,
            velocity: &band.velocity,
            torque: &band.torque,
        },
        joints: &names,
        rows: x.t.len(),
        seconds: x.t.last().copied().unwrap_or(0.0) - x.t[0],
        contacts: found
            .contacts
            .iter()
            .map(|c| contact_json(c, &names))
            .collect(),
    };

    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("events.csv", |w| {
        write!(w, "onset,detected,end,link,joints")?;
        for j in 1..=n {
            write!(w, ",peak{j}")?;
        }
        for j in 1..=n {
            write!(w, ",external{j}")?;
        }
        writeln!(w)?;
        for c in &found.contacts {
            let joints: Vec<String> = (0..n)
                .filter(|&j| c.joints[j])
                .map(|j| (j + 1).to_string())
                .collect();
            write!(
                w,
                "{},{},{},{},{}",
                c.onset,
                c.detected,
                c.end,
                c.link + 1,
                joints.join(" ")
            )?;
            for v in c.peak.iter().chain(&c.external) {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    let json = serde_json::to_string_pretty(&report).context("detect.json")?;
    staging.write_with("detect.json", |w| writeln!(w, "{json}"))?;
    let md = markdown(&report, &names);
    staging.write_with("detect.md", |w| write!(w, "{md}"))?;
    let fig = figures::detect_figure(
        format!("{} residual of {shown_log}: {scheme}", r.estimator.name()),
        &x.t,
        &x.r,
        &found.band,
        &found
            .contacts
            .iter()
            .map(|c| (c.onset, c.end))
            .collect::<Vec<_>>(),
    );
    let (svg, png) = (staging.path("detect.svg")?, staging.path("detect.png")?);
    figures::render(&fig, &svg, &png)?;
    figures::html::write_index(
        &mut staging,
        format!("usde detect: {shown_log}"),
        format!(
            "{} contacts; the {} residual against its band ({scheme}).",
            found.contacts.len(),
            r.estimator.name()
        ),
        std::slice::from_ref(&fig),
        Some(md),
        crate::log_view(urdf.as_ref(), &r.arm.arm, "the log", &log),
    )?;
    let written = staging.commit()?;
    let mut summary = format!(
        "{} contacts in {:.1} s of {shown_log} ({} residual, {scheme}); wrote {written} files to {}",
        found.contacts.len(),
        report.seconds,
        r.estimator.name(),
        r.out.display()
    );
    for c in &found.contacts {
        summary += &format!(
            "\n  {:.4} s (detected {:.4} s) to {:.4} s: on `{}` or beyond, peak {}",
            c.onset,
            c.detected,
            c.end,
            names[c.link],
            c.peak
                .iter()
                .map(|p| format!("{p:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(summary)
}

fn contact_json<'a>(c: &'a Contact, names: &'a [String]) -> ContactJson<'a> {
    ContactJson {
        onset: c.onset,
        detected: c.detected,
        end: c.end,
        link: c.link,
        link_joint: &names[c.link],
        joints: (0..names.len())
            .filter(|&j| c.joints[j])
            .map(|j| names[j].as_str())
            .collect(),
        peak: &c.peak,
        external: &c.external,
    }
}

fn markdown(r: &Report, names: &[String]) -> String {
    let mut s = format!(
        "# Collisions in {}\n\n{} residual (k = {} s), thresholds {}{}; a contact after {} s above \
         the band, ended after {} s below {} of it; the first {} s left out.\n\n",
        r.log,
        r.estimator,
        r.k,
        r.thresholds,
        match (&r.calibrated_on, r.margin) {
            (Some(log), Some(m)) => format!(" on {log}, margin {m}"),
            _ => String::new(),
        },
        r.min_duration,
        r.min_duration,
        r.release,
        r.settle
    );
    s += "| joint | base [N m] | per rad/s of q' [N m s/rad] | per N m of tau |\n|---|---|---|---|\n";
    for (j, name) in names.iter().enumerate() {
        s += &format!(
            "| {name} | {:.4} | {:.4} | {:.4} |\n",
            r.band.base[j], r.band.velocity[j], r.band.torque[j]
        );
    }
    s += &format!("\n{} contacts in {:.1} s.\n", r.contacts.len(), r.seconds);
    if !r.contacts.is_empty() {
        s += "\n| onset [s] | detected [s] | end [s] | on (or beyond) | joints | peak [N m] |\n|---|---|---|---|---|---|\n";
        for c in &r.contacts {
            s += &format!(
                "| {:.4} | {:.4} | {:.4} | {} | {} | {} |\n",
                c.onset,
                c.detected,
                c.end,
                c.link_joint,
                c.joints.join(", "),
                c.peak
                    .iter()
                    .map(|p| format!("{p:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    s
}
