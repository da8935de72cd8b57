//! The text reader: one delimited file in a [`Layout`] into a [`Log`].

use std::collections::BTreeMap;

use super::layout::per_joint;
use super::*;

/// The header as read, for errors.
struct Fields<'a> {
    names: Option<&'a csv::StringRecord>,
    width: usize,
    delimiter: Delimiter,
}

impl Fields<'_> {
    fn describe(&self) -> String {
        match self.names {
            Some(h) => {
                let names: Vec<&str> = h.iter().take(8).collect();
                let more = if h.len() > 8 { ", ..." } else { "" };
                format!(
                    "its header, split at {}, has {} column{}: {}{more}",
                    self.delimiter.describe(),
                    h.len(),
                    if h.len() == 1 { "" } else { "s" },
                    names.join(", ")
                )
            }
            None => format!(
                "it has no header and {} columns split at {}",
                self.width,
                self.delimiter.describe()
            ),
        }
    }

    fn position(&self, name: &str) -> Option<usize> {
        self.names.and_then(|h| h.iter().position(|c| c == name))
    }

    /// The 0-based columns of `sel` for `count` values (the joints, or 1 for time).
    fn resolve(
        &self,
        what: &str,
        sel: &Columns,
        count: usize,
        joints: &[String],
    ) -> Result<Vec<usize>, String> {
        let cols: Vec<usize> = match sel {
            Columns::Numbers(n) => {
                if let Some(bad) = n.iter().find(|&&c| c > self.width) {
                    return Err(format!(
                        "`{what}`: column {bad} is past the last ({})",
                        self.width
                    ));
                }
                n.iter().map(|c| c - 1).collect()
            }
            Columns::Names(names) => {
                if self.names.is_none() {
                    return Err(format!(
                        "`{what}`: {} names columns, but {}: choose them by number (1 is the first)",
                        names.join(", "),
                        self.describe()
                    ));
                }
                names
                    .iter()
                    .map(|c| {
                        self.position(c).ok_or_else(|| {
                            format!("`{what}`: no column `{c}` ({})", self.describe())
                        })
                    })
                    .collect::<Result<_, _>>()?
            }
            Columns::Pattern(p) => {
                let Some(h) = self.names else {
                    return Err(format!(
                        "`{what}`: the pattern `{p}` needs a header, but {}",
                        self.describe()
                    ));
                };
                let (pre, post) = p.split_once('*').unwrap_or((p, ""));
                let matched: Vec<(usize, &str)> = h
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| {
                        c.len() >= pre.len() + post.len() && c.starts_with(pre) && c.ends_with(post)
                    })
                    .map(|(i, c)| (i, &c[pre.len()..c.len() - post.len()]))
                    .filter(|(_, star)| !star.is_empty())
                    .collect();
                let numbered: Option<BTreeMap<u64, usize>> = matched
                    .iter()
                    .map(|(i, s)| s.parse::<u64>().ok().map(|n| (n, *i)))
                    .collect();
                let ordered: Vec<usize> = match numbered {
                    Some(by) if by.len() == matched.len() => by.into_values().collect(),
                    _ => {
                        // By joint name, in the arm's order.
                        let by_name: Option<Vec<usize>> = joints
                            .iter()
                            .map(|j| matched.iter().find(|(_, s)| s == j).map(|(i, _)| *i))
                            .collect();
                        match by_name {
                            Some(v) if matched.len() == joints.len() => v,
                            _ => matched.iter().map(|(i, _)| *i).collect(),
                        }
                    }
                };
                if ordered.len() != count {
                    let names: Vec<&str> = matched.iter().map(|(i, _)| &h[*i]).collect();
                    return Err(format!(
                        "`{what}`: the pattern `{p}` matches {} column{} ({}), the arm has {count} joint{}",
                        names.len(),
                        if names.len() == 1 { "" } else { "s" },
                        if names.is_empty() { "none".to_string() } else { names.join(", ") },
                        if count == 1 { "" } else { "s" }
                    ));
                }
                ordered
            }
        };
        if cols.len() != count {
            return Err(format!(
                "`{what}` names {} column{}, the arm has {count} joint{}",
                cols.len(),
                if cols.len() == 1 { "" } else { "s" },
                if count == 1 { "" } else { "s" }
            ));
        }
        Ok(cols)
    }
}

