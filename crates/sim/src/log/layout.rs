//! The layout grammar: how a robot's own log names its columns, units and delimiter ([`Layout`],
//! read from TOML).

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

    pub(super) fn seconds(self) -> f64 {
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

/// The most columns a layout may name by number (a robot's log has tens to hundreds): a range
/// beyond it is refused before anything is allocated for it.
pub const MAX_COLUMNS: usize = 10_000;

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
pub(super) fn columns(v: &toml::Value) -> Result<Columns, String> {
    let number = |i: i64| -> Result<usize, String> {
        let n = usize::try_from(i)
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| format!("column {i}: columns are numbered from 1"))?;
        if n > MAX_COLUMNS {
            return Err(format!(
                "column {i}: a log has at most {MAX_COLUMNS} columns"
            ));
        }
        Ok(n)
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
pub(super) fn numbers(v: &toml::Value) -> Result<Vec<f64>, String> {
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

/// Each joint's scale or offset from a signal's list (one for all, or one per joint).
pub(super) fn per_joint(what: &str, v: &[f64], dof: usize) -> Result<Vec<f64>, String> {
    match v.len() {
        1 => Ok(vec![v[0]; dof]),
        n if n == dof => Ok(v.to_vec()),
        n => Err(format!(
            "`{what}` has {n} values: give one, or one per joint ({dof})"
        )),
    }
}
