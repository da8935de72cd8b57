//! Reading a robot's log: delimited text as robots write it, into time, positions, velocities
//! and torques per joint.
//!
//! **Default layout** (what `usde run` writes): a header with `t` \[s\], `q1..qn`, `tau1..taun`
//! and optionally `dq1..dqn` or `qd1..qdn`; where the log holds `q_meas1..`, `qd_meas1..` and
//! `tau_applied1..` (what the loop measured, the velocity it used, the torque the drive applied)
//! those are read instead. Other columns are ignored.
//!
//! **A robot's own layout** ([`Layout`]): each signal's columns by name, by a pattern (`pos_*`,
//! where `*` stands for a joint's number or its name in the arm), or by column number (1 is the
//! first; `2..7` a range); a scale and offset per signal or per joint (a motor current times the
//! drive's torque constant is a torque); time in s, ms, us or ns, or no time column and a rate;
//! a header or none (a first line of numbers is data). As a one-line spec,
//! `t=time, t_unit=ms, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.12`, or as a TOML file with the
//! same keys ([`Layout::from_toml`]).
//!
//! The delimiter is the header's: a comma, semicolon, tab or `|`, whichever the first line holds
//! most of, or runs of spaces where it holds none of them ([`Delimiter::sniff`]), unless the
//! layout names one.
//!
//! **ROS 2 bags**: `sensor_msgs/msg/JointState` from an MCAP file, joints matched by name
//! ([`bag`]); [`Log::open`] tells a bag from text by its first bytes.
//!
//! Time is kept as it is: jitter and gaps stay in the log (the estimator steps with each row's
//! own interval); [`Log::timing`] reports the rows whose time does not advance and the gaps, each
//! with its line in the file.

use std::collections::BTreeMap;

pub mod bag;

pub use bag::{is_mcap, JOINT_STATE};

/// The largest log file read \[bytes\]: a robot's log is far larger than a URDF or a scenario
/// (ten minutes at 1 kHz of a 7-joint arm is about 250 MB of text).
pub const MAX_LOG_BYTES: u64 = 1 << 30;

/// The bytes of the log file at `path`, refused (without reading on) beyond [`MAX_LOG_BYTES`].
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_LOG_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_LOG_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} GiB", MAX_LOG_BYTES >> 30),
        ));
    }
    Ok(bytes)
}

/// A log read from text, column-major (`q[j][i]` is joint `j` at row `i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// Time \[s\]: as logged when in seconds; from the first row when logged in ms, us or ns
    /// (a robot's clock often counts from the epoch, where f64 seconds lose the nanoseconds).
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities, if the log has them.
    pub qd: Option<Vec<Vec<f64>>>,
    /// The torque applied from each row to the next.
    pub tau: Vec<Vec<f64>>,
    /// Each row's place in the file (1 is the first): its line in a text log, its message
    /// number on the topic in a bag.
    pub lines: Vec<usize>,
    /// What [`Log::lines`] count: "line" or "message".
    pub row: &'static str,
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
    /// The delimiter of a log whose first line is `line`: the one of `,`, `;`, tab and `|` it
    /// holds most of (a comma on a tie), or runs of spaces if it holds none of them and has
    /// spaces between fields; a comma for a one-field line.
    pub fn sniff(line: &str) -> Delimiter {
        let counts =
            [b',', b';', b'\t', b'|'].map(|d| (line.bytes().filter(|&b| b == d).count(), d));
        let best = counts.iter().fold(
            (0, b','),
            |best, &(n, d)| if n > best.0 { (n, d) } else { best },
        );
        if best.0 > 0 {
            Delimiter::Byte(best.1)
        } else if line.split_whitespace().count() > 1 {
            Delimiter::Spaces
        } else {
            Delimiter::Byte(b',')
        }
    }

    /// The delimiter a layout names: `comma`, `semicolon`, `tab`, `pipe` or `spaces`, or the
    /// character itself.
    pub fn parse(name: &str) -> Result<Delimiter, String> {
        Ok(match name {
            "comma" | "," => Delimiter::Byte(b','),
            "semicolon" | ";" => Delimiter::Byte(b';'),
            "tab" | "\t" => Delimiter::Byte(b'\t'),
            "pipe" | "|" => Delimiter::Byte(b'|'),
            "spaces" | "space" | " " => Delimiter::Spaces,
            other => {
                return Err(format!(
                    "`{other}` is no delimiter: comma, semicolon, tab, pipe or spaces"
                ))
            }
        })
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

/// Which columns hold a signal.
#[derive(Debug, Clone, PartialEq)]
pub enum Columns {
    /// By name, one per joint (or the one time column).
    Names(Vec<String>),
    /// The columns whose names match a pattern with one `*`, ordered by what the `*` stands
    /// for: a number (so `pos_0..pos_5` and `pos_1..pos_6` both work) or a joint's name (in
    /// the arm's order).
    Pattern(String),
    /// By column number, 1 being the first.
    Numbers(Vec<usize>),
}

impl Columns {
    /// Whether it leaves the choice to the default layout (a signal given only a scale).
    pub fn is_default(&self) -> bool {
        matches!(self, Columns::Names(n) if n.is_empty())
    }
}

/// One signal: its columns and the affine map from what is logged to the SI value.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    pub columns: Columns,
    /// `value = logged x scale + offset`: one entry for every joint, or one per joint.
    pub scale: Vec<f64>,
    pub offset: Vec<f64>,
}

