//! `usde detect`: collision detection along a log. The residual of a chosen estimator (the GMO's
//! by default, as industrial arms use) is computed as `usde estimate` computes it, and core's
//! detector ([`usde_core::detect::Detector`], the one a drive runs per tick) runs over it with
//! thresholds that are static, or calibrated from a contact-free log (its extreme, or a band
//! scheduled on `|q'|` and `|tau|`), times a stated margin ([`usde_sim::detect`]).

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;
use usde_sim::detect::Contact;
use usde_sim::study::{self, Detection, Source};
use usde_sim::words::number;

use crate::estimate::{flagged, layout_of, warn, LogSpec};
use crate::figures;
use crate::output::Staging;
use usde_cli::args::{ArmArgs, LayoutArgs};

/// Where the thresholds come from.
pub enum Thresholds<'a> {
    /// Per joint (one value: every joint).
    Static(&'a [f64]),
    /// From the contact-free logs `logs` (experiments, each one file or one loop's files, each
    /// in the command's layout or its own), calibrated as one.
    Calibrated {
        logs: &'a [LogSpec],
        scheduled: bool,
        margin: f64,
    },
}

/// What `usde detect` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    pub log: &'a LogSpec,
    pub layout: &'a LayoutArgs,
    pub estimator: study::Estimator,
    pub thresholds: Thresholds<'a>,
    pub min_duration: f64,
    pub release: f64,
    /// The estimator's start-up [s], left out of a calibration and of the detection.
    pub settle: f64,
    /// Where each contact's wrench is given, if asked.
    pub wrench: &'a usde_cli::args::WrenchArgs,
    pub out: &'a Path,
}

/// One log's source: its own layout, else the command's.
fn source(r: &Request, spec: &LogSpec) -> Result<Source> {
    let layout = match &spec.layout {
        Some(own) => layout_of(None, Some(own.as_path()))?,
        None => crate::estimate::layout(r.layout)?,
    };
    crate::estimate::source(&spec.files, layout)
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
    external_at: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    wrench: Option<WrenchJson>,
}

/// A contact's wrench at `--wrench-at`, from its external torque at its peak.
#[derive(Serialize, Clone)]
struct WrenchJson {
    link: String,
    frame: &'static str,
    offset: [f64; 3],
    force: [f64; 3],
    torque: [f64; 3],
    sigma_min: f64,
}

