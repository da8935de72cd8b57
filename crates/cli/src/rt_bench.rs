//! `usde rt-bench`: a controller on a real-time thread at a fixed rate (`usde_cli::rt`), with a
//! progress bar, and its report: `rt-bench.json`, `rt-bench.md` and the histograms
//! `rt-bench.svg`/`.png`, all or nothing.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use anyhow::{anyhow, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use usde_cli::args::ArmArgs;
use usde_cli::rt::{self, Distribution, Granted, Options, Record, Summary};
use usde_core::compose::Kind;
use usde_core::dynamic::DynController;

use crate::figures::{self, HistogramPanel};
use crate::output::Staging;

/// What `usde rt-bench` was asked.
pub struct Request<'a> {
    pub arm: &'a ArmArgs,
    pub estimator: Kind,
    pub options: Options,
    pub out: &'a Path,
}

#[derive(Serialize)]
struct Figures {
    min: u64,
    mean: f64,
    p50: u64,
    p99: u64,
    p99_9: u64,
    p99_99: u64,
    max: u64,
}

impl From<Distribution> for Figures {
    fn from(d: Distribution) -> Self {
        Self {
            min: d.min,
            mean: d.mean,
            p50: d.p50,
            p99: d.p99,
            p99_9: d.p999,
            p99_99: d.p9999,
            max: d.max,
        }
    }
}

#[derive(Serialize)]
struct Asked {
    asked: bool,
    granted: bool,
    detail: String,
}

fn asked<T>(r: &Option<Result<T, String>>, granted: impl Fn(&T) -> String) -> Asked {
    match r {
        None => Asked {
            asked: false,
            granted: false,
            detail: "not asked".into(),
        },
        Some(Ok(v)) => Asked {
            asked: true,
            granted: true,
            detail: granted(v),
        },
        Some(Err(e)) => Asked {
            asked: true,
            granted: false,
            detail: e.clone(),
        },
    }
}

#[derive(Serialize)]
struct Report {
    format_version: u32,
    arm: String,
    joints: Vec<String>,
    estimator: &'static str,
    rate_hz: f64,
    period_ns: u64,
    ticks: usize,
    warmup_ticks: usize,
    budget_ns: u64,
    spin_ns: u64,
    sched_fifo: Asked,
    memory_locked: Asked,
    cpu: Asked,
    clock_read_pair_ns: u64,
    /// The step's own cost, two clock reads included.
    step_ns: Figures,
    /// When the thread woke minus the deadline it slept to.
    wake_latency_ns: Figures,
    /// Between consecutive wake-ups.
    period_measured_ns: Figures,
    overruns: u64,
    longest_overrun_streak: u64,
    missed_deadlines: u64,
    allocations: u64,
    max_allocations_per_tick: u32,
    rejected_ticks: u64,
}

fn granted_line(name: &str, a: &Asked) -> String {
    match (a.asked, a.granted) {
        (false, _) => format!("{name}: not asked"),
        (true, true) => format!("{name}: granted ({})", a.detail),
        (true, false) => format!("{name}: refused ({})", a.detail),
    }
}

fn us(ns: u64) -> String {
    format!("{:.2}", ns as f64 / 1e3)
}

fn markdown(r: &Report) -> String {
    let mut s = format!(
        "# rt-bench: {} on {} ({} joints)\n\n{} ticks at {} Hz after {} warm-up ticks; budget {} us after each deadline; {}.\n\n",
        r.estimator,
        r.arm,
        r.joints.len(),
        r.ticks,
        r.rate_hz,
        r.warmup_ticks,
        us(r.budget_ns),
        if r.spin_ns == 0 {
            "sleeping to each deadline".to_string()
        } else {
            format!("waking {} us early and spinning to each deadline", us(r.spin_ns))
        }
    );
    for line in [
        granted_line("SCHED_FIFO", &r.sched_fifo),
        granted_line("mlockall", &r.memory_locked),
        granted_line("CPU pinning", &r.cpu),
    ] {
        s += &format!("- {line}\n");
    }
    s += &format!(
        "- a pair of clock reads costs {} ns (included in the step's figures)\n\n",
        r.clock_read_pair_ns
    );
    s += "| us | min | mean | p50 | p99 | p99.9 | p99.99 | max |\n|---|---|---|---|---|---|---|---|\n";
    for (name, f) in [
        ("step (the controller's own cost)", &r.step_ns),
        ("wake-up latency (the machine's)", &r.wake_latency_ns),
        ("period between wake-ups", &r.period_measured_ns),
    ] {
        s += &format!(
            "| {name} | {} | {:.2} | {} | {} | {} | {} | {} |\n",
            us(f.min),
            f.mean / 1e3,
            us(f.p50),
            us(f.p99),
            us(f.p99_9),
            us(f.p99_99),
            us(f.max)
        );
    }
    s += &format!(
        "\nOverruns of the budget: {} (longest streak {}); deadlines missed: {}; allocations in the step: {} (at most {} in a tick); rejected ticks: {}.\n",
        r.overruns,
        r.longest_overrun_streak,
        r.missed_deadlines,
        r.allocations,
        r.max_allocations_per_tick,
        r.rejected_ticks
    );
    s
}