impl Signal {
    fn new(columns: Columns) -> Self {
        Signal {
            columns,
            scale: vec![1.0],
            offset: vec![0.0],
        }
    }
}

/// The unit of a logged time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeUnit {
    S,
    Ms,
    Us,
    Ns,
}

impl TimeUnit {
    fn parse(name: &str) -> Result<TimeUnit, String> {
        Ok(match name {
            "s" => TimeUnit::S,
            "ms" => TimeUnit::Ms,
            "us" => TimeUnit::Us,
            "ns" => TimeUnit::Ns,
            other => return Err(format!("`{other}` is no time unit: s, ms, us or ns")),
        })
    }

    fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
            TimeUnit::Ns => 1e-9,
        }
    }
}

/// Where a log's time comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Time {
    /// A column, in a unit.
    Column(Columns, TimeUnit),
    /// No time column: the rows are `1 / rate` seconds apart.
    Rate(f64),
}

/// Whether the log's first line names its columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Header {
    /// A first line whose fields are all numbers is data, else it is the header.
    Detect,
    Present,
    Absent,
}

/// How to read a log. `None` in a field is the default layout's choice for it (see the module
/// doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub header: Header,
    pub delimiter: Option<Delimiter>,
    pub time: Option<Time>,
    pub q: Option<Signal>,
    pub dq: Option<Signal>,
    pub tau: Option<Signal>,
    /// A bag's topic (needed when it has `JointState` on several).
    pub topic: Option<String>,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            header: Header::Detect,
            delimiter: None,
            time: None,
            q: None,
            dq: None,
            tau: None,
            topic: None,
        }
    }
}

/// The keys of a layout, in the order the docs list them.
const KEYS: [&str; 15] = [
    "topic",
    "header",
    "delimiter",
    "t",
    "t_unit",
    "rate",
    "q",
    "dq",
    "tau",
    "q_scale",
    "q_offset",
    "dq_scale",
    "dq_offset",
    "tau_scale",
    "tau_offset",
];

