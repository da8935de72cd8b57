//! Estimation from a log, without closing a loop: a recorded `t`, `q`, `tau` (and `q'` or not)
//! is fed tick by tick to the same real-time loop a drive runs
//! ([`usde_core::dynamic::DynController`]), with the torque of each interval as the applied
//! torque, and its estimate (`eps_hat` of the USDE, `d_hat` of the MUDE, GMO and NDO) is
//! collected. A log written by the sampled simulator therefore gives back that loop's own
//! estimate. A bad sample (NaN, a non-increasing time) is skipped the way the loop skips it: its
//! status is kept and the estimate holds.
//!
//! Log format: delimited text with a header; `t` [s], `q1..qn`, `tau1..taun`, optionally
//! `dq1..dqn` (or `qd1..qdn`, as `usde run` writes them); other columns are ignored. The
//! delimiter is the header's: a comma, semicolon, tab or `|`, whichever it holds most of, or
//! runs of spaces where it holds none of those ([`Delimiter::sniff`]).
//! Where a log holds `q_meas1..`, `qd_meas1..` and `tau_applied1..` (what the loop measured,
//! the velocity it used and the torque the drive applied, as `usde run` writes them beside the
//! true state and the command), those are read instead of `q`, `dq` and `tau`.

use usde_core::control_loop::{Status, Velocity};
use usde_core::dynamic::{Config, DynArm, DynController};

/// A log read from CSV, column-major (`q[j][i]` is joint `j` at row `i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// Time [s].
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities, if the log has them.
    pub qd: Option<Vec<Vec<f64>>>,
    /// The torque applied from each row to the next.
    pub tau: Vec<Vec<f64>>,
}

/// A log that could not be read, naming the file, the row or column and the problem.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogError(pub String);

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LogError {}

/// How a log's fields are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// One byte: `,`, `;`, tab or `|`.
    Byte(u8),
    /// Runs of spaces (and tabs), as column-aligned text writes it.
    Spaces,
}

impl Delimiter {
    /// The delimiter of a log whose header line is `header`: the one of `,`, `;`, tab and `|`
    /// it holds most of (a comma on a tie), or runs of spaces if it holds none of them and has
    /// spaces between names; a comma for a one-column header.
    pub fn sniff(header: &str) -> Delimiter {
        let counts =
            [b',', b';', b'\t', b'|'].map(|d| (header.bytes().filter(|&b| b == d).count(), d));
        let best = counts.iter().fold(
            (0, b','),
            |best, &(n, d)| if n > best.0 { (n, d) } else { best },
        );
        if best.0 > 0 {
            Delimiter::Byte(best.1)
        } else if header.split_whitespace().count() > 1 {
            Delimiter::Spaces
        } else {
            Delimiter::Byte(b',')
        }
    }

    /// How an error names it.
    pub fn describe(self) -> &'static str {
        match self {
            Delimiter::Byte(b',') => "commas",
            Delimiter::Byte(b';') => "semicolons",
            Delimiter::Byte(b'\t') => "tabs",
            Delimiter::Byte(b'|') => "`|`",
            Delimiter::Byte(_) => "one byte",
            Delimiter::Spaces => "spaces",
        }
    }
}

