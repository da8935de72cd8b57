//! `usde`: reproduce the paper, run scenario files, query dynamics, sweep and tune scenarios,
//! estimate from logs, and time a controller on this machine (`rt-bench`).
//!
//! The binary is thin: it parses flags, runs scenarios through `usde-sim` and writes what they
//! return (CSV, `metrics.json`, `metrics.md`, figures). No physics here.

mod detect;
mod estimate;
mod figures;
mod identify;
mod jobs;
mod output;
mod report;
mod rt_bench;
mod sweep;
mod tune;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::Parser;
use estimate::LogSpec;
use usde_cli::args::{Cli, Command};
use usde_cli::dynamics;
use usde_sim::Scenario;

/// The scenarios `usde reproduce` runs, from the repository's `scenarios/` folder, built into the
/// binary: the paper's three, then the arms with gravity from URDF.
const SHIPPED: [(&str, &str); 8] = [
    (
        "scenarios/paper-sim.toml",
        include_str!("../../../scenarios/paper-sim.toml"),
    ),
    (
        "scenarios/paper-exp-sine.toml",
        include_str!("../../../scenarios/paper-exp-sine.toml"),
    ),
    (
        "scenarios/paper-exp-step.toml",
        include_str!("../../../scenarios/paper-exp-step.toml"),
    ),
    (
        "scenarios/gravity-2r.toml",
        include_str!("../../../scenarios/gravity-2r.toml"),
    ),
    (
        "scenarios/gravity-puma560.toml",
        include_str!("../../../scenarios/gravity-puma560.toml"),
    ),
    (
        "scenarios/gravity-panda.toml",
        include_str!("../../../scenarios/gravity-panda.toml"),
    ),
    (
        "scenarios/gravity-panda-payload.toml",
        include_str!("../../../scenarios/gravity-panda-payload.toml"),
    ),
    (
        "scenarios/saturation-step.toml",
        include_str!("../../../scenarios/saturation-step.toml"),
    ),
];

/// The URDF files of `models/`, built into the binary for the shipped scenarios (which name them
/// as `../models/<file>`).
const MODELS: [(&str, &str); 4] = [
    (
        "../models/scara.urdf",
        include_str!("../../../models/scara.urdf"),
    ),
    (
        "../models/vertical-2r.urdf",
        include_str!("../../../models/vertical-2r.urdf"),
    ),
    (
        "../models/puma560.urdf",
        include_str!("../../../models/puma560.urdf"),
    ),
    (
        "../models/panda-like.urdf",
        include_str!("../../../models/panda-like.urdf"),
    ),
];

fn shipped_model(path: &str) -> Result<String, String> {
    MODELS
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, text)| text.to_string())
        .ok_or_else(|| format!("{path} is not one of the shipped models"))
}

/// Counts each thread's allocations, for `rt-bench`'s allocations per tick.
#[global_allocator]
static ALLOCATOR: usde_cli::rt::Counting = usde_cli::rt::Counting;

/// The arm `--arm` names (`scara`, or a URDF file with gravity in its root frame), opened as
/// every front end opens it ([`usde_urdf::NamedArm`]); its warnings printed.
fn load_arm(args: &usde_cli::args::ArmArgs) -> Result<usde_urdf::NamedArm> {
    if args.arm == "scara" {
        return Ok(usde_urdf::NamedArm::scara());
    }
    let g = usde_urdf::named::gravity(&args.gravity.gravity.0)
        .map_err(|e| anyhow::anyhow!("--gravity: {e}"))?;
    let arm = usde_urdf::NamedArm::open(
        Path::new(&args.arm),
        &args.chain.selection(),
        args.chain.strict,
        args.friction_source(),
        g,
    )?;
    for w in &arm.warnings {
        eprintln!("warning: {}", usde_sim::words::for_people(w));
    }
    if let Some(note) = &arm.note {
        eprintln!(
            "note: {}",
            usde_sim::words::for_people(&format!("{}: {note}", args.arm))
        );
    }
    Ok(arm)
}

/// The gains a controller runs with, for people: `K`, `k` and `eta` as given or derived.
fn gains_line(c: &usde_core::dynamic::DynController) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{}: K = [{}], k = {} s, eta = [{}] /s",
        c.kind().name(),
        list(c.gains()),
        c.k(),
        list(c.eta())
    )
}

