//! Sweeps: a scenario over the cartesian grid of some of its numeric fields, each named by its
//! TOML path (`gains.k`, `sensor.noise_std`, `plant.disturbance[0].frequency`, `gains.K[1]`),
//! times a number of noise seeds (`sensor.seed`). Every grid point is a scenario of its own,
//! validated like a file (an error names the `--set` and the value); its runs give one row per
//! controller and joint with every metric. [`run_points`] runs them on every core (with progress
//! and a stop flag); the CLI and the Python package call it.

use std::fmt;

use crate::scenario::{Kind, RunStatus, Scenario, ScenarioError};

/// One swept field and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The TOML path, dots between tables and `[i]` for an array entry.
    pub path: String,
    /// The values, in order.
    pub values: Vec<f64>,
}

impl Axis {
    /// Whether the axis reads best on a log scale: all values positive and spanning at least a
    /// factor of 20 (as a `log:` range usually does).
    pub fn is_log(&self) -> bool {
        let lo = self.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self
            .values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        self.values.iter().all(|&v| v > 0.0) && hi >= 20.0 * lo
    }
}

/// A sweep that cannot be set up, or a run that failed.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepError {
    /// A `--set` that does not parse or names no field.
    Set(String),
    /// A grid point that is not a valid scenario.
    Scenario(ScenarioError),
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Set(m) => f.write_str(m),
            SweepError::Scenario(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SweepError {}

/// Parses `PATH=V1,V2,...`, `PATH=lin:LO:HI:N` (N values from LO to HI) or
/// `PATH=log:LO:HI:N` (N values spaced evenly in log scale).
pub fn parse_axis(text: &str) -> Result<Axis, SweepError> {
    let fail = |m: String| SweepError::Set(format!("--set {text}: {m}"));
    let (path, values) = text.split_once('=').ok_or_else(|| {
        fail("expected PATH=V1,V2,... (or PATH=lin:LO:HI:N, PATH=log:LO:HI:N)".into())
    })?;
    let path = path.trim();
    if path.is_empty() {
        return Err(fail("the field path is empty".into()));
    }
    let number = |s: &str| -> Result<f64, SweepError> {
        let x: f64 = s
            .trim()
            .parse()
            .map_err(|_| fail(format!("`{}` is not a number", s.trim())))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(fail(format!("`{}` is not finite", s.trim())))
        }
    };
    let values = values.trim();
    let values = if let Some(spec) = values
        .strip_prefix("lin:")
        .or_else(|| values.strip_prefix("log:"))
    {
        let parts: Vec<&str> = spec.split(':').collect();
        let [lo, hi, n] = parts.as_slice() else {
            return Err(fail("a range is lin:LO:HI:N or log:LO:HI:N".into()));
        };
        let (lo, hi) = (number(lo)?, number(hi)?);
        let n: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|n| (2..=10_000).contains(n))
            .ok_or_else(|| {
                fail(format!(
                    "N must be a whole number from 2 to 10000, got `{n}`"
                ))
            })?;
        let log = values.starts_with("log:");
        if log && !(lo > 0.0 && hi > 0.0) {
            return Err(fail("a log range needs positive ends".into()));
        }
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                if i == 0 {
                    lo
                } else if i == n - 1 {
                    hi
                } else if log {
                    (lo.ln() + s * (hi.ln() - lo.ln())).exp()
                } else {
                    lo + s * (hi - lo)
                }
            })
            .collect()
    } else {
        values
            .split(',')
            .map(number)
            .collect::<Result<Vec<_>, _>>()?
    };
    if values.is_empty() {
        return Err(fail("no values".into()));
    }
    Ok(Axis {
        path: path.to_string(),
        values,
    })
}

/// One grid point: a value per axis, and the seed (if seeds are swept).
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Index in the grid (row order of the table).
    pub index: usize,
    /// The value of each axis.
    pub values: Vec<f64>,
    /// `sensor.seed`, if swept.
    pub seed: Option<u64>,
}

