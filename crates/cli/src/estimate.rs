//! `usde estimate`: the estimate of a recorded log (`usde_sim::offline`), written as
//! `estimate.csv` (`t`, then `eps_hat<j>` or `d_hat<j>`, then the loop's `status`), the figure
//! `estimate.svg`/`.png` and, with a threshold, `intervals.csv` (`joint`, `start`, `end`,
//! `peak`), all or nothing.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use usde_core::compose::Kind;
use usde_core::control_loop::Velocity;
use usde_core::dynamic::Config;
use usde_core::estimator::Quantity;
use usde_sim::log::Layout;
use usde_sim::offline::{self, Log};

use crate::figures;
use crate::output::Staging;
use usde_cli::args::ArmArgs;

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

    /// The log's files, shown as the messages name them.
    pub fn shown(&self) -> String {
        shown(&self.files)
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

/// One log: a file (text or a bag), or several text files of one loop joined on their time
/// column, with the arm's joint `names`.
pub fn read_log(files: &[std::path::PathBuf], names: &[String], layout: &Layout) -> Result<Log> {
    let mut read = Vec::new();
    for path in files {
        let bytes = usde_sim::log::read_file(path)
            .with_context(|| format!("cannot read the log {}", path.display()))?;
        read.push((path.display().to_string(), bytes));
    }
    Ok(Log::open_files(read, names, layout)?)
}

/// What `usde estimate` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    /// The log: one file (text or a bag), or several text files joined on their time column.
    pub log: &'a [std::path::PathBuf],
    /// `--columns`: the log's layout in one line.
    pub columns: Option<&'a str>,
    /// `--layout`: the log's layout as a TOML file.
    pub layout: Option<&'a Path>,
    pub estimator: Kind,
    pub k: f64,
    pub sigma: f64,
    pub velocity_filter: Option<f64>,
    pub threshold: Option<f64>,
    pub out: &'a Path,
}

/// The coarsest period at which a log is estimated without a word: a drive's loop runs at 1 kHz
/// or faster, and a log decimated from it holds torques that were not held over its rows.
const COARSE_PERIOD: f64 = 5e-3;

/// Why the log's rows (times `t`) are too far apart for the estimate, if they are: its median
/// period beyond [`COARSE_PERIOD`] or a twentieth of the estimator's time constant (`k`, or
/// `1/sigma` for the NDO).
fn coarse(t: &[f64], kind: Kind, k: f64, sigma: f64) -> Option<String> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return None;
    }
    dt.sort_by(f64::total_cmp);
    let median = dt[dt.len() / 2];
    let constant = if kind == Kind::Ndo { 1.0 / sigma } else { k };
    let limit = COARSE_PERIOD.min(constant / 20.0);
    // A 1 kHz log's median step is 1e-3 only within rounding (times summed, or Unix times of
    // 1.7e9 s, whose steps are 2.4e-7 s apart): a step is coarser only by more than 1 %.
    (median > limit * 1.01).then(|| {
        format!(
            "its rows are {median:.3e} s apart (median), coarser than {limit:.1e} s: the estimate \
             takes each row's torque as applied until the next and follows a filter of {constant} \
             s, so a log decimated from a faster loop gives an estimate off by the torque's change \
             within a row; record every sample (usde run --full-csv, or the drive's own rate)"
        )
    })
}

/// The log in `files` read for the arm's joints `names` (its timing oddities warned about) and
/// the estimator's configuration on it:
/// the measured velocities, or `velocity_filter`'s differentiated positions. What `estimate` and
/// `detect` share.
#[allow(clippy::too_many_arguments)]
pub fn open(
    files: &[std::path::PathBuf],
    names: &[String],
    columns: Option<&str>,
    layout: Option<&Path>,
    kind: Kind,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
) -> Result<(Log, Config)> {
    let shown = shown(files);
    let log = read_log(files, names, &layout_of(columns, layout)?)?;
    for odd in log.timing(5) {
        eprintln!("warning: {shown}: {odd}");
    }
    let velocity = match (velocity_filter, &log.qd) {
        (Some(filter), _) => Velocity::FromPosition { filter },
        (None, Some(_)) => Velocity::Measured,
        (None, None) => bail!(
            "{shown}: the log has no velocity columns (dq1.. or qd1..): pass --velocity-filter \
             SECONDS to differentiate the positions"
        ),
    };
    let config = Config {
        k,
        sigma,
        velocity,
        ..Config::new(kind, names.len(), usde_core::compose::defaults::PERIOD)
    };
    Ok((log, config))
}

