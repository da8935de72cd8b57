//! One study per log command, for every front end: `usde estimate` and `usde detect` (the CLI)
//! and `usde.estimate`, `usde.detect` (Python) all run [`estimate`] and [`detect`] here, as
//! `identify` runs [`crate::identify::study`]. A [`Source`] reads files (text or a bag, one
//! loop's files joined) or arrays into a [`Log`]; a request ([`Estimation`], [`Detection`])
//! holds its wing's defaults in its `Default`, written once; what a study has to say about its
//! input comes back as data (`warnings`, the same words everywhere: the CLI prints them, Python
//! raises `warnings.warn`), and a refused value names its option ([`StudyError::Invalid`]), which
//! each front end spells its own way (`--velocity-filter`, `` `velocity_filter` ``).

use std::path::PathBuf;

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::Velocity;
use usde_core::dynamic::{Config, DynArm};
use usde_core::estimator::Quantity;

use crate::detect::{self as detection, BandValues, Calibration, Found, Residual};
use crate::log::{Layout, Log};
use crate::offline::{self, Estimate, Interval};

/// Why a study was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum StudyError {
    /// An option's value (its name as the request's field: `threshold`, `velocity_filter`, ...).
    Invalid {
        /// The option.
        option: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A log that cannot be read or estimated (its message names the file, line or column).
    Log(String),
    /// A file that cannot be opened.
    Io(String),
}

impl StudyError {
    fn invalid(option: &'static str, message: impl Into<String>) -> Self {
        StudyError::Invalid {
            option,
            message: message.into(),
        }
    }

    /// The message with the option spelled by `spell` (a front end's name for it).
    pub fn spelled(&self, spell: impl Fn(&str) -> String) -> String {
        match self {
            StudyError::Invalid { option, message } => format!("{}: {message}", spell(option)),
            StudyError::Log(m) | StudyError::Io(m) => m.clone(),
        }
    }
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.spelled(|o| format!("`{o}`")))
    }
}

impl std::error::Error for StudyError {}

/// A table of numbers, `rows` x `columns`, row-major (an array a binding hands over).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub columns: usize,
    /// `rows * columns` values, row after row.
    pub values: Vec<f64>,
}

/// Where a log comes from.
#[derive(Debug, Clone)]
pub enum Source {
    /// Files of one loop in `layout`: one file (text or an MCAP bag), or text files joined on
    /// their time column. They are read by [`Source::read`], and their bytes let go once the log
    /// is parsed.
    Files {
        /// Each file's path.
        files: Vec<PathBuf>,
        /// The layout they are in.
        layout: Layout,
    },
    /// Arrays: `t` (rows), `q`, `tau` and optionally `dq` (rows x joints).
    Arrays {
        /// How messages name it.
        name: String,
        /// Time \[s\].
        t: Vec<f64>,
        /// Positions.
        q: Table,
        /// Velocities, if recorded.
        dq: Option<Table>,
        /// Torques.
        tau: Table,
    },
}

impl Source {
    /// The files at `paths` (one log) in `layout`; a file that cannot be read is
    /// [`StudyError::Io`], naming it.
    pub fn files(paths: &[PathBuf], layout: Layout) -> Result<Self, StudyError> {
        for path in paths {
            std::fs::File::open(path).map_err(|e| cannot_read(path, e))?;
        }
        Ok(Source::Files {
            files: paths.to_vec(),
            layout,
        })
    }

    /// How messages name it: `a.csv + b.csv`, or the arrays' name.
    pub fn name(&self) -> String {
        match self {
            Source::Files { files, .. } => files
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" + "),
            Source::Arrays { name, .. } => name.clone(),
        }
    }

    /// The log, for an arm whose joints are named `joints`, and what its timing has odd (rows
    /// whose time repeats or goes back, gaps), as warnings.
    pub fn read(&self, joints: &[String]) -> Result<(Log, Vec<String>), StudyError> {
        let name = self.name();
        let log = match self {
            Source::Files { files, layout } => {
                let mut read = Vec::with_capacity(files.len());
                for path in files {
                    let bytes = crate::log::read_file(path).map_err(|e| cannot_read(path, e))?;
                    read.push((path.display().to_string(), bytes));
                }
                Log::open_files(&read, joints, layout)
                    .map_err(|e| StudyError::Log(e.to_string()))?
            }
            Source::Arrays { t, q, dq, tau, .. } => {
                arrays(&name, t, q, dq.as_ref(), tau, joints.len())?
            }
        };
        let warnings = log
            .timing(5)
            .into_iter()
            .map(|odd| format!("{name}: {odd}"))
            .collect();
        Ok((log, warnings))
    }
}