impl Log {
    /// Reads a log for an arm of `dof` joints from its text; `name` names it in errors. The
    /// delimiter is sniffed from the header ([`Delimiter::sniff`]).
    pub fn from_csv(name: &str, text: &str, dof: usize) -> Result<Self, LogError> {
        let fail = |m: String| LogError(format!("{name}: {m}"));
        let first = text.lines().next().unwrap_or("");
        let delimiter = Delimiter::sniff(first);
        // Space-aligned text becomes one-space-separated, which the CSV reader then splits.
        let collapsed;
        let text = match delimiter {
            Delimiter::Spaces => {
                collapsed = text
                    .lines()
                    .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
                    .collect::<Vec<_>>()
                    .join("\n");
                collapsed.as_str()
            }
            Delimiter::Byte(_) => text,
        };
        let byte = match delimiter {
            Delimiter::Byte(b) => b,
            Delimiter::Spaces => b' ',
        };
        let mut csv = csv::ReaderBuilder::new()
            .delimiter(byte)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = csv
            .headers()
            .map_err(|e| fail(format!("cannot read the header: {e}")))?
            .clone();
        let column = |c: &str| header.iter().position(|h| h == c);
        let names: Vec<&str> = header.iter().take(8).collect();
        let more = if header.len() > 8 { ", ..." } else { "" };
        let need = |c: String| {
            column(&c).ok_or_else(|| {
                fail(format!(
                    "no column `{c}` (the log needs t, q1..q{dof}, tau1..tau{dof}; its header, \
                     split at {}, has {} column{}: {}{more})",
                    delimiter.describe(),
                    header.len(),
                    if header.len() == 1 { "" } else { "s" },
                    names.join(", ")
                ))
            })
        };
        let t_col = need("t".into())?;
        // The first of `prefixes` that has a column for every joint.
        let all = |prefixes: &[&str]| -> Option<Vec<usize>> {
            prefixes.iter().find_map(|p| {
                (1..=dof)
                    .map(|j| column(&format!("{p}{j}")))
                    .collect::<Option<Vec<_>>>()
            })
        };
        // A log of `usde run` holds what the loop measured and the torque the drive applied
        // beside the plant's true state and the command: those are read when present, so that
        // the estimate is the loop's own (quantized encoders, limited torque included).
        let q_cols = match all(&["q_meas"]) {
            Some(c) => c,
            None => (1..=dof)
                .map(|j| need(format!("q{j}")))
                .collect::<Result<Vec<_>, _>>()?,
        };
        let tau_cols = match all(&["tau_applied"]) {
            Some(c) => c,
            None => (1..=dof)
                .map(|j| need(format!("tau{j}")))
                .collect::<Result<Vec<_>, _>>()?,
        };
        let qd_cols: Option<Vec<usize>> = all(&["qd_meas", "dq", "qd"]);
        let mut log = Log {
            t: Vec::new(),
            q: vec![Vec::new(); dof],
            qd: qd_cols.as_ref().map(|_| vec![Vec::new(); dof]),
            tau: vec![Vec::new(); dof],
        };
        // The file's line of each record: the reader skips blank lines.
        let lines: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, _)| i + 1)
            .skip(1)
            .collect();
        for (row, record) in csv.records().enumerate() {
            let line = lines.get(row).copied().unwrap_or(row + 2);
            let record = record.map_err(|e| fail(format!("line {line}: {e}")))?;
            let value = |c: usize| -> Result<f64, LogError> {
                let text = record.get(c).unwrap_or("");
                text.parse::<f64>().map_err(|_| {
                    fail(format!(
                        "line {line}, column `{}`: `{text}` is not a number",
                        &header[c]
                    ))
                })
            };
            log.t.push(value(t_col)?);
            for j in 0..dof {
                log.q[j].push(value(q_cols[j])?);
                log.tau[j].push(value(tau_cols[j])?);
                if let (Some(cols), Some(qd)) = (&qd_cols, &mut log.qd) {
                    qd[j].push(value(cols[j])?);
                }
            }
        }
        if log.t.len() < 2 {
            return Err(fail("needs at least two rows".into()));
        }
        Ok(log)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The estimate along a log.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// `estimate[j][i]`: joint `j` after row `i`.
    pub estimate: Vec<Vec<f64>>,
    /// The loop's status at each row (`Status::Ok` when the sample was used).
    pub status: Vec<Status>,
}

/// Runs the loop of `config` over `log` and collects its estimate. The nominal period is the
/// log's median interval; the first row's interval is taken as that period. If the log has no
/// velocities, `config.velocity` must differentiate positions (else an error).
pub fn estimate(arm: &DynArm, config: &Config, log: &Log) -> Result<Estimate, LogError> {
    let n = arm.dof();
    if log.q.len() != n {
        return Err(LogError(format!(
            "the log has {} joints, the arm {n}",
            log.q.len()
        )));
    }
    if log.qd.is_none() && matches!(config.velocity, Velocity::Measured) {
        return Err(LogError(
            "the log has no velocity columns (dq1.. or qd1..): differentiate the positions instead"
                .into(),
        ));
    }
    let mut intervals: Vec<f64> = log
        .t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if intervals.is_empty() {
        return Err(LogError("the log's time never increases".into()));
    }
    intervals.sort_by(f64::total_cmp);
    let period = intervals[intervals.len() / 2];
    // Only the estimate is kept: the loop's reference is zero and its torque unused, so no
    // tracking error or velocity is a runaway here, and the feedback gain is negligible (a
    // coarse log's period must not be refused for a controller that is not closed).
    let cfg = Config {
        period,
        gains: Some(vec![1e-12; n]),
        error_limits: Some(vec![f64::INFINITY; n]),
        velocity_limits: Some(vec![f64::INFINITY; n]),
        ..config.clone()
    };
    let mut loop_ = DynController::new(arm, &cfg).map_err(|e| LogError(e.to_string()))?;
    let zeros = vec![0.0; n];
    let (mut q, mut qd, mut applied, mut tau, mut est) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut out = Estimate {
        estimate: vec![Vec::with_capacity(log.len()); n],
        status: Vec::with_capacity(log.len()),
    };
    for i in 0..log.len() {
        for j in 0..n {
            q[j] = log.q[j][i];
            qd[j] = log.qd.as_ref().map_or(0.0, |v| v[j][i]);
            applied[j] = if i == 0 { 0.0 } else { log.tau[j][i - 1] };
        }
        let dt = if i == 0 {
            period
        } else {
            log.t[i] - log.t[i - 1]
        };
        let status = loop_
            .step(
                &q,
                &qd,
                dt,
                Some(&applied),
                &zeros,
                &zeros,
                &zeros,
                &mut tau,
            )
            .map_err(|e| LogError(e.to_string()))?;
        loop_
            .estimate(&mut est)
            .map_err(|e| LogError(e.to_string()))?;
        for (column, x) in out.estimate.iter_mut().zip(&est) {
            column.push(*x);
        }
        out.status.push(status);
    }
    Ok(out)
}