/// The 3-D view of a log's motion on `urdf`'s arm (at `path`), for a command's page.
fn log_view(
    urdf: Option<&usde_urdf::UrdfArm>,
    path: &str,
    label: &str,
    t: &[f64],
    q: &[Vec<f64>],
) -> Option<serde_json::Value> {
    let arm = urdf?;
    let run = figures::view3d::Run { label, t, q };
    Some(figures::view3d::data(
        &arm.scene,
        Path::new(path),
        std::slice::from_ref(&run),
        None,
    ))
}

fn main() -> ExitCode {
    output::on_signals();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line.
fn one_line(e: &anyhow::Error) -> String {
    let chain = e.chain().map(|c| c.to_string()).collect::<Vec<_>>();
    usde_sim::words::for_people(&chain.join(": "))
}

/// One subcommand, one function.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Dynamics {
            urdf,
            chain,
            q,
            qd,
            qdd,
            gravity,
        } => dynamics_command(&urdf, &chain, q, qd, qdd, gravity),
        Command::Sweep {
            scenario,
            axes,
            seeds,
            out,
            budget,
        } => print(sweep::run(&scenario, &axes, seeds, &out, &budget.budget())?),
        Command::Tune {
            scenario,
            param,
            range,
            controller,
            chatter_weight,
            objective,
            flat_tolerance,
            seeds,
            out,
            budget,
        } => print(tune::run(&tune::Request {
            file: &scenario,
            param: &param,
            range: &range,
            kind: controller,
            objective,
            flat_tolerance,
            chatter_weight,
            seeds,
            out: &out,
            budget: &budget.budget(),
        })?),
        Command::Estimate(args) => print(estimate::run(&args)?),
        Command::Detect {
            arm,
            log,
            layout,
            estimator,
            filter,
            threshold,
            calibrate,
            scheduled,
            margin,
            min_duration,
            release,
            settle,
            wrench,
            out,
        } => {
            // `--scheduled` shapes a calibration: beside --threshold it would be ignored.
            if scheduled && calibrate.is_empty() {
                anyhow::bail!(
                    "--scheduled: calibrates a band on |q'| and |tau| from --calibrate; it does \
                     nothing with --threshold"
                );
            }
            // Repeated --log: the files of one loop; repeated --calibrate: experiments.
            let log = LogSpec::joined("--log", &log)?;
            let calibrate: Vec<LogSpec> = calibrate.iter().map(|c| LogSpec::parse(c)).collect();
            let thresholds = match &threshold {
                Some(values) => detect::Thresholds::Static(&values.0),
                None => detect::Thresholds::Calibrated {
                    logs: &calibrate,
                    scheduled,
                    margin,
                },
            };
            print(detect::run(&detect::Request {
                arm: &arm,
                log: &log,
                layout: &layout,
                estimator: filter.estimator(estimator),
                thresholds,
                min_duration,
                release,
                settle,
                wrench: &wrench,
                out: &out,
            })?)
        }
        Command::Identify {
            arm,
            logs,
            validate,
            layout,
            k,
            no_armature,
            no_friction,
            coulomb_velocity,
            out,
        } => print(identify::run(&identify::Request {
            arm: &arm,
            logs: &logs,
            validate: &validate,
            layout: &layout,
            options: usde_sim::identify::Options {
                k,
                armature: !no_armature,
                friction: !no_friction,
                coulomb_velocity,
            },
            out: &out,
        })?),
        Command::RtBench {
            arm,
            estimator,
            rate,
            ticks,
            warmup,
            budget,
            priority,
            no_rt,
            cpu,
            spin,
            out,
        } => print(rt_bench::run(&rt_bench::Request {
            arm: &arm,
            estimator,
            options: usde_cli::rt::Options {
                rate,
                ticks,
                warmup,
                budget: budget.unwrap_or(1.0 / rate),
                priority: (!no_rt).then_some(priority),
                lock_memory: !no_rt,
                cpu,
                spin,
            },
            out: &out,
        })?),
        Command::Reproduce {
            out,
            output,
            budget,
        } => write_runs(&shipped_scenarios(&budget.budget())?, &out, &output),
        Command::Run {
            files,
            out,
            strict,
            output,
            budget,
        } => write_runs(
            &scenario_files(&files, strict, &budget.budget())?,
            &out,
            &output,
        ),
    }
}

/// A command's summary on stdout. A reader that stops early (`usde dynamics ... | head`) ends
/// the output quietly: a broken pipe is not an error of the command.
fn print(summary: impl std::fmt::Display) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{summary}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        done => Ok(done?),
    }
}