/// A signal's 0-based columns, and each joint's scale and offset.
type Mapped = (Vec<usize>, Vec<f64>, Vec<f64>);

/// `text` as the CSV reader takes it, with its delimiter byte: the layout's delimiter, else
/// the one sniffed from the first non-empty line; space-aligned text becomes one-space-separated.
pub(super) fn delimited<'a>(
    text: &'a str,
    layout: &Layout,
) -> (std::borrow::Cow<'a, str>, u8, Delimiter) {
    let first = first_line(text);
    let delimiter = layout.delimiter.unwrap_or_else(|| Delimiter::sniff(first));
    match delimiter {
        Delimiter::Byte(b) => (text.into(), b, delimiter),
        Delimiter::Spaces => {
            let collapsed = text
                .lines()
                .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
                .collect::<Vec<_>>()
                .join("\n");
            (collapsed.into(), b' ', delimiter)
        }
    }
}

/// The first line of `text` that is not blank.
pub(super) fn first_line(text: &str) -> &str {
    text.lines().find(|l| !l.trim().is_empty()).unwrap_or("")
}

impl Log {
    /// Reads a log in the default layout for an arm of `dof` joints; `name` names it in errors.
    pub fn from_csv(name: &str, text: &str, dof: usize) -> Result<Self, LogError> {
        let joints: Vec<String> = (1..=dof).map(|j| format!("joint_{j}")).collect();
        Log::read(name, text, &joints, &Layout::default())
    }