/// An interval where `|estimate|` of a joint exceeds a threshold (a contact, a collision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Joint (0-based).
    pub joint: usize,
    /// First and last time above the threshold [s].
    pub start: f64,
    pub end: f64,
    /// The largest `|estimate|` in it.
    pub peak: f64,
}

/// The intervals where `|estimate[j]|` exceeds `threshold`, per joint in time order.
pub fn above(t: &[f64], estimate: &[Vec<f64>], threshold: f64) -> Vec<Interval> {
    let mut out = Vec::new();
    for (joint, e) in estimate.iter().enumerate() {
        let mut open: Option<Interval> = None;
        for (i, &x) in e.iter().enumerate() {
            if x.abs() > threshold {
                let iv = open.get_or_insert(Interval {
                    joint,
                    start: t[i],
                    end: t[i],
                    peak: 0.0,
                });
                iv.end = t[i];
                iv.peak = iv.peak.max(x.abs());
            } else if let Some(iv) = open.take() {
                out.push(iv);
            }
        }
        out.extend(open);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const COMMAS: &str = "t,q1,q2,tau1,tau2\n0,0.1,0.2,1,2\n0.001,0.11,0.21,1.5,2.5\n";

    #[test]
    fn the_delimiter_is_the_headers() {
        assert_eq!(Delimiter::sniff("t,q1,q2"), Delimiter::Byte(b','));
        assert_eq!(Delimiter::sniff("t;q1;q2"), Delimiter::Byte(b';'));
        assert_eq!(Delimiter::sniff("t\tq1\tq2"), Delimiter::Byte(b'\t'));
        assert_eq!(Delimiter::sniff("t|q1|q2"), Delimiter::Byte(b'|'));
        assert_eq!(Delimiter::sniff("  t    q1   q2 "), Delimiter::Spaces);
        // Most wins: a semicolon log whose names hold a comma.
        assert_eq!(
            Delimiter::sniff("t;q,1;q,2;tau1;tau2"),
            Delimiter::Byte(b';')
        );
        assert_eq!(Delimiter::sniff("t"), Delimiter::Byte(b','));
    }

    /// The same log with semicolons, tabs, `|` or aligned columns (and a CRLF or a blank line)
    /// reads as the comma one.
    #[test]
    fn a_log_reads_the_same_whatever_its_delimiter() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        assert_eq!(want.tau[1], [2.0, 2.5]);
        for text in [
            COMMAS.replace(',', ";"),
            COMMAS.replace(',', "\t"),
            COMMAS.replace(',', " | "),
            COMMAS.replace(',', "   ").replace('\n', "\r\n"),
            COMMAS.replace(",", " ").replace("\n0.001", "\n\n0.001"),
        ] {
            assert_eq!(
                Log::from_csv("log", &text, 2).as_ref(),
                Ok(&want),
                "{text:?}"
            );
        }
    }

    /// A missing column names what the header has, and how it was split; a bad number its line
    /// in the file (blank lines counted).
    #[test]
    fn errors_show_the_header_as_read_and_the_files_line() {
        let e = Log::from_csv("log.csv", "time;pos1;pos2\n0;1;2\n1;1;2\n", 2).unwrap_err();
        assert_eq!(
            e.0,
            "log.csv: no column `t` (the log needs t, q1..q2, tau1..tau2; its header, split at \
             semicolons, has 3 columns: time, pos1, pos2)"
        );
        let text = COMMAS.replace("\n0.001,0.11", "\n\n0.001,x");
        let e = Log::from_csv("log.csv", &text, 2).unwrap_err();
        assert_eq!(e.0, "log.csv: line 4, column `q1`: `x` is not a number");
    }
}