impl Point {
    /// `gains.k=0.02, seed=3`, for messages.
    pub fn describe(&self, axes: &[Axis]) -> String {
        let mut parts: Vec<String> = axes
            .iter()
            .zip(&self.values)
            .map(|(a, v)| format!("{}={v}", a.path))
            .collect();
        if let Some(s) = self.seed {
            parts.push(format!("seed={s}"));
        }
        parts.join(", ")
    }
}

/// The grid: every combination of the axes' values (the last axis varying fastest), each with
/// seeds `0..seeds` if `seeds` is given.
pub fn grid(axes: &[Axis], seeds: Option<u64>) -> Vec<Point> {
    let mut points = vec![Vec::new()];
    for a in axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                a.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(*v);
                    q
                })
            })
            .collect();
    }
    let seeds: Vec<Option<u64>> = match seeds {
        Some(n) => (0..n).map(Some).collect(),
        None => vec![None],
    };
    points
        .into_iter()
        .flat_map(|values| seeds.iter().map(move |s| (values.clone(), *s)))
        .enumerate()
        .map(|(index, (values, seed))| Point {
            index,
            values,
            seed,
        })
        .collect()
}

/// One step of a TOML path: a key, or a key and an array index.
fn steps(path: &str) -> Result<Vec<(String, Option<usize>)>, String> {
    path.split('.')
        .map(|part| match part.split_once('[') {
            None if !part.is_empty() => Ok((part.to_string(), None)),
            Some((key, rest)) if !key.is_empty() => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|i| i.parse().ok())
                    .ok_or_else(|| format!("`{part}`: expected KEY[INDEX]"))?;
                Ok((key.to_string(), Some(i)))
            }
            _ => Err(format!("`{part}` is not a field name")),
        })
        .collect()
}

/// `text` (a scenario file) with the field at `path` set to `value`, edited in place: every
/// other line stays as written, so that an error in the edited scenario names the user's own
/// line. A missing key in an existing table is added (the scenario's own validation then says
/// whether it is one); array entries must exist.
pub fn set(text: &str, path: &str, value: f64) -> Result<String, String> {
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e| format!("the scenario is not TOML: {e}"))?;
    set_in(doc.as_table_mut(), &steps(path)?, value)?;
    Ok(doc.to_string())
}

/// `slot` holding `value`, with the spacing and comments it had.
fn replace(slot: &mut toml_edit::Value, value: toml_edit::Value) {
    let decor = slot.decor().clone();
    *slot = value;
    *slot.decor_mut() = decor;
}

fn set_in(
    table: &mut dyn toml_edit::TableLike,
    steps: &[(String, Option<usize>)],
    value: f64,
) -> Result<(), String> {
    let Some(((key, index), rest)) = steps.split_first() else {
        return Ok(());
    };
    let number = || {
        if value.fract() == 0.0 && value.abs() < 9e15 && is_integer_field(key) {
            toml_edit::Value::from(value as i64)
        } else {
            toml_edit::Value::from(value)
        }
    };
    match index {
        None if rest.is_empty() => {
            match table.get_mut(key).and_then(|item| item.as_value_mut()) {
                Some(slot) => replace(slot, number()),
                None => {
                    table.insert(key, toml_edit::Item::Value(number()));
                }
            }
            Ok(())
        }
        None => {
            let next = table.entry(key).or_insert(toml_edit::table());
            let next = next
                .as_table_like_mut()
                .ok_or_else(|| format!("`{key}` is not a table"))?;
            set_in(next, rest, value)
        }
        Some(i) => {
            let not_array = || format!("`{key}` is not an array");
            let item = table.get_mut(key).ok_or_else(not_array)?;
            if let toml_edit::Item::ArrayOfTables(tables) = item {
                let len = tables.len();
                let next = tables
                    .get_mut(*i)
                    .ok_or_else(|| format!("`{key}[{i}]`: the array has {len} entries"))?;
                if rest.is_empty() {
                    return Err(format!("`{key}[{i}]` is a table, not a number"));
                }
                return set_in(next, rest, value);
            }
            let array = item.as_array_mut().ok_or_else(not_array)?;
            let len = array.len();
            let entry = array
                .get_mut(*i)
                .ok_or_else(|| format!("`{key}[{i}]`: the array has {len} entries"))?;
            if rest.is_empty() {
                replace(entry, number());
                Ok(())
            } else {
                let next = entry
                    .as_inline_table_mut()
                    .ok_or_else(|| format!("`{key}[{i}]` is not a table"))?;
                set_in(next, rest, value)
            }
        }
    }
}