    /// Reads a log for an arm whose joints are named `joints` (the names a pattern's `*` may
    /// stand for), in `layout`; `name` names it in errors.
    pub fn read(
        name: &str,
        text: &str,
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        let fail = |m: String| LogError(format!("{name}: {m}"));
        if layout.topic.is_some() {
            return Err(fail("`topic` is for MCAP bags; this log is text".into()));
        }
        let dof = joints.len();
        let first = first_line(text);
        let (text, byte, delimiter) = delimited(text, layout);
        let text = text.as_ref();
        let split = |line: &str| -> Vec<String> {
            csv::ReaderBuilder::new()
                .delimiter(byte)
                .has_headers(false)
                .trim(csv::Trim::All)
                .from_reader(line.as_bytes())
                .records()
                .next()
                .and_then(Result::ok)
                .map(|r| r.iter().map(String::from).collect())
                .unwrap_or_default()
        };
        let first_fields = split(first.trim());
        let has_header = match layout.header {
            Header::Present => true,
            Header::Absent => false,
            Header::Detect => !first_fields.iter().all(|f| f.parse::<f64>().is_ok()),
        };
        let mut csv = csv::ReaderBuilder::new()
            .delimiter(byte)
            .has_headers(has_header)
            .flexible(false)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = if has_header {
            Some(
                csv.headers()
                    .map_err(|e| fail(format!("cannot read the header: {e}")))?
                    .clone(),
            )
        } else {
            None
        };
        let fields = Fields {
            names: header.as_ref(),
            width: first_fields.len(),
            delimiter,
        };
        let needs = format!("t, q1..q{dof}, tau1..tau{dof}");
        // The default layout's columns: `prefixes[0]1..` if all there, else the next prefix.
        let numbered = |prefixes: &[&str]| -> Option<Vec<usize>> {
            prefixes.iter().find_map(|p| {
                (1..=dof)
                    .map(|j| fields.position(&format!("{p}{j}")))
                    .collect::<Option<Vec<_>>>()
            })
        };
        let default = |prefixes: &[&str], what: &str| -> Result<Vec<usize>, LogError> {
            if header.is_none() {
                return Err(fail(format!(
                    "`{what}`: {}; say which columns hold what by number (for instance \
                     --columns 't=1, q=2..{}, tau={}..{}')",
                    fields.describe(),
                    dof + 1,
                    dof + 2,
                    2 * dof + 1
                )));
            }
            numbered(prefixes).ok_or_else(|| {
                let last = prefixes[prefixes.len() - 1];
                let missing = (1..=dof)
                    .map(|j| format!("{last}{j}"))
                    .find(|c| fields.position(c).is_none())
                    .unwrap_or_default();
                fail(format!(
                    "no column `{missing}` (the log needs {needs}, or a layout naming its columns; {})",
                    fields.describe()
                ))
            })
        };
        // A signal's columns and affine map.
        let signal = |what: &str,
                      s: &Option<Signal>,
                      prefixes: &[&str],
                      required: bool|
         -> Result<Option<Mapped>, LogError> {
            let cols = match s {
                Some(Signal {
                    columns: Columns::Names(n),
                    ..
                }) if n.is_empty() => {
                    if required {
                        Some(default(prefixes, what)?)
                    } else {
                        numbered(prefixes)
                    }
                }
                Some(s) => Some(
                    fields
                        .resolve(what, &s.columns, dof, joints)
                        .map_err(fail)?,
                ),
                None if required => Some(default(prefixes, what)?),
                None => numbered(prefixes),
            };
            let Some(cols) = cols else { return Ok(None) };
            let (scale, offset) = match s {
                Some(s) => (
                    per_joint(&format!("{what}_scale"), &s.scale, dof).map_err(fail)?,
                    per_joint(&format!("{what}_offset"), &s.offset, dof).map_err(fail)?,
                ),
                None => (vec![1.0; dof], vec![0.0; dof]),
            };
            Ok(Some((cols, scale, offset)))
        };
        let time: Result<(Option<usize>, TimeUnit, f64), LogError> = match &layout.time {
            Some(Time::Rate(r)) => Ok((None, TimeUnit::S, *r)),
            Some(Time::Column(c, unit)) => {
                let col = fields.resolve("t", c, 1, joints).map_err(fail)?;
                Ok((Some(col[0]), *unit, 0.0))
            }
            None => {
                if header.is_none() {
                    Err(fail(format!(
                        "`t`: {}; say which columns hold what by number (for instance --columns \
                         't=1, q=2..{}, tau={}..{}'), with rate=HZ for a log without time",
                        fields.describe(),
                        dof + 1,
                        dof + 2,
                        2 * dof + 1
                    )))
                } else {
                    let col = fields.position("t").ok_or_else(|| {
                        fail(format!(
                            "no column `t` (the log needs {needs}, or a layout naming its columns; {})",
                            fields.describe()
                        ))
                    })?;
                    Ok((Some(col), TimeUnit::S, 0.0))
                }
            }
        };
        let (t_col, unit, rate) = time?;
        let (q_cols, q_scale, q_offset) =
            signal("q", &layout.q, &["q_meas", "q"], true)?.unwrap_or_default();
        let (tau_cols, tau_scale, tau_offset) =
            signal("tau", &layout.tau, &["tau_applied", "tau"], true)?.unwrap_or_default();
        let qd = signal(
            "dq",
            &layout.dq,
            &["qd_meas", "dq", "qd"],
            layout.dq.is_some(),
        )?;
        // No column holds two signals (the time column taken as q1, say).
        let mut owner: Vec<(usize, String)> = Vec::new();
        let named = |cols: &[usize], what: &str| -> Vec<(usize, String)> {
            match cols {
                [c] if what == "t" => vec![(*c, "t".to_string())],
                _ => cols
                    .iter()
                    .enumerate()
                    .map(|(j, c)| (*c, format!("{what} of joint `{}`", joints[j])))
                    .collect(),
            }
        };
        let mut claims = t_col.map(|c| named(&[c], "t")).unwrap_or_default();
        claims.extend(named(&q_cols, "q"));
        claims.extend(named(&tau_cols, "tau"));
        if let Some((cols, ..)) = &qd {
            claims.extend(named(cols, "dq"));
        }
        for (c, what) in claims {
            if let Some((_, first)) = owner.iter().find(|(o, _)| *o == c) {
                return Err(fail(format!(
                    "column {} is both {first} and {what}: each column holds one signal",
                    column_name_of(header.as_ref(), c)
                )));
            }
            owner.push((c, what));
        }
        // A log of more joints than the arm's, read by the default names: refused, not cut.
        if layout.q.is_none() && layout.tau.is_none() {
            let more = ["q_meas", "q", "tau_applied", "tau"]
                .iter()
                .map(|p| format!("{p}{}", dof + 1))
                .find(|c| fields.position(c).is_some());
            if let Some(c) = more {
                return Err(fail(format!(
                    "it has a column `{c}`: a log of more joints than the arm's {dof} ({}); give \
                     the arm it was recorded on, or a layout naming the columns to use",
                    joints.join(", ")
                )));
            }
        }
        // The file's line of each record: the reader skips blank lines.
        let lines: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, _)| i + 1)
            .skip(usize::from(has_header))
            .collect();
        // Each column sized once for the file's rows (a column grown by doubling would hold
        // up to twice a long log).
        let rows = lines.len();
        let mut log = Log {
            t: Vec::with_capacity(rows),
            q: crate::columns(dof, rows),
            qd: qd.as_ref().map(|_| crate::columns(dof, rows)),
            tau: crate::columns(dof, rows),
            lines: Vec::new(),
            row: "line",
        };
        let column_name = |c: usize| column_name_of(header.as_ref(), c);
        // A time in ms, us or ns counts from the first row, in integers when both are (exact
        // where an epoch in ns has more digits than an f64 holds).
        let mut t0: Option<(Option<i64>, f64)> = None;
        for (row, record) in csv.records().enumerate() {
            let line = lines.get(row).copied().unwrap_or(row + 1);
            let record = record.map_err(|e| fail(format!("line {line}: {e}")))?;
            let value = |c: usize| -> Result<f64, LogError> {
                let text = record.get(c).unwrap_or("");
                text.parse::<f64>().map_err(|_| {
                    fail(format!(
                        "line {line}, column {}: `{text}` is not a number",
                        column_name(c)
                    ))
                })
            };
            let t = match t_col {
                None => row as f64 / rate,
                Some(c) if unit == TimeUnit::S => value(c)?,
                Some(c) => {
                    let raw = value(c)?;
                    let int = record.get(c).and_then(|s| s.parse::<i64>().ok());
                    let (i0, f0) = *t0.get_or_insert((int, raw));
                    match (int, i0) {
                        (Some(i), Some(i0)) => (i - i0) as f64 * unit.seconds(),
                        _ => (raw - f0) * unit.seconds(),
                    }
                }
            };
            log.t.push(t);
            for j in 0..dof {
                log.q[j].push(value(q_cols[j])? * q_scale[j] + q_offset[j]);
                log.tau[j].push(value(tau_cols[j])? * tau_scale[j] + tau_offset[j]);
                if let (Some((cols, scale, offset)), Some(v)) = (&qd, &mut log.qd) {
                    v[j].push(value(cols[j])? * scale[j] + offset[j]);
                }
            }
        }
        // The lines of the records read (a quoted field over several lines is past the
        // count: its row number then).
        let mut lines = lines;
        let n = log.t.len();
        lines.truncate(n);
        for row in lines.len()..n {
            lines.push(row + 1);
        }
        log.lines = lines;
        log.check(&fail)?;
        Ok(log)
    }
}

/// Column `c` (0-based) as a message names it: its header name, else its number from 1.
fn column_name_of(header: Option<&csv::StringRecord>, c: usize) -> String {
    match header.and_then(|h| h.get(c)) {
        Some(name) => format!("`{name}`"),
        None => format!("{}", c + 1),
    }
}
