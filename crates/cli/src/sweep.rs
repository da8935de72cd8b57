//! `usde sweep`: every grid point of `usde_sim::sweep` validated first, then run on all cores
//! with one progress bar (ETA), keeping only metrics (the traces are dropped per run, so memory
//! stays at one trace per core). Ctrl-C stops starting new points; the finished ones are
//! written as a consistent table. Writes `sweep.csv`, the same table as `sweep.parquet`, and a
//! figure per axis, all or nothing.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use usde_sim::sweep::{self, Axis, Row, METRICS};
use usde_sim::{Budget, Kind};

use crate::figures::{self, SweepLine};
use crate::output::Staging;

/// The table, as CSV: a header, then one line per row; NaN (no estimate, PD) is empty.
fn write_table(w: &mut dyn Write, axes: &[Axis], rows: &[Row]) -> std::io::Result<()> {
    write!(w, "point,seed")?;
    for a in axes {
        write!(w, ",{}", a.path)?;
    }
    writeln!(w, ",controller,joint,{}", METRICS.join(","))?;
    for r in rows {
        write!(
            w,
            "{},{}",
            r.point,
            r.seed.map_or(String::new(), |s| s.to_string())
        )?;
        for v in &r.values {
            write!(w, ",{v}")?;
        }
        write!(w, ",{},{}", r.controller.name(), r.joint)?;
        for m in METRICS {
            let x = r.metric(m);
            if x.is_nan() {
                write!(w, ",")?;
            } else {
                write!(w, ",{x}")?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}

/// The table as Parquet (uncompressed, one row group): the columns of sweep.csv, `seed` and the
/// metrics nullable (null where the CSV is empty).
fn write_parquet(file: std::fs::File, axes: &[Axis], rows: &[Row]) -> Result<()> {
    use parquet::basic::{ConvertedType, Repetition, Type as Physical};
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let field = |name: &str, t: Physical, rep: Repetition| {
        Type::primitive_type_builder(name, t)
            .with_repetition(rep)
            .build()
            .map(std::sync::Arc::new)
    };
    let mut fields = vec![
        field("point", Physical::INT64, Repetition::REQUIRED)?,
        field("seed", Physical::INT64, Repetition::OPTIONAL)?,
    ];
    for a in axes {
        fields.push(field(&a.path, Physical::DOUBLE, Repetition::REQUIRED)?);
    }
    fields.push(std::sync::Arc::new(
        Type::primitive_type_builder("controller", Physical::BYTE_ARRAY)
            .with_repetition(Repetition::REQUIRED)
            .with_converted_type(ConvertedType::UTF8)
            .build()?,
    ));
    fields.push(field("joint", Physical::INT64, Repetition::REQUIRED)?);
    for m in METRICS {
        fields.push(field(m, Physical::DOUBLE, Repetition::OPTIONAL)?);
    }
    let schema = std::sync::Arc::new(
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()?,
    );
    let props = std::sync::Arc::new(WriterProperties::builder().build());
    let mut writer = SerializedFileWriter::new(file, schema, props)?;
    let mut group = writer.next_row_group()?;
    let mut index = 0;
    while let Some(mut col) = group.next_column()? {
        let n_axes = axes.len();
        match index {
            0 => {
                let v: Vec<i64> = rows.iter().map(|r| r.point as i64).collect();
                col.typed::<Int64Type>().write_batch(&v, None, None)?;
            }
            1 => {
                let v: Vec<i64> = rows
                    .iter()
                    .filter_map(|r| r.seed.map(|s| s as i64))
                    .collect();
                let def: Vec<i16> = rows.iter().map(|r| i16::from(r.seed.is_some())).collect();
                col.typed::<Int64Type>().write_batch(&v, Some(&def), None)?;
            }
            i if i < 2 + n_axes => {
                let v: Vec<f64> = rows.iter().map(|r| r.values[i - 2]).collect();
                col.typed::<DoubleType>().write_batch(&v, None, None)?;
            }
            i if i == 2 + n_axes => {
                let v: Vec<ByteArray> = rows
                    .iter()
                    .map(|r| ByteArray::from(r.controller.name()))
                    .collect();
                col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
            }
            i if i == 3 + n_axes => {
                let v: Vec<i64> = rows.iter().map(|r| r.joint as i64).collect();
                col.typed::<Int64Type>().write_batch(&v, None, None)?;
            }
            i => {
                let m = METRICS[i - 4 - n_axes];
                let v: Vec<f64> = rows
                    .iter()
                    .map(|r| r.metric(m))
                    .filter(|x| !x.is_nan())
                    .collect();
                let def: Vec<i16> = rows
                    .iter()
                    .map(|r| i16::from(!r.metric(m).is_nan()))
                    .collect();
                col.typed::<DoubleType>()
                    .write_batch(&v, Some(&def), None)?;
            }
        }
        col.close()?;
        index += 1;
    }
    group.close()?;
    writer.close()?;
    Ok(())
}

/// For axis `k` and a metric: per controller, the mean over joints of each run, then the mean,
/// smallest and largest of those over the runs at each value of the axis.
fn lines(axes: &[Axis], rows: &[Row], k: usize, metric: &str) -> Vec<SweepLine> {
    // (controller, point) -> (value of axis k, sum over joints, joints)
    let mut runs: BTreeMap<(Kind, usize), (f64, f64, usize)> = BTreeMap::new();
    for r in rows {
        let x = r.metric(metric);
        if x.is_nan() {
            continue;
        }
        let e = runs
            .entry((r.controller, r.point))
            .or_insert((r.values[k], 0.0, 0));
        e.1 += x;
        e.2 += 1;
    }
    let mut by: BTreeMap<Kind, Vec<(f64, f64)>> = BTreeMap::new();
    for ((c, _), (v, sum, n)) in runs {
        by.entry(c).or_default().push((v, sum / n as f64));
    }
    by.into_iter()
        .map(|(controller, mut runs)| {
            runs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut points = Vec::new();
            for v in axes[k].values.iter() {
                let at: Vec<f64> = runs.iter().filter(|r| r.0 == *v).map(|r| r.1).collect();
                if at.is_empty() {
                    continue;
                }
                let mean = at.iter().sum::<f64>() / at.len() as f64;
                let lo = at.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = at.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                points.push((*v, mean, lo, hi));
            }
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            points.dedup_by(|a, b| a.0 == b.0);
            SweepLine { controller, points }
        })
        .collect()
}

/// Runs the sweep and writes its outputs; returns the summary line.
pub fn run(
    file: &Path,
    axes: &[Axis],
    seeds: Option<u64>,
    out: &Path,
    budget: &Budget,
) -> Result<String> {
    let text = usde_urdf::read_text(file)
        .with_context(|| format!("cannot read scenario {}", file.display()))?;
    let source = file.display().to_string();
    let read = usde_sim::files_beside(&file.display().to_string());
    let scenarios = sweep::prepare(&source, &text, &read, axes, seeds, budget)?;
    let total: u64 = scenarios
        .iter()
        .map(|(_, s)| s.output_samples() * s.controllers().len() as u64)
        .sum();
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% (ETA {eta}) {msg}",
        )
        .expect("valid template"),
    );
    bar.set_message(format!("{} runs", scenarios.len()));
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be set (a test harness, a library caller): then Ctrl-C just
        // ends the process as usual.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let progress = |n: u64| bar.inc(n);
    let result = sweep::run_points(&scenarios, axes, &stop, &progress);
    bar.finish_and_clear();
    let (rows, finished) = result?;
    figures::register_font()?;
    let mut staging = Staging::create(out)?;
    staging.write_with("sweep.csv", |w| write_table(w, axes, &rows))?;
    let parquet = staging.path("sweep.parquet")?;
    let file = std::fs::File::create(&parquet)
        .with_context(|| format!("cannot create {}", parquet.display()))?;
    write_parquet(file, axes, &rows).context("writing sweep.parquet")?;
    for (k, a) in axes.iter().enumerate() {
        let panels = ["rmse_e", "max_abs_e_late", "rms_est_err"]
            .iter()
            .map(|m| (m.to_string(), lines(axes, &rows, k, m)))
            .collect();
        let fig = figures::sweep_figure(&a.path, a.is_log(), panels);
        let svg = staging.path(&format!("{}.svg", fig.stem))?;
        let png = staging.path(&format!("{}.png", fig.stem))?;
        figures::render(&fig, &svg, &png)?;
    }
    let written = staging.commit()?;
    let interrupted = if finished < scenarios.len() {
        format!(
            " (interrupted: {finished} of {} points ran)",
            scenarios.len()
        )
    } else {
        String::new()
    };
    Ok(format!(
        "{finished} points, {} rows; wrote {written} files to {}{interrupted}",
        rows.len(),
        out.display()
    ))
}