fn cannot_read(path: &std::path::Path, e: std::io::Error) -> StudyError {
    StudyError::Io(format!("cannot read the log {}: {e}", path.display()))
}

/// A log from arrays, each checked against the rows of `t` and the arm's `n` joints.
fn arrays(
    name: &str,
    t: &[f64],
    q: &Table,
    dq: Option<&Table>,
    tau: &Table,
    n: usize,
) -> Result<Log, StudyError> {
    let bad = |m: String| StudyError::Log(format!("{name}: {m}"));
    let rows = t.len();
    if rows < 2 {
        return Err(bad(format!("{rows} rows: at least 2 are needed")));
    }
    let columns = |key: &str, a: &Table| -> Result<Vec<Vec<f64>>, StudyError> {
        if (a.rows, a.columns) != (rows, n) || a.values.len() != rows * n {
            return Err(bad(format!(
                "`{key}` is {} x {}, expected {rows} x {n} (rows of `t` x the arm's joints)",
                a.rows, a.columns
            )));
        }
        Ok((0..n)
            .map(|j| (0..rows).map(|i| a.values[i * n + j]).collect())
            .collect())
    };
    Ok(Log {
        t: t.to_vec(),
        q: columns("q", q)?,
        qd: dq.map(|d| columns("dq", d)).transpose()?,
        tau: columns("tau", tau)?,
        lines: (1..=rows).collect(),
        row: "row",
    })
}

/// The coarsest period at which a log is estimated without a word: a drive's loop runs at 1 kHz
/// or faster, and a log decimated from it holds torques that were not held over its rows.
pub const COARSE_PERIOD: f64 = 5e-3;

/// Why the log's rows (times `t`) are too far apart for the estimate, if they are: its median
/// period beyond [`COARSE_PERIOD`] or a twentieth of the estimator's time constant (`k`, or
/// `1/sigma` for the NDO).
pub fn coarse(t: &[f64], kind: Kind, k: f64, sigma: f64) -> Option<String> {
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

/// The estimator of a log study: its kind, `k`, `sigma` and where velocity comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    /// The estimator (one that estimates something).
    pub kind: Kind,
    /// Filter constant `k` \[s\].
    pub k: f64,
    /// The NDO's `sigma` \[1/s\].
    pub sigma: f64,
    /// Differentiate the positions through a low-pass of this time constant \[s\] instead of
    /// reading velocities (a log without velocity columns needs it).
    pub velocity_filter: Option<f64>,
}

impl Estimator {
    fn with_kind(kind: Kind) -> Self {
        Self {
            kind,
            k: defaults::K,
            sigma: defaults::SIGMA,
            velocity_filter: None,
        }
    }