impl Layout {
    /// A layout from a one-line spec: `key=value` pairs separated by commas, with the keys of
    /// [`Layout::from_toml`] (`t=time, q=pos_*, dq=vel_*, tau=eff_*, tau_scale=0.12`). A value
    /// is a name, a pattern with `*`, a column number or a range of them (`2..7`), or a number
    /// for the scales, offsets and rate.
    pub fn from_spec(spec: &str) -> Result<Layout, String> {
        let mut table = toml::Table::new();
        for pair in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| format!("`{pair}`: expected key=value"))?;
            let (key, value) = (key.trim(), value.trim());
            let number = |v: &str| v.parse::<f64>().ok().map(toml::Value::Float);
            let value = if matches!(key, "t" | "q" | "dq" | "tau") {
                toml::Value::String(value.to_string())
            } else if key.ends_with("_scale") || key.ends_with("_offset") {
                // One number, or one per joint separated by spaces.
                let each: Option<Vec<toml::Value>> = value.split_whitespace().map(number).collect();
                match each {
                    Some(mut v) if v.len() == 1 => v.remove(0),
                    Some(v) if !v.is_empty() => toml::Value::Array(v),
                    _ => toml::Value::String(value.to_string()),
                }
            } else {
                number(value).unwrap_or_else(|| toml::Value::String(value.to_string()))
            };
            if table.insert(key.to_string(), value).is_some() {
                return Err(format!("`{key}` is given twice"));
            }
        }
        Layout::from_table(&table)
    }

    /// A layout from a TOML file's text: `header` (true or false; detected if left out),
    /// `delimiter` ("comma", "semicolon", "tab", "pipe", "spaces"; sniffed if left out), `t` (a
    /// name or column number), `t_unit` ("s", "ms", "us", "ns"), `rate` [rows per second, for a
    /// log without time], `q`, `dq`, `tau` (a pattern, a list of names or of column numbers, or
    /// a table `{ columns = ..., scale = ..., offset = ... }`), and `q_scale`, `tau_offset`, ...
    /// (a number, or one per joint).
    pub fn from_toml(text: &str) -> Result<Layout, String> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        Layout::from_table(&table)
    }

    /// A layout from a TOML table with the keys of [`Layout::from_toml`] (a binding's dict).
    pub fn from_table(table: &toml::Table) -> Result<Layout, String> {
        if let Some(key) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(format!(
                "unknown key `{key}` (the keys are {})",
                KEYS.join(", ")
            ));
        }
        let field = |key: &str, e: String| format!("`{key}`: {e}");
        let text = |key: &str| -> Result<Option<&str>, String> {
            match table.get(key) {
                None => Ok(None),
                Some(toml::Value::String(s)) => Ok(Some(s.as_str())),
                Some(other) => Err(field(key, format!("expected a string, got {other}"))),
            }
        };
        let header = match table.get("header") {
            None => Header::Detect,
            Some(toml::Value::Boolean(true)) => Header::Present,
            Some(toml::Value::Boolean(false)) => Header::Absent,
            Some(toml::Value::String(s)) => match s.as_str() {
                "yes" | "true" => Header::Present,
                "no" | "false" | "none" => Header::Absent,
                other => return Err(field("header", format!("`{other}`: expected yes or no"))),
            },
            Some(other) => {
                return Err(field(
                    "header",
                    format!("expected true or false, got {other}"),
                ))
            }
        };
        let mut layout = Layout {
            header,
            ..Layout::default()
        };
        layout.topic = text("topic")?.map(String::from);
        layout.delimiter = text("delimiter")?
            .map(Delimiter::parse)
            .transpose()
            .map_err(|e| field("delimiter", e))?;
        let unit = text("t_unit")?
            .map(TimeUnit::parse)
            .transpose()
            .map_err(|e| field("t_unit", e))?;
        let rate = match table.get("rate") {
            None => None,
            Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
                Some(r) if r > 0.0 && r.is_finite() => Some(r),
                _ => {
                    return Err(field(
                        "rate",
                        format!("expected rows per second > 0, got {v}"),
                    ))
                }
            },
        };
        layout.time = match (table.get("t"), rate) {
            (Some(_), Some(_)) => {
                return Err(
                    "`t` and `rate` are both given: a log has a time column or a rate".into(),
                )
            }
            (None, Some(r)) => {
                if unit.is_some() {
                    return Err("`t_unit` without `t`: a rate is in rows per second".into());
                }
                Some(Time::Rate(r))
            }
            (Some(v), None) => {
                let c = columns(v).map_err(|e| field("t", e))?;
                Some(Time::Column(c, unit.unwrap_or(TimeUnit::S)))
            }
            (None, None) => unit.map(|u| Time::Column(Columns::Names(vec!["t".into()]), u)),
        };
        for (name, slot) in [
            ("q", &mut layout.q),
            ("dq", &mut layout.dq),
            ("tau", &mut layout.tau),
        ] {
            let mut signal = match table.get(name) {
                None => None,
                Some(toml::Value::Table(t)) => {
                    if let Some(k) = t
                        .keys()
                        .find(|k| !["columns", "scale", "offset"].contains(&k.as_str()))
                    {
                        return Err(field(
                            name,
                            format!("unknown key `{k}` (columns, scale, offset)"),
                        ));
                    }
                    let c = t
                        .get("columns")
                        .ok_or_else(|| field(name, "the table needs `columns`".into()))?;
                    let mut s = Signal::new(columns(c).map_err(|e| field(name, e))?);
                    if let Some(v) = t.get("scale") {
                        s.scale = numbers(v).map_err(|e| field(&format!("{name}.scale"), e))?;
                    }
                    if let Some(v) = t.get("offset") {
                        s.offset = numbers(v).map_err(|e| field(&format!("{name}.offset"), e))?;
                    }
                    Some(s)
                }
                Some(v) => Some(Signal::new(columns(v).map_err(|e| field(name, e))?)),
            };
            for (suffix, scale) in [("scale", true), ("offset", false)] {
                let key = format!("{name}_{suffix}");
                if let Some(v) = table.get(&key) {
                    let values = numbers(v).map_err(|e| field(&key, e))?;
                    // A scale without columns scales the default layout's.
                    let s = signal.get_or_insert_with(|| Signal::new(Columns::Names(Vec::new())));
                    if scale {
                        s.scale = values;
                    } else {
                        s.offset = values;
                    }
                }
            }
            *slot = signal;
        }
        Ok(layout)
    }
}

