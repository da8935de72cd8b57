//! `usde estimate`: the estimate of a recorded log (`usde_sim::offline`), written as
//! `estimate.csv` (`t`, then `eps_hat<j>` or `d_hat<j>`, then the loop's `status`), the figure
//! `estimate.svg`/`.png` and, with a threshold, `intervals.csv` (`joint`, `start`, `end`,
//! `peak`). With `--wrench-at LINK`, `estimate.csv` also holds the wrench at the link (or at
//! `--tool-offset` in its frame) from the estimator's external torque (`usde_core::wrench`):
//! `fx, fy, fz` [N], `tx, ty, tz` [N m], in `--wrench-frame`, and `sigma_min`, the Jacobian's
//! smallest singular value there (how well the arm feels its worst direction); empty on a
//! skipped row. All or nothing. A row of the log without a finite time is left out of
//! `estimate.csv` (it has no time to be told by; the warning names its line): every other row
//! has its line, a skipped one with its status saying why.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use usde_sim::log::Layout;
use usde_sim::study::{self, Estimation, Source, StudyError};

use crate::figures;
use crate::output::Staging;
use usde_cli::args::{EstimateArgs, LayoutArgs};

/// The files of one log as messages name them: `a.csv + b.csv`.
pub fn shown(files: &[std::path::PathBuf]) -> String {
    files
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" + ")
}

/// One log as a flag gives it: `FILE`, several files of one loop as `a.csv+b.csv`, either with
/// its own layout as a suffix `@LAYOUT.toml` (so that one command can take a bag and a CSV of
/// another layout).
#[derive(Debug, Clone, PartialEq)]
pub struct LogSpec {
    pub files: Vec<std::path::PathBuf>,
    pub layout: Option<std::path::PathBuf>,
}

impl LogSpec {
    /// `spec` read as above: a suffix after the last `@` is a layout if it ends in `.toml`.
    pub fn parse(spec: &str) -> Self {
        let (files, layout) = match spec.rsplit_once('@') {
            Some((files, layout)) if layout.ends_with(".toml") => (files, Some(layout.into())),
            _ => (spec, None),
        };
        Self {
            files: files
                .split('+')
                .map(|s| std::path::PathBuf::from(s.trim()))
                .collect(),
            layout,
        }
    }

    /// A repeated flag's values as one log: every value's files, and the layout one of them
    /// gives (two different ones are an error).
    pub fn joined(flag: &str, values: &[String]) -> Result<Self> {
        let mut all = Self {
            files: Vec::new(),
            layout: None,
        };
        for v in values {
            let one = Self::parse(v);
            all.files.extend(one.files);
            match (&all.layout, one.layout) {
                (Some(a), Some(b)) if *a != b => bail!(
                    "{flag}: the files of one log have one layout, got {} and {}",
                    a.display(),
                    b.display()
                ),
                (None, Some(b)) => all.layout = Some(b),
                _ => {}
            }
        }
        Ok(all)
    }
}

/// The layout that `--columns` or `--layout` give, else the default.
pub fn layout_of(columns: Option<&str>, file: Option<&Path>) -> Result<Layout> {
    Ok(match (columns, file) {
        (Some(spec), _) => Layout::from_spec(spec).map_err(|e| anyhow!("--columns: {e}"))?,
        (None, Some(file)) => {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read the layout {}", file.display()))?;
            Layout::from_toml(&text).map_err(|e| anyhow!("{}: {e}", file.display()))?
        }
        (None, None) => Layout::default(),
    })
}

/// The layout `--columns` or `--layout` gives (the default without either).
pub fn layout(args: &LayoutArgs) -> Result<Layout> {
    layout_of(args.columns.as_deref(), args.layout.as_deref())
}

/// One log's files (a file, text or a bag, or several text files of one loop joined on their
/// time column) in `layout`, as a study reads them.
pub fn source(files: &[std::path::PathBuf], layout: Layout) -> Result<Source> {
    Source::files(files, layout).map_err(|e| anyhow!("{e}"))
}

/// A study's error, its option spelled as this command's flag (`velocity_filter` is
/// `--velocity-filter`).
pub fn flagged(e: StudyError) -> anyhow::Error {
    anyhow!(e.spelled(|option| format!("--{}", option.replace('_', "-"))))
}

/// The point and frame `--wrench-at`, `--tool-offset` and `--wrench-frame` ask for, if any.
pub fn wrench_point(
    w: &usde_cli::args::WrenchArgs,
    urdf: Option<&usde_urdf::UrdfArm>,
) -> Result<Option<(usde_core::dynamic::Point, usde_core::wrench::Frame)>> {
    let Some(link) = &w.wrench_at else {
        return Ok(None);
    };
    let urdf = urdf.ok_or_else(|| {
        anyhow!("--wrench-at needs a URDF arm (the paper's SCARA model has no geometry: models/scara.urdf)")
    })?;
    let offset = match &w.tool_offset {
        None => [0.0; 3],
        Some(o) if o.0.len() == 3 && o.0.iter().all(|x| x.is_finite()) => [o.0[0], o.0[1], o.0[2]],
        Some(o) => bail!(
            "--tool-offset: three finite numbers x,y,z [m], got {:?}",
            o.0
        ),
    };
    let point = urdf
        .point_at(Some(link), offset)
        .map_err(|e| anyhow!("--wrench-at: {e}"))?;
    let frame = if w.wrench_frame == "link" {
        usde_core::wrench::Frame::Link
    } else {
        usde_core::wrench::Frame::World
    };
    Ok(Some((point, frame)))
}