/// The fields a scenario reads as whole numbers.
fn is_integer_field(key: &str) -> bool {
    matches!(key, "substeps" | "seed")
}

/// The scenario at one grid point: `text` with every axis (and the seed) set, validated.
pub fn scenario_at(
    source: &str,
    text: &str,
    read: &dyn Fn(&str) -> Result<String, String>,
    axes: &[Axis],
    point: &Point,
) -> Result<Scenario, SweepError> {
    let mut text = text.to_string();
    for (a, v) in axes.iter().zip(&point.values) {
        text = set(&text, &a.path, *v)
            .map_err(|m| SweepError::Set(format!("--set {}: {m}", a.path)))?;
    }
    if let Some(seed) = point.seed {
        text = set(&text, "sensor.seed", seed as f64).map_err(SweepError::Set)?;
    }
    let at = format!("{source} at {}", point.describe(axes));
    Scenario::from_toml_with(&at, &text, read).map_err(SweepError::Scenario)
}

/// One row of the table: a run of one controller at one grid point, one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The grid point's index.
    pub point: usize,
    /// Its seed, if swept.
    pub seed: Option<u64>,
    /// The value of each axis.
    pub values: Vec<f64>,
    /// The controller.
    pub controller: Kind,
    /// The joint (1-based).
    pub joint: usize,
    /// How the run ended (the same on each of its joints' rows).
    pub status: Outcome,
    /// RMS tracking error over the run [rad or m].
    pub rmse_e: f64,
    /// Largest |e| over the last half.
    pub max_abs_e_late: f64,
    /// RMS estimation error over [1 s, end] (NaN for PD).
    pub rms_est_err: f64,
    /// RMS of the estimated quantity over the same window (NaN for PD).
    pub rms_truth: f64,
}

/// How one run of a grid point ended. A sweep runs on past a run that ran away or diverged
/// (that is what a sweep is for: finding where a controller stops working); such runs are
/// marked, and the figures keep them out of their means and bands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// It tracked: every joint's `|q - q_d|` stayed within the runaway limit.
    Ok,
    /// It ran to the end, but some joint's `|q - q_d|` went past the runaway limit of a loop
    /// ([`defaults::RUNAWAY_ERROR_RAD`], [`defaults::RUNAWAY_ERROR_M`]): its metrics are
    /// those of a loop that lost the reference.
    ///
    /// [`defaults::RUNAWAY_ERROR_RAD`]: usde_core::compose::defaults::RUNAWAY_ERROR_RAD
    /// [`defaults::RUNAWAY_ERROR_M`]: usde_core::compose::defaults::RUNAWAY_ERROR_M
    Runaway,
    /// The simulation stopped ([`SimError`](crate::SimError)): the metrics are NaN.
    Diverged,
}

impl Outcome {
    /// The outcome of a run that ended with `status`.
    pub fn of(status: &RunStatus) -> Self {
        match status {
            RunStatus::Ok => Outcome::Ok,
            RunStatus::Runaway { .. } => Outcome::Runaway,
            RunStatus::Diverged(_) => Outcome::Diverged,
        }
    }

    /// Its name in the tables: `ok`, `runaway`, `diverged`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Ok => "ok",
            Outcome::Runaway => "runaway",
            Outcome::Diverged => "diverged",
        }
    }

    /// Whether the run tracked.
    pub fn is_ok(self) -> bool {
        self == Outcome::Ok
    }
}