/// A column selector from a layout value.
fn columns(v: &toml::Value) -> Result<Columns, String> {
    let number = |i: i64| -> Result<usize, String> {
        usize::try_from(i)
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| format!("column {i}: columns are numbered from 1"))
    };
    match v {
        toml::Value::Integer(i) => Ok(Columns::Numbers(vec![number(*i)?])),
        toml::Value::String(s) if s.contains('*') => {
            if s.matches('*').count() > 1 {
                return Err(format!("`{s}`: a pattern has one `*`"));
            }
            Ok(Columns::Pattern(s.clone()))
        }
        toml::Value::String(s) => {
            if let Some((a, b)) = s.split_once("..") {
                if let (Ok(a), Ok(b)) = (a.trim().parse::<i64>(), b.trim().parse::<i64>()) {
                    let (a, b) = (number(a)?, number(b)?);
                    if b < a {
                        return Err(format!("`{s}`: the range runs backwards"));
                    }
                    return Ok(Columns::Numbers((a..=b).collect()));
                }
            }
            match s.parse::<i64>() {
                Ok(i) => Ok(Columns::Numbers(vec![number(i)?])),
                Err(_) => Ok(Columns::Names(vec![s.clone()])),
            }
        }
        toml::Value::Array(items) => {
            if items.iter().all(|x| x.is_integer()) {
                items
                    .iter()
                    .map(|x| number(x.as_integer().unwrap_or(0)))
                    .collect::<Result<_, _>>()
                    .map(Columns::Numbers)
            } else if items.iter().all(|x| x.is_str()) {
                Ok(Columns::Names(
                    items
                        .iter()
                        .filter_map(|x| x.as_str())
                        .map(String::from)
                        .collect(),
                ))
            } else {
                Err("a list is of names or of column numbers, not both".into())
            }
        }
        other => Err(format!(
            "expected a name, a pattern, a column number or a list, got {other}"
        )),
    }
}

/// One finite number or a list of them.
fn numbers(v: &toml::Value) -> Result<Vec<f64>, String> {
    let one = |x: &toml::Value| -> Result<f64, String> {
        x.as_float()
            .or_else(|| x.as_integer().map(|i| i as f64))
            .filter(|f| f.is_finite())
            .ok_or_else(|| format!("expected a finite number, got {x}"))
    };
    match v {
        toml::Value::Array(items) => items.iter().map(one).collect(),
        x => Ok(vec![one(x)?]),
    }
}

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

/// Each joint's scale or offset from a signal's list (one for all, or one per joint).
fn per_joint(what: &str, v: &[f64], dof: usize) -> Result<Vec<f64>, String> {
    match v.len() {
        1 => Ok(vec![v[0]; dof]),
        n if n == dof => Ok(v.to_vec()),
        n => Err(format!(
            "`{what}` has {n} values: give one, or one per joint ({dof})"
        )),
    }
}