fn panel(title: &str, values: &[u64], d: &Distribution, budget: Option<u64>) -> HistogramPanel {
    const PER_DECADE: usize = 20;
    let half = 0.5 / PER_DECADE as f64;
    let bins = rt::log_histogram(values, PER_DECADE)
        .into_iter()
        .map(|(centre, c)| {
            let (lo, hi) = (centre * 10f64.powf(-half), centre * 10f64.powf(half));
            (lo / 1e3, hi / 1e3, c)
        })
        .collect();
    let mut marks: Vec<(String, f64)> = [
        ("p50", d.p50),
        ("p99", d.p99),
        ("p99.99", d.p9999),
        ("max", d.max),
    ]
    .into_iter()
    .map(|(name, v)| (format!("{name} {} us", us(v)), v.max(1) as f64 / 1e3))
    .collect();
    if let Some(b) = budget {
        marks.push((format!("budget {} us", us(b)), b as f64 / 1e3));
    }
    HistogramPanel {
        title: title.into(),
        bins,
        marks,
    }
}

/// Runs the benchmark and writes its files; returns the Markdown report.
pub fn run(r: &Request) -> Result<String> {
    r.options.check().map_err(|e| anyhow!(e))?;
    let budget_ns = (r.options.budget * 1e9).round() as u64;
    let named = crate::load_arm(r.arm)?;
    let (arm, joints) = (&named.arm, &named.names);
    let period = 1.0 / r.options.rate;
    // The loop C and Python build on this arm: the same runaway limits (the file's).
    let controller = DynController::new(arm, &named.config(r.estimator, period))
        .map_err(|e| anyhow!(e.describe(joints).to_string()))?;
    for c in controller.friction_clamps() {
        eprintln!(
            "warning: {}",
            usde_sim::words::for_people(&c.describe(joints))
        );
    }
    eprintln!("{}", crate::gains_line(&controller));

    let total = (r.options.warmup + r.options.ticks) as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {msg}")
            .expect("valid template"),
    );
    bar.set_message(format!(
        "{} ticks of {} at {} Hz",
        total,
        r.estimator.name(),
        r.options.rate
    ));
    let done = AtomicU64::new(0);
    let record: Record = std::thread::scope(|scope| {
        let worker = scope.spawn(|| rt::run(controller, &r.options, &done));
        while !worker.is_finished() {
            bar.set_position(done.load(Ordering::Relaxed));
            std::thread::sleep(Duration::from_millis(100));
        }
        worker
            .join()
            .map_err(|_| anyhow!("the benchmark panicked"))?
            .map_err(|e| anyhow!(e))
    })?;
    bar.finish_and_clear();

    for (what, refused) in [
        (
            "SCHED_FIFO",
            record.granted.fifo.as_ref().and_then(|r| r.as_ref().err()),
        ),
        (
            "locked memory",
            record
                .granted
                .locked
                .as_ref()
                .and_then(|r| r.as_ref().err()),
        ),
        (
            "CPU pinning",
            record.granted.cpu.as_ref().and_then(|r| r.as_ref().err()),
        ),
    ] {
        if let Some(why) = refused {
            eprintln!(
                "warning: {what} was refused ({why}); the figures are those of the process as it ran                  (run as root, or grant CAP_SYS_NICE and CAP_IPC_LOCK / an rtprio limit, for a real-time thread)"
            );
        }
    }
    let summary = Summary::of(&record, budget_ns);
    let Granted { fifo, locked, cpu } = &record.granted;
    let report = Report {
        format_version: 1,
        arm: r.arm.arm.clone(),
        joints: joints.clone(),
        estimator: r.estimator.name(),
        rate_hz: r.options.rate,
        period_ns: r.options.period_ns(),
        ticks: r.options.ticks,
        warmup_ticks: r.options.warmup,
        budget_ns,
        spin_ns: (r.options.spin * 1e9).round() as u64,
        sched_fifo: asked(fifo, |p| format!("priority {p}")),
        memory_locked: asked(locked, |_| "MCL_CURRENT | MCL_FUTURE".into()),
        cpu: asked(cpu, |c| format!("CPU {c}")),
        clock_read_pair_ns: record.clock_overhead,
        step_ns: summary.step.into(),
        wake_latency_ns: summary.latency.into(),
        period_measured_ns: summary.period.into(),
        overruns: summary.overruns,
        longest_overrun_streak: summary.longest_overrun_streak,
        missed_deadlines: record.missed,
        allocations: summary.allocations,
        max_allocations_per_tick: summary.max_allocations_per_tick,
        rejected_ticks: record.rejected,
    };
    let md = markdown(&report);

    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("rt-bench.json", |w| {
        serde_json::to_writer_pretty(&mut *w, &report).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    staging.write_with("rt-bench.md", |w| w.write_all(md.as_bytes()))?;
    let fig = figures::histogram_figure(
        "rt-bench",
        format!(
            "{} on {}: {} ticks at {} Hz",
            r.estimator.name(),
            r.arm.arm,
            r.options.ticks,
            r.options.rate
        ),
        "us",
        vec![
            panel("the step's own cost", &record.step, &summary.step, None),
            panel(
                "wake-up latency (woke minus deadline)",
                &record.latency,
                &summary.latency,
                Some(budget_ns),
            ),
            panel(
                "period between wake-ups",
                &record.period,
                &summary.period,
                None,
            ),
        ],
    );
    let (svg, png) = (staging.path("rt-bench.svg")?, staging.path("rt-bench.png")?);
    figures::render(&fig, &svg, &png)?;
    let written = staging.commit()?;
    Ok(format!(
        "{md}\nwrote {written} files to {}",
        r.out.display()
    ))
}