/// The metric columns of a [`Row`], in table order.
pub const METRICS: [&str; 4] = ["rmse_e", "max_abs_e_late", "rms_est_err", "rms_truth"];

impl Row {
    /// The metric named as in [`METRICS`].
    pub fn metric(&self, name: &str) -> f64 {
        match name {
            "rmse_e" => self.rmse_e,
            "max_abs_e_late" => self.max_abs_e_late,
            "rms_est_err" => self.rms_est_err,
            _ => self.rms_truth,
        }
    }
}

/// Runs every controller of each grid point of `group` and returns their rows; the traces are
/// dropped as soon as their metrics are taken. The points' runs of one controller are stepped
/// in lockstep where they can be ([`Scenario::run_together`]: the same bits as one at a time).
/// `progress` is called with output samples done. A run that diverges or runs away gives rows
/// marked so ([`Outcome`]), not an error.
pub fn run_group(group: &[(Point, Scenario)], progress: &(dyn Fn(u64) + Sync)) -> Vec<Row> {
    let Some((_, first)) = group.first() else {
        return Vec::new();
    };
    let scenarios: Vec<&Scenario> = group.iter().map(|(_, s)| s).collect();
    let mut rows = Vec::new();
    // Every grid point lists the same controllers: a sweep sets numbers only.
    for &kind in first.controllers() {
        let runs = Scenario::run_together(&scenarios, kind, progress);
        for ((point, scenario), run) in group.iter().zip(runs) {
            let joints = scenario.joints();
            let status = Outcome::of(&run.status);
            let m = run.metrics;
            for j in 0..joints {
                let pick = |v: Option<&Vec<f64>>| v.map_or(f64::NAN, |v| v[j]);
                rows.push(Row {
                    point: point.index,
                    seed: point.seed,
                    values: point.values.clone(),
                    controller: kind,
                    joint: j + 1,
                    status,
                    rmse_e: pick(m.as_ref().map(|m| &m.rmse_e)),
                    max_abs_e_late: pick(m.as_ref().map(|m| &m.max_abs_e_late)),
                    rms_est_err: pick(m.as_ref().and_then(|m| m.rms_est_err.as_ref())),
                    rms_truth: pick(m.as_ref().and_then(|m| m.rms_truth.as_ref())),
                });
            }
        }
    }
    rows
}

/// Every grid point of `axes` (times `seeds`) as a validated scenario within `budget`, before
/// anything runs: the first bad point is the error, naming its `--set` and value.
pub fn prepare(
    source: &str,
    text: &str,
    read: &dyn Fn(&str) -> Result<String, String>,
    axes: &[Axis],
    seeds: Option<u64>,
    budget: &crate::Budget,
) -> Result<Vec<(Point, Scenario)>, SweepError> {
    if seeds == Some(0) {
        return Err(SweepError::Set("--seeds: must be at least 1".into()));
    }
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.path == a.path) {
            return Err(SweepError::Set(format!(
                "--set {}: the field is swept twice",
                a.path
            )));
        }
        if seeds.is_some() && a.path == "sensor.seed" {
            return Err(SweepError::Set(
                "--set sensor.seed: the seed is swept by --seeds".into(),
            ));
        }
    }
    let mut out = Vec::new();
    for p in grid(axes, seeds) {
        let s = scenario_at(source, text, read, axes, &p)?;
        if seeds.is_some() && !s.is_sampled() {
            return Err(SweepError::Set(format!(
                "--seeds: {source} runs in continuous time, where no sensor noise is drawn"
            )));
        }
        s.check_budget(budget).map_err(SweepError::Scenario)?;
        out.push((p, s));
    }
    if let Some(n) = seeds {
        if !out.iter().any(|(_, s)| s.draws_noise()) {
            return Err(SweepError::Set(format!(
                "--seeds {n}: {source} draws no random number (`sensor.noise_std` is 0), so every \
                 seed would run the same; drop --seeds, or give the sensor noise"
            )));
        }
    }
    Ok(out)
}