    fn check(&self, what: &str) -> Result<(), StudyError> {
        if self.kind.quantity() == Quantity::Nothing {
            let some: Vec<&str> = Kind::ALL
                .iter()
                .filter(|k| k.quantity() != Quantity::Nothing)
                .map(|k| k.name())
                .collect();
            return Err(StudyError::invalid(
                "estimator",
                format!(
                    "{} estimates nothing{what}; choose {}",
                    self.kind,
                    some.join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// The loop's configuration on `log`, and its residual or estimate; warns when the log is
    /// coarse for it.
    fn config(
        &self,
        name: &str,
        log: &Log,
        dof: usize,
        warnings: &mut Vec<String>,
    ) -> Result<Config, StudyError> {
        let velocity = match (self.velocity_filter, &log.qd) {
            (Some(filter), _) => Velocity::FromPosition { filter },
            (None, Some(_)) => Velocity::Measured,
            (None, None) => {
                return Err(StudyError::invalid(
                    "velocity_filter",
                    format!(
                        "{name}: the log has no velocity columns (dq1.. or qd1..): give a \
                         velocity filter [s] to differentiate the positions"
                    ),
                ))
            }
        };
        if let Some(w) = coarse(&log.t, self.kind, self.k, self.sigma) {
            warnings.push(format!("{name}: {w}"));
        }
        Ok(Config {
            k: self.k,
            sigma: self.sigma,
            velocity,
            ..Config::new(self.kind, dof, defaults::PERIOD)
        })
    }
}

/// What an estimate along a log is asked (`usde estimate`, `usde.estimate`).
#[derive(Debug, Clone, PartialEq)]
pub struct Estimation {
    /// The estimator (default: the USDE).
    pub estimator: Estimator,
    /// Report the intervals where `|estimate|` exceeds this, if given (positive).
    pub threshold: Option<f64>,
}

impl Default for Estimation {
    fn default() -> Self {
        Self {
            estimator: Estimator::with_kind(Kind::Usde),
            threshold: None,
        }
    }
}

/// An estimate along a log.
#[derive(Debug, Clone)]
pub struct Estimated {
    /// The log's name.
    pub name: String,
    /// The log.
    pub log: Log,
    /// The estimate and residual per row.
    pub estimate: Estimate,
    /// `eps_hat` or `d_hat`.
    pub quantity: &'static str,
    /// Where `|estimate|` exceeds the threshold, if one was given.
    pub intervals: Vec<Interval>,
    /// What the input has odd.
    pub warnings: Vec<String>,
}

/// The estimate of `request` along the log `source` for `arm` (joints named `joints`).
pub fn estimate(
    arm: &DynArm,
    joints: &[String],
    source: &Source,
    request: &Estimation,
) -> Result<Estimated, StudyError> {
    let e = &request.estimator;
    e.check("")?;
    if let Some(th) = request.threshold {
        if !(th.is_finite() && th > 0.0) {
            return Err(StudyError::invalid(
                "threshold",
                format!("must be positive and finite, got {th}"),
            ));
        }
    }
    let name = source.name();
    let (log, mut warnings) = source.read(joints)?;
    let config = e.config(&name, &log, arm.dof(), &mut warnings)?;
    let estimate = offline::estimate(arm, &config, &log)
        .map_err(|err| StudyError::Log(format!("{name}: {err}")))?;
    let quantity = if e.kind.quantity() == Quantity::LumpedDynamics {
        "eps_hat"
    } else {
        "d_hat"
    };
    let intervals = request
        .threshold
        .map(|th| offline::above(&log.t, &estimate.estimate, th))
        .unwrap_or_default();
    Ok(Estimated {
        name,
        log,
        estimate,
        quantity,
        intervals,
        warnings,
    })
}

/// Where a detection's band comes from.
#[derive(Debug, Clone)]
pub enum Thresholds {
    /// Static thresholds: one value for every joint, or one per joint \[N m or N\].
    Static(Vec<f64>),
    /// Calibrated on contact-free logs (experiments, calibrated as one band that covers them
    /// all): `margin` times their largest residual, or a band scheduled on `|q'|` and `|tau|`.
    Calibrated {
        /// The contact-free logs.
        logs: Vec<Source>,
        /// The band on `|q'|` and `|tau|` (else the extreme).
        scheduled: bool,
    },
    /// A band calibrated before.
    Band(BandValues),
}

/// The default calibration margin: the band is 1.5 times what contact-free motion reached.
pub const MARGIN: f64 = 1.5;

/// What a detection along a log is asked (`usde detect`, `usde.detect`).
#[derive(Debug, Clone)]
pub struct Detection {
    /// The estimator whose residual is checked (default: the GMO, as industrial arms use).
    pub estimator: Estimator,
    /// The band's source (none: an error naming the three).
    pub thresholds: Option<Thresholds>,
    /// A calibrated band's margin over the contact-free residual.
    pub margin: f64,
    /// A contact once above the band this long \[s\].
    pub min_duration: f64,
    /// A contact ends below this fraction of the band.
    pub release: f64,
    /// The estimator's start-up left out of every log \[s\].
    pub settle: f64,
}

impl Default for Detection {
    fn default() -> Self {
        Self {
            estimator: Estimator::with_kind(Kind::Gmo),
            thresholds: None,
            margin: MARGIN,
            min_duration: 0.003,
            release: detection::RELEASE,
            settle: 1.0,
        }
    }
}

/// A detection along a log.
#[derive(Debug, Clone)]
pub struct Detected {
    /// The log's name.
    pub name: String,
    /// The log's positions from `settle` on, at the residual's times (joint-major).
    pub q: Vec<Vec<f64>>,
    /// Its residual from `settle` on.
    pub residual: Residual,
    /// The contacts, the band per row and whether in contact.
    pub found: Found,
    /// The band used.
    pub band: BandValues,
    /// How it was had: `static`, `calibrated (extreme)`, ...
    pub scheme: String,
    /// The contact-free logs it was calibrated on, and the margin.
    pub calibrated_on: Option<(String, f64)>,
    /// What the input has odd.
    pub warnings: Vec<String>,
}

/// The residual of `e` along `source`, and the log's positions: the log is moved into its
/// residual (a long log costs its own size once, not thrice).
fn residual(
    arm: &DynArm,
    joints: &[String],
    source: &Source,
    e: &Estimator,
    warnings: &mut Vec<String>,
) -> Result<(Residual, Vec<Vec<f64>>), StudyError> {
    let name = source.name();
    let (log, odd) = source.read(joints)?;
    warnings.extend(odd);
    let config = e.config(&name, &log, arm.dof(), warnings)?;
    Residual::of_log(arm, &config, log).map_err(|err| StudyError::Log(format!("{name}: {err}")))
}

/// The detection of `request` along the log `source` for `arm` (joints named `joints`).
pub fn detect(
    arm: &DynArm,
    joints: &[String],
    source: &Source,
    request: &Detection,
) -> Result<Detected, StudyError> {
    let r = request;
    let n = arm.dof();
    r.estimator.check(" a collision could show in")?;
    if !(r.settle.is_finite() && r.settle >= 0.0) {
        return Err(StudyError::invalid(
            "settle",
            format!("must be finite and not negative [s], got {}", r.settle),
        ));
    }
    let mut warnings = Vec::new();
    let (band, scheme, calibrated_on) =
        match &r.thresholds {
            None => return Err(StudyError::invalid(
                "threshold",
                "give static thresholds, contact-free logs to calibrate on, or a calibrated band",
            )),
            Some(Thresholds::Static(values)) => {
                let base = match values.len() {
                    1 => vec![values[0]; n],
                    m if m == n => values.clone(),
                    m => {
                        return Err(StudyError::invalid(
                            "threshold",
                            format!("{m} values for {n} joints (give one, or one per joint)"),
                        ))
                    }
                };
                (BandValues::fixed(base), "static".to_string(), None)
            }
            Some(Thresholds::Band(b)) => (b.clone(), "calibrated before".to_string(), None),
            Some(Thresholds::Calibrated { logs, scheduled }) => {
                if logs.is_empty() {
                    return Err(StudyError::invalid(
                        "calibrate",
                        "no contact-free log (give at least one)",
                    ));
                }
                let mut free = Vec::with_capacity(logs.len());
                for log in logs {
                    free.push(residual(arm, joints, log, &r.estimator, &mut warnings)?.0);
                }
                let named: Vec<String> = logs.iter().map(Source::name).collect();
                let experiments: Vec<(&str, &Residual)> =
                    named.iter().map(String::as_str).zip(&free).collect();
                let how = if *scheduled {
                    Calibration::Scheduled
                } else {
                    Calibration::Extreme
                };
                let band = Residual::experiments(&experiments, r.settle)
                    .and_then(|x| x.calibrate(how, r.margin, 0.0))
                    .map_err(|e| StudyError::invalid("calibrate", e))?;
                if let Some(w) = detection::release_warning(r.margin, r.release) {
                    warnings.push(w);
                }
                let scheme = match how {
                    Calibration::Extreme => "calibrated (extreme)",
                    Calibration::Scheduled => "calibrated (scheduled on |q'| and |tau|)",
                };
                (band, scheme.to_string(), Some((named.join(", "), r.margin)))
            }
        };
    let name = source.name();
    let (whole, mut q) = residual(arm, joints, source, &r.estimator, &mut warnings)?;
    let before = whole.t.len();
    let x = whole.into_settled(r.settle);
    for c in &mut q {
        c.drain(..before - x.t.len());
    }
    if x.t.is_empty() {
        return Err(StudyError::invalid(
            "settle",
            format!("{name}: no rows after its first {} s", r.settle),
        ));
    }
    // A contact must fit in the log: a minimum duration beyond it finds nothing, silently.
    let span = x.t.last().copied().unwrap_or(0.0) - x.t[0];
    if r.min_duration.is_finite() && r.min_duration > span {
        return Err(StudyError::invalid(
            "min_duration",
            format!(
                "{} s is longer than {name} after its settling ({span:.4} s): no contact could last it",
                if r.min_duration < 1e6 {
                    r.min_duration.to_string()
                } else {
                    format!("{:e}", r.min_duration)
                }
            ),
        ));
    }
    let found = x
        .detect(&band, r.min_duration, r.release)
        .map_err(|e| StudyError::invalid("band", e))?;
    Ok(Detected {
        name,
        q,
        residual: x,
        found,
        band,
        scheme,
        calibrated_on,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_1_khz_log_is_not_coarse_at_the_default_k() {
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

    #[test]
    fn arrays_of_the_wrong_shape_are_named() {
        let t = vec![0.0, 1e-3, 2e-3];
        let table = |rows, columns| Table {
            rows,
            columns,
            values: vec![0.0; rows * columns],
        };
        let source = Source::Arrays {
            name: "the log of arrays".into(),
            t,
            q: table(3, 2),
            dq: None,
            tau: table(2, 2),
        };
        let e = source.read(&["a".into(), "b".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the log of arrays: `tau` is 2 x 2, expected 3 x 2 (rows of `t` x the arm's joints)"
        );
    }
}