/// Runs the detection and writes its files; returns a summary.
pub fn run(r: &Request) -> Result<String> {
    let named = crate::load_arm(r.arm)?;
    let (arm, names, urdf) = (&named.arm, &named.names, named.urdf.as_ref());
    let n = arm.dof();
    let point = crate::estimate::wrench_point(r.wrench, urdf)?;
    let (thresholds, margin) = match &r.thresholds {
        Thresholds::Static([]) => (None, study::MARGIN),
        Thresholds::Static(values) => (
            Some(study::Thresholds::Static(values.to_vec())),
            study::MARGIN,
        ),
        Thresholds::Calibrated { logs: [], .. } => (None, study::MARGIN),
        Thresholds::Calibrated {
            logs,
            scheduled,
            margin,
        } => {
            let logs = logs.iter().map(|l| source(r, l)).collect::<Result<_>>()?;
            (
                Some(study::Thresholds::Calibrated {
                    logs,
                    scheduled: *scheduled,
                }),
                *margin,
            )
        }
    };
    let request = Detection {
        estimator: r.estimator,
        thresholds,
        margin,
        min_duration: r.min_duration,
        release: r.release,
        settle: r.settle,
    };
    let done = study::detect(arm, names, &source(r, r.log)?, &request).map_err(flagged)?;
    warn(&done.warnings);
    let (band, scheme, x, found) = (&done.band, &done.scheme, &done.residual, &done.found);
    let (calibrated_on, margin) = match &done.calibrated_on {
        Some((on, m)) => (Some(on.clone()), Some(*m)),
        None => (None, None),
    };
    let shown_log = done.name.clone();
    // Each contact's wrench: its external torque at its peak, at that row's pose.
    let wrenches: Vec<Option<WrenchJson>> = found
        .contacts
        .iter()
        .map(|c| {
            let (at, frame) = point.as_ref()?;
            let row =
                x.t.partition_point(|&t| t < c.external_at)
                    .min(x.t.len() - 1);
            let q: Vec<f64> = done.q.iter().map(|column| column[row]).collect();
            let w = arm
                .wrench(&q, at, &c.external, &Default::default(), *frame, &[0.0; 6])
                .ok()?;
            Some(WrenchJson {
                link: r.wrench.wrench_at.clone().unwrap_or_default(),
                frame: if *frame == usde_core::wrench::Frame::Link {
                    "link"
                } else {
                    "world"
                },
                offset: at.offset,
                force: w.force.into(),
                torque: w.torque.into(),
                sigma_min: w.singular_values[5],
            })
        })
        .collect();

    let report = Report {
        log: shown_log.clone(),
        estimator: r.estimator.kind.name(),
        k: r.estimator.k,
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
        joints: names,
        rows: x.t.len(),
        seconds: x.t.last().copied().unwrap_or(0.0) - x.t[0],
        contacts: found
            .contacts
            .iter()
            .zip(&wrenches)
            .map(|(c, w)| contact_json(c, names, w.clone()))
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
        write!(w, ",external_at")?;
        if point.is_some() {
            write!(w, ",fx,fy,fz,tx,ty,tz")?;
        }
        writeln!(w)?;
        for (c, wrench) in found.contacts.iter().zip(&wrenches) {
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
            write!(w, ",{}", c.external_at)?;
            match (point.is_some(), wrench) {
                (false, _) => {}
                (true, None) => write!(w, ",,,,,,")?,
                (true, Some(x)) => {
                    for v in x.force.iter().chain(&x.torque) {
                        write!(w, ",{v}")?;
                    }
                }
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    let json = serde_json::to_string_pretty(&report).context("detect.json")?;
    staging.write_with("detect.json", |w| writeln!(w, "{json}"))?;
    let md = markdown(&report, names);
    staging.write_with("detect.md", |w| write!(w, "{md}"))?;
    let fig = figures::detect_figure(
        format!(
            "{} residual of {shown_log}: {scheme}",
            r.estimator.kind.name()
        ),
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
            r.estimator.kind.name()
        ),
        std::slice::from_ref(&fig),
        Some(md),
        crate::log_view(urdf, &r.arm.arm, "the log", &x.t, &done.q),
    )?;
    let written = staging.commit()?;
    let mut summary = format!(
        "{} contacts in {:.1} s of {shown_log} ({} residual, {scheme}); wrote {written} files to {}",
        found.contacts.len(),
        report.seconds,
        r.estimator.kind.name(),
        r.out.display()
    );
    for (c, wrench) in found.contacts.iter().zip(&wrenches) {
        summary += &format!(
            "\n  {:.4} s (detected {:.4} s) to {:.4} s: on `{}` or beyond, peak {}{}",
            c.onset,
            c.detected,
            c.end,
            names[c.link],
            c.peak
                .iter()
                .map(|&p| number(p, 4))
                .collect::<Vec<_>>()
                .join(" "),
            match wrench {
                None => String::new(),
                Some(w) => format!(
                    "; at `{}`: force {} N, torque {} N m",
                    w.link,
                    w.force.map(|v| number(v, 4)).join(" "),
                    w.torque.map(|v| number(v, 4)).join(" ")
                ),
            }
        );
    }
    Ok(summary)
}

fn contact_json<'a>(
    c: &'a Contact,
    names: &'a [String],
    wrench: Option<WrenchJson>,
) -> ContactJson<'a> {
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
        external_at: c.external_at,
        wrench,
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
        let wrench = r.contacts.iter().find_map(|c| c.wrench.as_ref());
        s += "\n| onset [s] | detected [s] | end [s] | on (or beyond) | joints | peak [N m] |";
        if let Some(w) = wrench {
            s += &format!(" force at `{}` [N] | torque [N m] |", w.link);
        }
        s += "\n|---|---|---|---|---|---|";
        if wrench.is_some() {
            s += "---|---|";
        }
        s += "\n";
        for c in &r.contacts {
            let tail = match (wrench, &c.wrench) {
                (None, _) => String::new(),
                (Some(_), None) => " - | - |".into(),
                (Some(_), Some(w)) => format!(
                    " {} | {} |",
                    w.force.map(|v| number(v, 4)).join(", "),
                    w.torque.map(|v| number(v, 4)).join(", ")
                ),
            };
            s += &format!(
                "| {:.4} | {:.4} | {:.4} | {} | {} | {} |{tail}\n",
                c.onset,
                c.detected,
                c.end,
                c.link_joint,
                c.joints.join(", "),
                c.peak
                    .iter()
                    .map(|&p| number(p, 4))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    s
}