/// Warns when the log's rows (times `t`) are too far apart for `config`'s estimator
/// ([`coarse`]); after the estimate, which has checked the configuration.
pub fn warn_if_coarse(shown: &str, t: &[f64], config: &Config) {
    if let Some(w) = coarse(t, config.kind, config.k, config.sigma) {
        eprintln!("warning: {shown}: {w}");
    }
}

/// Runs the estimate and writes its files; returns a one-paragraph summary.
pub fn run(r: &Request) -> Result<String> {
    let (arm, names, urdf) = crate::load_arm(r.arm)?;
    let n = arm.dof();
    let shown = shown(r.log);
    let kind = r.estimator;
    if kind.quantity() == Quantity::Nothing {
        let estimating: Vec<&str> = Kind::ALL
            .iter()
            .filter(|k| k.quantity() != Quantity::Nothing)
            .map(|k| k.name())
            .collect();
        bail!(
            "--estimator {kind} estimates nothing: choose {}",
            estimating.join(", ")
        );
    }
    if let Some(th) = r.threshold {
        if !(th.is_finite() && th > 0.0) {
            bail!("--threshold: must be positive and finite, got {th}");
        }
    }
    let (log, config) = open(
        r.log,
        &names,
        r.columns,
        r.layout,
        kind,
        r.k,
        r.sigma,
        r.velocity_filter,
    )?;
    let est =
        offline::estimate(&arm, &config, &log).map_err(|e| anyhow::anyhow!("{shown}: {e}"))?;
    warn_if_coarse(&shown, &log.t, &config);
    let quantity = if kind.quantity() == Quantity::LumpedDynamics {
        "eps_hat"
    } else {
        "d_hat"
    };
    let intervals = r
        .threshold
        .map(|th| offline::above(&log.t, &est.estimate, th))
        .unwrap_or_default();

    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("estimate.csv", |w| {
        write!(w, "t")?;
        for j in 1..=n {
            write!(w, ",{quantity}{j}")?;
        }
        writeln!(w, ",status,status_signal,status_joint,status_message")?;
        for i in 0..log.len() {
            write!(w, "{}", log.t[i])?;
            for e in &est.estimate {
                write!(w, ",{}", e[i])?;
            }
            let s = &est.status[i];
            let signal = s.signal().map(|x| x.to_string()).unwrap_or_default();
            let joint = s.joint().map(|j| j.to_string()).unwrap_or_default();
            writeln!(w, ",{},{signal},{joint},{}", s.code(), s.describe(&names))?;
        }
        Ok(())
    })?;
    if r.threshold.is_some() {
        staging.write_with("intervals.csv", |w| {
            writeln!(w, "joint,start,end,peak")?;
            for iv in &intervals {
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
            r.k
        ),
        std::slice::from_ref(&fig),
        None,
        crate::log_view(urdf.as_ref(), &r.arm.arm, "the log", &log),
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
        for iv in &intervals {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_1_khz_log_is_not_coarse_at_the_default_k() {
        use usde_core::compose::defaults;
        // Times as a logger writes them: i * 1e-3 and a running sum (both off 1e-3 in the last
        // bits), and decimals parsed back.
        let product: Vec<f64> = (0..5000).map(|i| i as f64 * 1e-3).collect();
        let mut sum = vec![0.0];
        for _ in 0..5000 {
            sum.push(sum.last().unwrap() + 1e-3);
        }
        let printed: Vec<f64> = (0..5000)
            .map(|i| format!("{:.6}", 1.7e9 + i as f64 * 1e-3).parse().unwrap())
            .collect();
        for t in [&product, &sum, &printed] {
            for kind in Kind::ALL {
                assert_eq!(
                    coarse(t, kind, defaults::K, defaults::SIGMA),
                    None,
                    "{kind:?}"
                );
            }
        }
        let two: Vec<f64> = (0..5000).map(|i| i as f64 * 2e-3).collect();
        let why = coarse(&two, Kind::Usde, defaults::K, defaults::SIGMA).unwrap();
        assert!(why.contains("coarser than 1.0e-3 s"), "{why}");
    }
}