/// Prints a study's warnings.
pub fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {}", usde_sim::words::for_people(w));
    }
}

/// Runs the estimate and writes its files; returns a one-paragraph summary.
pub fn run(r: &EstimateArgs) -> Result<String> {
    let named = crate::load_arm(&r.arm)?;
    let (arm, names, urdf) = (&named.arm, &named.names, named.urdf.as_ref());
    let n = arm.dof();
    let shown = shown(&r.log);
    let request = Estimation {
        estimator: r.filter.estimator(r.estimator),
        threshold: r.threshold,
    };
    let point = wrench_point(&r.wrench, urdf)?;
    let source = source(&r.log, layout(&r.layout)?)?;
    let done = study::estimate(arm, names, &source, &request).map_err(flagged)?;
    // The wrench per row, from the estimator's external torque (a row the loop skipped has
    // none).
    let wrenches: Option<Vec<Option<usde_core::wrench::Wrench>>> = point.map(|(at, frame)| {
        let (mut q, mut r) = (vec![0.0; n], vec![0.0; n]);
        (0..done.log.len())
            .map(|i| {
                if !done.estimate.status[i].is_ok() {
                    return None;
                }
                for j in 0..n {
                    (q[j], r[j]) = (done.log.q[j][i], done.estimate.residual[j][i]);
                }
                arm.wrench(&q, &at, &r, &Default::default(), frame, &[0.0; 6])
                    .ok()
            })
            .collect()
    });
    warn(&done.warnings);
    let (log, est, quantity, intervals) =
        (&done.log, &done.estimate, done.quantity, &done.intervals);
    figures::register_font()?;
    let mut staging = Staging::create(&r.out)?;
    staging.write_with("estimate.csv", |w| {
        write!(w, "t")?;
        for j in 1..=n {
            write!(w, ",{quantity}{j}")?;
        }
        if wrenches.is_some() {
            write!(w, ",fx,fy,fz,tx,ty,tz,sigma_min")?;
        }
        writeln!(w, ",status,status_signal,status_joint,status_message")?;
        for i in (0..log.len()).filter(|&i| log.t[i].is_finite()) {
            write!(w, "{}", log.t[i])?;
            for e in &est.estimate {
                write!(w, ",{}", e[i])?;
            }
            match wrenches.as_ref().map(|all| all[i]) {
                None => {}
                Some(None) => write!(w, ",,,,,,,")?,
                Some(Some(x)) => {
                    for v in x.force.iter().chain(x.torque.iter()) {
                        write!(w, ",{v}")?;
                    }
                    write!(w, ",{}", x.singular_values[5])?;
                }
            }
            let s = &est.status[i];
            let signal = s.signal().map(|x| x.to_string()).unwrap_or_default();
            let joint = s.joint().map(|j| j.to_string()).unwrap_or_default();
            writeln!(w, ",{},{signal},{joint},{}", s.code(), s.describe(names))?;
        }
        Ok(())
    })?;
    if r.threshold.is_some() {
        staging.write_with("intervals.csv", |w| {
            writeln!(w, "joint,start,end,peak")?;
            for iv in intervals {
                writeln!(w, "{},{},{},{}", iv.joint + 1, iv.start, iv.end, iv.peak)?;
            }
            Ok(())
        })?;
    }
    let fig = figures::estimate_figure(
        format!("{} from {}", r.estimator.name(), shown),
        quantity,
        &log.t,
        &est.estimate,
        r.threshold,
    );
    let (svg, png) = (staging.path("estimate.svg")?, staging.path("estimate.png")?);
    figures::render(&fig, &svg, &png)?;
    figures::html::write_index(
        &mut staging,
        format!("usde estimate: {} from {shown}", r.estimator.name()),
        format!(
            "{} rows of {n} joints ({}); the {quantity} of the {} estimator (k = {} s).",
            log.len(),
            names.join(", "),
            r.estimator.name(),
            r.filter.k
        ),
        std::slice::from_ref(&fig),
        None,
        crate::log_view(urdf, &r.arm.arm, "the log", &log.t, &log.q),
    )?;
    let written = staging.commit()?;
    let skipped = est.status.iter().filter(|s| !s.is_ok()).count();
    let mut summary = format!(
        "{} rows of {} joints ({}), {skipped} skipped; wrote {written} files to {}",
        log.len(),
        n,
        names.join(", "),
        r.out.display()
    );
    if let Some(th) = r.threshold {
        summary += &format!("\n{} intervals with |{quantity}| > {th}", intervals.len());
        for iv in intervals {
            summary += &format!(
                "\n  joint {}: {:.4} s to {:.4} s, peak {:.4}",
                iv.joint + 1,
                iv.start,
                iv.end,
                iv.peak
            );
        }
    }
    Ok(summary)
}