/// `text` as the CSV reader takes it, with its delimiter byte: the layout's delimiter, else
/// the one sniffed from the first non-empty line; space-aligned text becomes one-space-separated.
fn delimited<'a>(text: &'a str, layout: &Layout) -> (std::borrow::Cow<'a, str>, u8, Delimiter) {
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
fn first_line(text: &str) -> &str {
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
        // The file's line of each record: the reader skips blank lines.
        let lines: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, _)| i + 1)
            .skip(usize::from(has_header))
            .collect();
        let mut log = Log {
            t: Vec::new(),
            q: vec![Vec::new(); dof],
            qd: qd.as_ref().map(|_| vec![Vec::new(); dof]),
            tau: vec![Vec::new(); dof],
            lines: Vec::new(),
            row: "line",
        };
        let column_name = |c: usize| match &header {
            Some(h) => format!("`{}`", &h[c]),
            None => format!("{}", c + 1),
        };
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
            log.lines.push(line);
            for j in 0..dof {
                log.q[j].push(value(q_cols[j])? * q_scale[j] + q_offset[j]);
                log.tau[j].push(value(tau_cols[j])? * tau_scale[j] + tau_offset[j]);
                if let (Some((cols, scale, offset)), Some(v)) = (&qd, &mut log.qd) {
                    v[j].push(value(cols[j])? * scale[j] + offset[j]);
                }
            }
        }
        log.check(&fail)?;
        Ok(log)
    }

    /// Reads a log a robot wrote as several text files, one per signal or group of signals,
    /// from one loop: each file `(name, text)` has a header and the same rows, with the same
    /// time column (the layout's `t`, else `t`) row for row; their columns are joined and read
    /// as one file in `layout`. A time column is kept once; any other name in two files is an
    /// error, as are files of different lengths or times.
    pub fn read_files(
        files: &[(String, String)],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if files.len() == 1 {
            return Log::read(&files[0].0, &files[0].1, joints, layout);
        }
        let all: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
        let joined = all.join(" + ");
        let time = match &layout.time {
            None => "t".to_string(),
            Some(Time::Column(Columns::Names(n), _)) if n.len() == 1 => n[0].clone(),
            Some(_) => {
                return Err(LogError(format!(
                    "{joined}: several files are joined on a time column named in each (`t` or \
                     the layout's t=NAME), not on a rate or a column number"
                )))
            }
        };
        let mut header: Vec<String> = Vec::new();
        let mut rows: Vec<Vec<String>> = Vec::new();
        // The time of each row as the first file has it, and where.
        let mut times: Vec<(f64, usize)> = Vec::new();
        for (k, (name, text)) in files.iter().enumerate() {
            let fail = |m: String| LogError(format!("{name}: {m}"));
            let (body, byte, _) = delimited(text, layout);
            let body = body.as_ref();
            let mut csv = csv::ReaderBuilder::new()
                .delimiter(byte)
                .trim(csv::Trim::All)
                .from_reader(body.as_bytes());
            let names: Vec<String> = csv
                .headers()
                .map_err(|e| fail(format!("cannot read the header: {e}")))?
                .iter()
                .map(String::from)
                .collect();
            let t_col = names.iter().position(|n| *n == time).ok_or_else(|| {
                fail(format!(
                    "no time column `{time}`: joined files each need it (its header: {})",
                    names.join(", ")
                ))
            })?;
            for (c, n) in names.iter().enumerate() {
                if c != t_col && header.contains(n) {
                    return Err(fail(format!(
                        "column `{n}` is also in an earlier file: joined files name each column once"
                    )));
                }
            }
            let lines: Vec<usize> = text
                .lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
                .map(|(i, _)| i + 1)
                .skip(1)
                .collect();
            let mut count = 0;
            for (r, record) in csv.records().enumerate() {
                let line = lines.get(r).copied().unwrap_or(r + 2);
                let record = record.map_err(|e| fail(format!("line {line}: {e}")))?;
                let t: f64 = record
                    .get(t_col)
                    .unwrap_or("")
                    .parse()
                    .map_err(|_| fail(format!("line {line}, column `{time}`: not a number")))?;
                if k == 0 {
                    times.push((t, line));
                    rows.push(record.iter().map(String::from).collect());
                } else {
                    let Some(&(t0, line0)) = times.get(r) else {
                        return Err(fail(format!(
                            "it has more rows than {} ({}): joined files have the same rows",
                            files[0].0,
                            times.len()
                        )));
                    };
                    if (t - t0).abs() > 1e-9 * t0.abs().max(1.0) {
                        return Err(fail(format!(
                            "line {line}: t = {t}, but {} has t = {t0} on its line {line0}: joined \
                             files have the same times row for row",
                            files[0].0
                        )));
                    }
                    rows[r].extend(
                        record
                            .iter()
                            .enumerate()
                            .filter(|(c, _)| *c != t_col)
                            .map(|(_, v)| v.to_string()),
                    );
                }
                count += 1;
            }
            if k > 0 && count != times.len() {
                return Err(fail(format!(
                    "it has {count} rows, {} has {}: joined files have the same rows",
                    files[0].0,
                    times.len()
                )));
            }
            header.extend(
                names
                    .into_iter()
                    .enumerate()
                    .filter(|(c, _)| k == 0 || *c != t_col)
                    .map(|(_, n)| n),
            );
        }
        // One comma-separated table (fields that hold a comma quoted), read as one file.
        let field = |f: &str| {
            if f.contains([',', '"']) {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.to_string()
            }
        };
        let mut text = header
            .iter()
            .map(|h| field(h))
            .collect::<Vec<_>>()
            .join(",");
        text.push('\n');
        for r in &rows {
            text.push_str(&r.iter().map(|v| field(v)).collect::<Vec<_>>().join(","));
            text.push('\n');
        }
        let merged = Layout {
            delimiter: Some(Delimiter::Byte(b',')),
            header: Header::Present,
            ..layout.clone()
        };
        let mut log = Log::read(&joined, &text, joints, &merged)?;
        // Rows are placed by the first file's lines.
        log.lines = times.iter().map(|t| t.1).collect();
        Ok(log)
    }

    /// Reads a log from a file's bytes: an MCAP bag ([`Log::from_mcap`]) if they start as one,
    /// else text ([`Log::read`]).
    pub fn open(
        name: &str,
        bytes: &[u8],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if is_mcap(bytes) {
            return Log::from_mcap(name, bytes, joints, layout);
        }
        let text = std::str::from_utf8(bytes).map_err(|e| {
            LogError(format!(
                "{name}: neither an MCAP bag nor UTF-8 text (byte {} is not)",
                e.valid_up_to()
            ))
        })?;
        Log::read(name, text, joints, layout)
    }

    /// Reads one log from the bytes of its files `(name, bytes)`: one file as [`Log::open`]
    /// reads it, several as text files of one loop joined on time ([`Log::read_files`]).
    pub fn open_files(
        files: Vec<(String, Vec<u8>)>,
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if let [(name, bytes)] = files.as_slice() {
            return Log::open(name, bytes, joints, layout);
        }
        let mut texts = Vec::new();
        for (name, bytes) in files {
            if is_mcap(&bytes) {
                return Err(LogError(format!(
                    "{name}: a bag is a log of its own; several files of one log are text files joined on time"
                )));
            }
            let text = String::from_utf8(bytes)
                .map_err(|_| LogError(format!("{name}: not UTF-8 text")))?;
            texts.push((name, text));
        }
        Log::read_files(&texts, joints, layout)
    }

    /// What every log must be: two rows, and a time that advances somewhere.
    fn check(&self, fail: &dyn Fn(String) -> LogError) -> Result<(), LogError> {
        if self.t.len() < 2 {
            return Err(fail("needs at least two rows".into()));
        }
        if !self.t.windows(2).any(|w| w[1] > w[0]) {
            return Err(fail("the log's time never increases".into()));
        }
        Ok(())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// What is odd about the log's timing, a line each (at most `max`, then how many more):
    /// rows whose time does not advance (a duplicate or a step back; the estimator skips them)
    /// and gaps of more than five median intervals, each with its line in the file (or its
    /// message in a bag).
    pub fn timing(&self, max: usize) -> Vec<String> {
        let mut dt: Vec<f64> = self
            .t
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        dt.sort_by(f64::total_cmp);
        let median = dt.get(dt.len() / 2).copied().unwrap_or(0.0);
        let mut out = Vec::new();
        for i in 1..self.t.len() {
            let d = self.t[i] - self.t[i - 1];
            let line = format!(
                "{} {}",
                self.row,
                self.lines.get(i).copied().unwrap_or(i + 1)
            );
            if d.is_nan() || d <= 0.0 {
                let what = if d == 0.0 {
                    "repeats"
                } else {
                    "goes back from"
                };
                out.push(format!(
                    "{line}: t = {} s {what} the previous row's {} s (the row is skipped)",
                    seconds(self.t[i]),
                    seconds(self.t[i - 1])
                ));
            } else if median > 0.0 && d > 5.0 * median {
                out.push(format!(
                    "{line}: a gap of {d:.4e} s after t = {} s ({:.1} median intervals)",
                    seconds(self.t[i - 1]),
                    d / median
                ));
            }
        }
        if out.len() > max {
            let more = out.len() - max;
            out.truncate(max);
            out.push(format!("... and {more} more"));
        }
        out
    }
}