/// Runs every `(point, scenario)` on all cores, returning the rows of the points that ran, sorted
/// by point (then controller and joint), and how many points ran. Each core takes the next group
/// of points ([`run_group`], up to [`Scenario::LANES`] stepped together): as many groups as a
/// multiple of the cores, of sizes within one of each other ([`groups`]), so that no core idles
/// through the last round. Once `stop` is set no new group starts; the groups already running
/// finish, so the table holds whole points only. A run that diverges is a row marked so
/// ([`Outcome`]); the one error is a worker that panicked.
pub fn run_points(
    points: &[(Point, Scenario)],
    stop: &std::sync::atomic::AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<Row>, usize), SweepError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let workers = std::thread::available_parallelism()
        .map(|c| c.get())
        .unwrap_or(1)
        .min(points.len().max(1));
    let queue = Mutex::new(groups(points.len(), workers).map(|r| &points[r]));
    let done: Mutex<Vec<Row>> = Mutex::new(Vec::new());
    let finished = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let next = queue.lock().ok().and_then(|mut q| q.next());
                let Some(group) = next else { break };
                let rows = run_group(group, progress);
                if let Ok(mut d) = done.lock() {
                    d.extend(rows);
                }
                finished.fetch_add(group.len(), Ordering::SeqCst);
            });
        }
    });
    let mut rows = done
        .into_inner()
        .map_err(|_| SweepError::Set("a run panicked".into()))?;
    // The same table whatever order the cores finished in.
    rows.sort_by_key(|r| (r.point, r.controller, r.joint));
    Ok((rows, finished.into_inner()))
}