/// `usde dynamics`: the JSON of the terms on stdout, the URDF's warnings on stderr.
fn dynamics_command(
    urdf: &Path,
    chain: &usde_cli::args::ChainArgs,
    q: usde_cli::args::Numbers,
    qd: Option<usde_cli::args::Numbers>,
    qdd: Option<usde_cli::args::Numbers>,
    gravity: usde_cli::args::GravityArgs,
) -> Result<()> {
    let state = dynamics::State {
        q: q.0,
        qd: qd.map(|v| v.0),
        qdd: qdd.map(|v| v.0),
        gravity: gravity.gravity.0,
    };
    let (json, warnings) = dynamics::run(urdf, &chain.selection(), chain.strict, &state)?;
    for w in warnings {
        eprintln!("warning: {}", usde_sim::words::for_people(&w));
    }
    print(json)
}

/// The shipped scenarios (`usde reproduce`), within `budget`.
fn shipped_scenarios(budget: &usde_sim::Budget) -> Result<Vec<Scenario>> {
    let scenarios = SHIPPED
        .iter()
        .map(|(path, text)| Scenario::from_toml_with(path, text, &shipped_model))
        .collect::<Result<Vec<_>, _>>()?;
    for s in &scenarios {
        s.check_budget(budget)?;
    }
    Ok(scenarios)
}

/// The scenario files of `usde run`: each read, validated, within `budget`, named uniquely;
/// their URDF warnings on stderr, or refused with `strict`.
fn scenario_files(
    files: &[PathBuf],
    strict: bool,
    budget: &usde_sim::Budget,
) -> Result<Vec<Scenario>> {
    let mut scenarios: Vec<Scenario> = Vec::new();
    for file in files {
        let text = usde_urdf::read_text(file)
            .with_context(|| format!("cannot read scenario {}", file.display()))?;
        let s = Scenario::from_toml(&file.display().to_string(), &text)?;
        let warnings = s.warnings();
        if strict && !warnings.is_empty() {
            bail!("{} (refused with --strict)", warnings.join("; "));
        }
        for w in warnings {
            eprintln!("warning: {}", usde_sim::words::for_people(&w));
        }
        s.check_budget(budget)?;
        if let Some(other) = scenarios.iter().find(|o| o.name() == s.name()) {
            bail!(
                "{}: `name`: \"{}\" is also the name of {}; names must differ (they name folders)",
                file.display(),
                s.name(),
                other.source()
            );
        }
        scenarios.push(s);
    }
    Ok(scenarios)
}

/// Refuses to write into `out` when its `metrics.json` lists scenarios this run does not: the
/// new metrics.json and metrics.md would hold this run's only, beside the other scenarios'
/// folders (a `run` into `reproduce`'s folder would leave it inconsistent).
fn keeps_other_results(out: &Path, scenarios: &[Scenario]) -> Result<()> {
    let path = out.join("metrics.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let json: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let others: Vec<String> = json["scenarios"]
        .as_object()
        .map(|m| {
            m.keys()
                .filter(|k| !scenarios.iter().any(|s| s.name() == k.as_str()))
                .map(|k| format!("`{k}`"))
                .collect()
        })
        .unwrap_or_default();
    if !others.is_empty() {
        bail!(
            "--out {}: it holds the results of other scenarios ({}), whose metrics.json and \
             metrics.md this run would replace with its own; write into another folder, or \
             remove {} first",
            out.display(),
            others.join(", "),
            path.display()
        );
    }
    Ok(())
}

/// Runs every controller of `scenarios` on every core and writes what `output` asks for into
/// `out`, all or nothing.
fn write_runs(
    scenarios: &[Scenario],
    out: &Path,
    output: &usde_cli::args::OutputArgs,
) -> Result<()> {
    keeps_other_results(out, scenarios)?;
    figures::register_font()?;
    let mut staging = output::Staging::create(out)?;
    let results = jobs::run_all(scenarios)?;
    report::write(
        &mut staging,
        &results,
        &report::Choice {
            csv: if output.no_csv {
                report::Csv::Off
            } else if output.full_csv {
                report::Csv::Full
            } else {
                report::Csv::Every(output.csv_every)
            },
            figures: !output.no_figures,
            only: output.controllers.as_deref(),
        },
    )?;
    let written = staging.commit()?;
    eprintln!("wrote {written} files to {}", out.display());
    print(report::summary(&results))
}