/// A time for people: to the nanosecond, without trailing zeros.
fn seconds(t: f64) -> String {
    let s = format!("{t:.9}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    const COMMAS: &str = "t,q1,q2,tau1,tau2\n0,0.1,0.2,1,2\n0.001,0.11,0.21,1.5,2.5\n";

    fn joints(n: usize) -> Vec<String> {
        (1..=n).map(|j| format!("joint_{j}")).collect()
    }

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
        assert_eq!(want.lines, [2, 3]);
        for text in [
            COMMAS.replace(',', ";"),
            COMMAS.replace(',', "\t"),
            COMMAS.replace(',', " | "),
            COMMAS.replace(',', "   ").replace('\n', "\r\n"),
        ] {
            assert_eq!(
                Log::from_csv("log", &text, 2).as_ref(),
                Ok(&want),
                "{text:?}"
            );
        }
        let blank = COMMAS.replace(',', " ").replace("\n0.001", "\n\n0.001");
        assert_eq!(Log::from_csv("log", &blank, 2).unwrap().lines, [2, 4]);
    }

    /// A missing column names what the header has, and how it was split; a bad number its line
    /// in the file (blank lines counted).
    #[test]
    fn errors_show_the_header_as_read_and_the_files_line() {
        let e = Log::from_csv("log.csv", "time;pos1;pos2\n0;1;2\n1;1;2\n", 2).unwrap_err();
        assert_eq!(
            e.0,
            "log.csv: no column `t` (the log needs t, q1..q2, tau1..tau2, or a layout naming its \
             columns; its header, split at semicolons, has 3 columns: time, pos1, pos2)"
        );
        let text = COMMAS.replace("\n0.001,0.11", "\n\n0.001,x");
        let e = Log::from_csv("log.csv", &text, 2).unwrap_err();
        assert_eq!(e.0, "log.csv: line 4, column `q1`: `x` is not a number");
    }

    /// A robot's own names by pattern (0-based numbers, or the arm's joint names), a motor
    /// current times a torque constant, time in ms from an epoch, read as the default layout's.
    #[test]
    fn a_layout_maps_a_robots_columns_onto_the_signals() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let robot = "stamp_ms;pos_0;pos_1;cur_0;cur_1;temp\n\
                     1734000000000;0.1;0.2;10;20;40\n\
                     1734000000001;0.11;0.21;15;25;40\n";
        let layout =
            Layout::from_spec("t=stamp_ms, t_unit=ms, q=pos_*, tau=cur_*, tau_scale=0.1").unwrap();
        let got = Log::read("log", robot, &joints(2), &layout).unwrap();
        assert_eq!(got.q, want.q);
        assert_eq!(got.t, [0.0, 1e-3]);
        for (a, b) in got.tau.iter().flatten().zip(want.tau.iter().flatten()) {
            assert!((a - b).abs() < 1e-15, "{a} {b}");
        }
        // By joint name, in the arm's order whatever the file's; a scale per joint.
        let named =
            "t,tau_elbow,tau_shoulder,q_shoulder,q_elbow\n0,2,1,0.1,0.2\n0.001,2.5,1.5,0.11,0.21\n";
        let arm = vec!["shoulder".to_string(), "elbow".to_string()];
        let layout =
            Layout::from_toml("q = \"q_*\"\ntau = { columns = \"tau_*\", scale = [1.0, 1.0] }")
                .unwrap();
        assert_eq!(Log::read("log", named, &arm, &layout).unwrap(), want);
    }

    /// No header: columns by number, time from a rate; the first line of numbers is data.
    #[test]
    fn a_log_without_a_header_is_read_by_column_number() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let bare = "0.1 0.2 1 2\n0.11 0.21 1.5 2.5\n";
        let layout = Layout::from_spec("rate=1000, q=1..2, tau=3..4").unwrap();
        let got = Log::read("log", bare, &joints(2), &layout).unwrap();
        assert_eq!(
            (got.q.clone(), got.tau.clone()),
            (want.q.clone(), want.tau.clone())
        );
        assert_eq!(got.t, [0.0, 1e-3]);
        assert_eq!(got.lines, [1, 2]);
        // The default layout says what to do.
        let e = Log::read("log", bare, &joints(2), &Layout::default()).unwrap_err();
        assert!(
            e.0.contains("it has no header and 4 columns split at spaces")
                && e.0.contains("--columns"),
            "{e}"
        );
        let e = Log::read(
            "log",
            bare,
            &joints(2),
            &Layout::from_spec("rate=1000, q=pos_*, tau=3..4").unwrap(),
        )
        .unwrap_err();
        assert!(e.0.contains("the pattern `pos_*` needs a header"), "{e}");
    }

    /// Bad layouts are named by key; a pattern that matches the wrong number of columns lists
    /// what it matched.
    #[test]
    fn a_bad_layout_names_its_key() {
        let e = |s: &str| Layout::from_spec(s).unwrap_err();
        assert!(e("q=pos_*, volts=3").contains("unknown key `volts`"));
        assert!(e("t=time, rate=500").contains("both given"));
        assert!(e("t_unit=hours").contains("`hours` is no time unit"));
        assert!(e("q=0..3").contains("numbered from 1"));
        assert!(e("q=a*b*").contains("one `*`"));
        assert!(e("rate=-1").contains("`rate`"));
        assert!(e("q").contains("key=value"));
        assert!(Layout::from_toml("q = [1, \"a\"]")
            .unwrap_err()
            .contains("not both"));
        let text = "t,pos_1,pos_2,pos_3,tau1,tau2\n0,0,0,0,0,0\n1,0,0,0,0,0\n";
        let layout = Layout::from_spec("q=pos_*").unwrap();
        let err = Log::read("log", text, &joints(2), &layout).unwrap_err();
        assert_eq!(
            err.0,
            "log: `q`: the pattern `pos_*` matches 3 columns (pos_1, pos_2, pos_3), the arm has 2 joints"
        );
        assert!(e("tau_scale=1 x").contains("`tau_scale`: expected a finite number"));
        let three = Layout::from_spec("tau_scale=1 2 3").unwrap();
        let err = Log::read("log", COMMAS, &joints(2), &three).unwrap_err();
        assert!(
            err.0
                .contains("`tau_scale` has 3 values: give one, or one per joint (2)"),
            "{err}"
        );
    }

    /// Timestamps that repeat or go back, and gaps, are reported with their lines.
    #[test]
    fn odd_timing_is_reported_with_its_line() {
        let text = "t,q1,tau1\n0,0,0\n0.001,0,0\n0.001,0,0\n0.002,0,0\n0.0015,0,0\n0.003,0,0\n0.05,0,0\n0.051,0,0\n";
        let log = Log::from_csv("log", text, 1).unwrap();
        assert_eq!(
            log.timing(10),
            [
                "line 4: t = 0.001 s repeats the previous row's 0.001 s (the row is skipped)",
                "line 6: t = 0.0015 s goes back from the previous row's 0.002 s (the row is skipped)",
                "line 8: a gap of 4.7000e-2 s after t = 0.003 s (47.0 median intervals)",
            ]
        );
        assert_eq!(log.timing(1)[1], "... and 2 more");
        assert!(Log::from_csv("log", COMMAS, 2)
            .unwrap()
            .timing(10)
            .is_empty());
    }

    /// A robot that writes one file per signal from one loop: the files are joined on their
    /// time column; other lengths, times or a name in two files are named errors.
    #[test]
    fn files_of_one_signal_each_are_joined_on_time() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let q = (
            "q.csv".to_string(),
            "t;q1;q2\n0;0.1;0.2\n0.001;0.11;0.21\n".to_string(),
        );
        let tau = (
            "tau.csv".to_string(),
            "t,tau1,tau2\n0,1,2\n0.001,1.5,2.5\n".to_string(),
        );
        let got =
            Log::read_files(&[q.clone(), tau.clone()], &joints(2), &Layout::default()).unwrap();
        assert_eq!(got, want);
        let shifted = (
            "tau.csv".to_string(),
            "t,tau1,tau2\n0,1,2\n0.002,1.5,2.5\n".to_string(),
        );
        let e = Log::read_files(&[q.clone(), shifted], &joints(2), &Layout::default()).unwrap_err();
        assert_eq!(
            e.0,
            "tau.csv: line 3: t = 0.002, but q.csv has t = 0.001 on its line 3: joined files have \
             the same times row for row"
        );
        let short = ("tau.csv".to_string(), "t,tau1,tau2\n0,1,2\n".to_string());
        let e = Log::read_files(&[q.clone(), short], &joints(2), &Layout::default()).unwrap_err();
        assert!(e.0.contains("it has 1 rows, q.csv has 2"), "{e}");
        let twice = ("more.csv".to_string(), "t,q1\n0,0\n0.001,0\n".to_string());
        let e = Log::read_files(&[q, tau, twice], &joints(2), &Layout::default()).unwrap_err();
        assert!(
            e.0.contains("column `q1` is also in an earlier file"),
            "{e}"
        );
    }
}