/// The groups `points` are run in, on `workers` cores, as ranges: the fewest groups of at most
/// [`Scenario::LANES`] points, rounded up to a multiple of `workers` (while there are points for
/// them), sizes differing by at most one, in order. Twelve points on two cores: four groups of
/// three (three groups of four left a core idle through the third: 1.41 times one core, not 2).
fn groups(points: usize, workers: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    let workers = workers.max(1);
    let fewest = points.div_ceil(Scenario::LANES);
    let count = fewest.div_ceil(workers).saturating_mul(workers).min(points);
    let (base, extra) = points
        .checked_div(count)
        .map_or((0, 0), |base| (base, points % count));
    (0..count).map(move |g| {
        let start = g * base + g.min(extra);
        start..start + base + usize::from(g < extra)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_groups_keep_every_core_busy_to_the_end() {
        let sizes = |points, workers| groups(points, workers).map(|r| r.len()).collect::<Vec<_>>();
        assert_eq!(sizes(12, 2), [3, 3, 3, 3]);
        assert_eq!(sizes(200, 2), [4; 50]);
        assert_eq!(sizes(4, 2), [2, 2]);
        assert_eq!(sizes(5, 2), [3, 2]);
        assert_eq!(sizes(9, 2), [3, 2, 2, 2]);
        assert_eq!(sizes(3, 4), [1, 1, 1]);
        assert_eq!(sizes(1, 1), [1]);
        assert_eq!(sizes(0, 1), Vec::<usize>::new());
        // Every point once, in order, in groups the lanes can take.
        for points in 0..60 {
            for workers in 1..5 {
                let all: Vec<usize> = groups(points, workers).flatten().collect();
                assert_eq!(
                    all,
                    (0..points).collect::<Vec<_>>(),
                    "{points} on {workers}"
                );
                let n = groups(points, workers).count();
                assert!(sizes(points, workers)
                    .iter()
                    .all(|&s| (1..=Scenario::LANES).contains(&s)));
                // A multiple of the cores, unless there are fewer points than that.
                assert!(
                    n % workers == 0 || n == points,
                    "{points} on {workers}: {n}"
                );
            }
        }
    }

    #[test]
    fn axes_parse_lists_and_ranges_and_name_what_is_wrong() {
        assert_eq!(
            parse_axis("gains.k=0.01, 0.02").unwrap().values,
            [0.01, 0.02]
        );
        assert_eq!(
            parse_axis("gains.k=lin:1:2:3").unwrap().values,
            [1.0, 1.5, 2.0]
        );
        let log = parse_axis("gains.k=log:0.001:0.1:3").unwrap().values;
        assert_eq!((log[0], log[2]), (0.001, 0.1));
        assert!((log[1] - 0.01).abs() < 1e-15);
        for (bad, expect) in [
            ("gains.k", "expected PATH=V1"),
            ("=1", "path is empty"),
            ("gains.k=1,x", "`x` is not a number"),
            ("gains.k=1,inf", "not finite"),
            ("gains.k=log:0:1:3", "positive ends"),
            ("gains.k=lin:0:1:1", "from 2 to 10000"),
            ("gains.k=lin:0:1", "lin:LO:HI:N"),
        ] {
            let e = parse_axis(bad).unwrap_err().to_string();
            assert!(
                e.contains(expect) && e.starts_with(&format!("--set {bad}")),
                "{e}"
            );
        }
    }

    #[test]
    fn axes_spanning_a_factor_of_20_or_more_read_on_a_log_scale() {
        let log = |t: &str| parse_axis(t).unwrap().is_log();
        assert!(log("gains.k=log:0.001:0.1:5"));
        assert!(log("gains.k=0.005,0.01,0.1"));
        assert!(!log("gains.k=lin:0.01:0.1:5"));
        assert!(!log("gains.k=-1,1,100"));
        assert!(!log("gains.k=0,1,100"));
    }

    #[test]
    fn set_reaches_tables_arrays_and_missing_keys() {
        let text =
            "a = 1\n[gains]\nk = 0.3\nK = [1.0, 2.0]\n[[plant.disturbance]]\nfrequency = 3.0\n";
        let out: toml::Table = set(text, "gains.K[1]", 5.0).unwrap().parse().unwrap();
        assert_eq!(out["gains"]["K"][1].as_float(), Some(5.0));
        let out: toml::Table = set(text, "plant.disturbance[0].frequency", 2.5)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            out["plant"]["disturbance"][0]["frequency"].as_float(),
            Some(2.5)
        );
        let out: toml::Table = set(text, "sensor.seed", 3.0).unwrap().parse().unwrap();
        assert_eq!(
            out["sensor"]["seed"].as_integer(),
            Some(3),
            "a new table, and a whole number"
        );
        assert!(set(text, "gains.K[2]", 1.0)
            .unwrap_err()
            .contains("the array has 2 entries"));
        assert!(set(text, "a.b", 1.0)
            .unwrap_err()
            .contains("`a` is not a table"));
        assert!(set(text, "gains..k", 1.0)
            .unwrap_err()
            .contains("not a field name"));
        // Edited in place: the other lines, comments included, stay as written.
        let text = "# top\n[gains]\nk = 0.3   # the filter\nK = [1.0, 2.0]\n";
        assert_eq!(
            set(text, "gains.k", 0.05).unwrap(),
            "# top\n[gains]\nk = 0.05   # the filter\nK = [1.0, 2.0]\n"
        );
        assert_eq!(
            set(text, "gains.K[0]", 4.0).unwrap(),
            "# top\n[gains]\nk = 0.3   # the filter\nK = [4.0, 2.0]\n"
        );
    }

    #[test]
    fn the_grid_is_the_product_times_the_seeds() {
        let axes = [
            parse_axis("a=1,2").unwrap(),
            parse_axis("b=10,20,30").unwrap(),
        ];
        let g = grid(&axes, Some(2));
        assert_eq!(g.len(), 12);
        assert_eq!((g[0].values.clone(), g[0].seed), (vec![1.0, 10.0], Some(0)));
        assert_eq!(
            (g[11].values.clone(), g[11].seed),
            (vec![2.0, 30.0], Some(1))
        );
        assert!(g.iter().enumerate().all(|(i, p)| p.index == i));
    }
}
