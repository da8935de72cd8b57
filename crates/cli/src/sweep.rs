//! `usde sweep`: every grid point of `usde_sim::sweep` validated first, then run on all cores
//! with one progress bar (ETA), keeping only metrics (each core steps four grid points' runs of
//! one controller together, bit for bit as alone, and drops their traces once their metrics are
//! taken, so memory stays at four traces per core). Ctrl-C stops starting new points; the
//! finished ones are written as a consistent table. Writes `sweep.csv`, the same table as `sweep.parquet`, and a
//! figure per axis, all or nothing.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::AtomicBool;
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
    writeln!(w, ",controller,joint,status,{}", METRICS.join(","))?;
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
        write!(
            w,
            ",{},{},{}",
            r.controller.name(),
            r.joint,
            r.status.name()
        )?;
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
    let text = |name: &str| {
        Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
            .with_repetition(Repetition::REQUIRED)
            .with_converted_type(ConvertedType::UTF8)
            .build()
            .map(std::sync::Arc::new)
    };
    fields.push(text("controller")?);
    fields.push(field("joint", Physical::INT64, Repetition::REQUIRED)?);
    fields.push(text("status")?);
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
            i if i == 4 + n_axes => {
                let v: Vec<ByteArray> = rows
                    .iter()
                    .map(|r| ByteArray::from(r.status.name()))
                    .collect();
                col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
            }
            i => {
                let m = METRICS[i - 5 - n_axes];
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
/// smallest and largest of those over the runs at each value of the axis. Runs that ran away or
/// diverged are kept out of the mean and band; the values where any did are the line's
/// `unstable` ones.
fn lines(axes: &[Axis], rows: &[Row], k: usize, metric: &str) -> Vec<SweepLine> {
    // (controller, point) -> (value of axis k, sum over joints, joints, whether it tracked)
    let mut runs: BTreeMap<(Kind, usize), (f64, f64, usize, bool)> = BTreeMap::new();
    for r in rows {
        let x = r.metric(metric);
        if x.is_nan() && r.status.is_ok() {
            // No such metric for this controller (PD has no estimate).
            continue;
        }
        let e =
            runs.entry((r.controller, r.point))
                .or_insert((r.values[k], 0.0, 0, r.status.is_ok()));
        e.1 += x;
        e.2 += 1;
    }
    let mut by: BTreeMap<Kind, Vec<(f64, f64, bool)>> = BTreeMap::new();
    for ((c, _), (v, sum, n, ok)) in runs {
        by.entry(c).or_default().push((v, sum / n as f64, ok));
    }
    by.into_iter()
        .map(|(controller, runs)| {
            let mut points = Vec::new();
            let mut unstable = Vec::new();
            for &v in axes[k].values.iter() {
                let here = runs.iter().filter(|r| r.0 == v);
                let at: Vec<f64> = here.clone().filter(|r| r.2).map(|r| r.1).collect();
                let failed = here.filter(|r| !r.2).count();
                if failed > 0 && !unstable.contains(&v) {
                    unstable.push(v);
                }
                if at.is_empty() || points.iter().any(|p: &(f64, f64, f64, f64)| p.0 == v) {
                    continue;
                }
                let mean = at.iter().sum::<f64>() / at.len() as f64;
                let lo = at.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = at.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                points.push((v, mean, lo, hi));
            }
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            unstable.sort_by(f64::total_cmp);
            SweepLine {
                controller,
                points,
                unstable,
            }
        })
        .collect()
}

/// One line per controller that ran away or diverged somewhere on the grid: how many of its
/// runs, and at which grid points (the first few).
fn unstable_runs(axes: &[Axis], rows: &[Row]) -> Vec<String> {
    let mut by: BTreeMap<Kind, Vec<&Row>> = BTreeMap::new();
    let mut runs: BTreeMap<Kind, usize> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.joint == 1) {
        *runs.entry(r.controller).or_default() += 1;
        if !r.status.is_ok() {
            by.entry(r.controller).or_default().push(r);
        }
    }
    by.into_iter()
        .map(|(kind, bad)| {
            let at: Vec<String> = bad
                .iter()
                .take(3)
                .map(|r| {
                    let values: Vec<String> = axes
                        .iter()
                        .zip(&r.values)
                        .map(|(a, v)| format!("{}={v}", a.path))
                        .collect();
                    let seed = r.seed.map_or(String::new(), |s| format!(" seed {s}"));
                    format!("{}{seed} ({})", values.join(" "), r.status.name())
                })
                .collect();
            let more = if bad.len() > 3 { ", ..." } else { "" };
            format!(
                "{} ran away or diverged in {} of its {} runs: {}{more}",
                kind.label(),
                bad.len(),
                runs[&kind],
                at.join(", ")
            )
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
    // The first Ctrl-C (or SIGTERM) stops the sweep with what it finished; a second ends it.
    crate::output::stop_on_signal(stop.clone());
    let progress = |n: u64| bar.inc(n);
    let result = sweep::run_points(&scenarios, &stop, &progress);
    bar.finish_and_clear();
    let (rows, finished) = result?;
    figures::register_font()?;
    let mut staging = Staging::create(out)?;
    staging.write_with("sweep.csv", |w| write_table(w, axes, &rows))?;
    let parquet = staging.path("sweep.parquet")?;
    let file = std::fs::File::create(&parquet)
        .with_context(|| format!("cannot create {}", parquet.display()))?;
    write_parquet(file, axes, &rows).context("writing sweep.parquet")?;
    let mut figs = Vec::new();
    for (k, a) in axes.iter().enumerate() {
        let panels = ["rmse_e", "max_abs_e_late", "rms_est_err"]
            .iter()
            .map(|m| (*m, lines(axes, &rows, k, m)))
            .collect();
        let linear = scenarios
            .first()
            .is_some_and(|(_, s)| s.prismatic().contains(&true));
        let fig = figures::sweep_figure(&a.path, a.is_log(), linear, panels);
        let svg = staging.path(&format!("{}.svg", fig.stem))?;
        let png = staging.path(&format!("{}.png", fig.stem))?;
        figures::render(&fig, &svg, &png)?;
        figs.push(fig);
    }
    figures::html::write_index(
        &mut staging,
        "usde sweep".into(),
        format!(
            "{} points over {}; every metric per axis, the mean over the other axes with its range.",
            rows.len(),
            axes.iter().map(|a| a.path.as_str()).collect::<Vec<_>>().join(", ")
        ),
        &figs,
        None,
        None,
    )?;
    let written = staging.commit()?;
    for line in unstable_runs(axes, &rows) {
        eprintln!(
            "warning: {line}; marked `runaway`/`diverged` in sweep.csv's status, kept out of \
             the figures' means and bands (a cross at the top of a panel)"
        );
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use usde_sim::sweep::Outcome;

    fn row(point: usize, value: f64, seed: u64, status: Outcome, rmse_e: f64) -> Row {
        Row {
            point,
            seed: Some(seed),
            values: vec![value],
            controller: Kind::Ndo,
            joint: 1,
            status,
            rmse_e,
            max_abs_e_late: rmse_e,
            rms_est_err: rmse_e,
            rms_truth: 1.0,
        }
    }

    /// A run that ran away is out of the mean and band at its value (the value is marked
    /// unstable), a diverged one (NaN metrics) too; a value where every run failed has no point.
    #[test]
    fn runs_that_failed_are_marked_not_averaged() {
        let axes = [Axis {
            path: "gains.K[1]".into(),
            values: vec![1.0, 5.0, 25.0],
        }];
        let rows = [
            row(0, 1.0, 0, Outcome::Ok, 0.1),
            row(1, 1.0, 1, Outcome::Ok, 0.3),
            row(2, 5.0, 0, Outcome::Ok, 0.05),
            row(3, 5.0, 1, Outcome::Runaway, 40.0),
            row(4, 25.0, 0, Outcome::Diverged, f64::NAN),
            row(5, 25.0, 1, Outcome::Runaway, 500.0),
        ];
        let l = lines(&axes, &rows, 0, "rmse_e");
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].points, [(1.0, 0.2, 0.1, 0.3), (5.0, 0.05, 0.05, 0.05)]);
        assert_eq!(l[0].unstable, [5.0, 25.0]);
        let warned = unstable_runs(&axes, &rows);
        assert_eq!(warned.len(), 1);
        assert!(
            warned[0].starts_with(
                "NDO ran away or diverged in 3 of its 6 runs: gains.K[1]=5 seed 1 (runaway)"
            ),
            "{}",
            warned[0]
        );
    }
}
