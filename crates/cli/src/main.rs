//! `usde`: reproduce the paper, run scenario files, and (later) query dynamics.
//!
//! The binary is thin: it parses flags, runs scenarios through `usde-sim` and writes what they
//! return (CSV, `metrics.json`, `metrics.md`, figures). No physics here.

mod dynamics;
mod figures;
mod jobs;
mod output;
mod report;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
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

/// Motion control of robot arms with partly unknown dynamics: the USDE and MUDE of Na et al.,
/// the NDO, the generalized momentum observer and PD, on simulated arms.
#[derive(Debug, Parser)]
#[command(name = "usde", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The most one controller's run may cost; a scenario beyond it is refused before it starts.
#[derive(Debug, clap::Args)]
struct BudgetArgs {
    /// Plant integration steps per controller.
    #[arg(long, value_name = "N", default_value_t = usde_sim::Budget::default().steps)]
    max_steps: f64,
    /// Recorded output samples per controller.
    #[arg(long, value_name = "N", default_value_t = usde_sim::Budget::default().samples)]
    max_samples: f64,
}

impl BudgetArgs {
    fn budget(&self) -> usde_sim::Budget {
        usde_sim::Budget {
            steps: self.max_steps,
            samples: self.max_samples,
        }
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the shipped scenarios (paper-sim, paper-exp-sine, paper-exp-step, and the arms with
    /// gravity: gravity-2r, gravity-puma560, gravity-panda, gravity-panda-payload, and a drive
    /// that saturates: saturation-step) and write
    /// CSVs, metrics.json, metrics.md and the figures (SVG and PNG) into DIR.
    Reproduce {
        /// Output folder; created if missing. Nothing is left half-written if a run fails.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Run scenario files and write their outputs into DIR (one folder per scenario, one
    /// metrics.json and metrics.md for all).
    Run {
        /// Scenarios in TOML (see scenarios/ for examples).
        #[arg(value_name = "FILE.toml", required = true)]
        files: Vec<PathBuf>,
        /// Output folder; created if missing.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Refuse a scenario whose URDF has an implausible inertia or lock (a warning otherwise).
        #[arg(long)]
        strict: bool,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Print M, the Christoffel C, g, Mdot and the inverse-dynamics tau of a URDF arm at one
    /// state, as JSON (SI units, joints root to tip, named in "joints"; the chain used in
    /// "chain").
    Dynamics {
        /// The robot, in URDF. A tree is fine: the arm is the path from --root to --tip, and
        /// every other joint is held (see --lock) with its links carried.
        #[arg(long, value_name = "FILE")]
        urdf: PathBuf,
        #[command(flatten)]
        chain: ChainArgs,
        /// Joint positions, separated by commas or spaces [rad or m].
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        q: Numbers,
        /// Joint velocities, as --q; zero when absent [rad/s or m/s].
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        qd: Option<Numbers>,
        /// Joint accelerations for tau, as --q; zero when absent.
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        qdd: Option<Numbers>,
        /// Gravity in the frame of the file's root link [m/s^2].
        #[arg(
            long,
            value_name = "LIST",
            allow_hyphen_values = true,
            value_parser = numbers,
            default_value = "0,0,-9.81"
        )]
        gravity: Numbers,
    },
}

/// Which arm of a URDF tree (the flags of `usde dynamics`).
#[derive(Debug, clap::Args)]
struct ChainArgs {
    /// The link the arm starts from; the file's root link when absent.
    #[arg(long, value_name = "LINK")]
    root: Option<String>,
    /// The link the arm ends at; needed when the tree has several ends of moving joints.
    #[arg(long, value_name = "LINK")]
    tip: Option<String>,
    /// Hold a joint off the arm (or on its path) at VALUE instead of 0 [rad or m]; repeatable.
    #[arg(long, value_name = "JOINT=VALUE", allow_hyphen_values = true, value_parser = usde_urdf::Selection::parse_lock)]
    lock: Vec<(String, f64)>,
    /// Refuse an implausible inertia or lock (a warning otherwise).
    #[arg(long)]
    strict: bool,
}

impl ChainArgs {
    fn selection(&self) -> usde_urdf::Selection {
        usde_urdf::Selection {
            root: self.root.clone(),
            tip: self.tip.clone(),
            lock: self.lock.clone(),
        }
    }
}

/// A list of numbers from one flag.
#[derive(Debug, Clone)]
struct Numbers(Vec<f64>);

/// Parses numbers separated by commas and/or spaces (`"0, -1.5, 2"` or `"0 -1.5 2"`).
fn numbers(text: &str) -> Result<Numbers, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("`{s}` is not a number"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Numbers)
}

fn main() -> ExitCode {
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
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
        .replace('\n', " ")
}

fn run(cli: Cli) -> Result<()> {
    let (scenarios, out) = match cli.command {
        Command::Dynamics {
            urdf,
            chain,
            q,
            qd,
            qdd,
            gravity,
        } => {
            let state = dynamics::State {
                q: q.0,
                qd: qd.map(|v| v.0),
                qdd: qdd.map(|v| v.0),
                gravity: gravity.0,
            };
            let (json, warnings) = dynamics::run(&urdf, &chain.selection(), chain.strict, &state)?;
            for w in warnings {
                eprintln!("warning: {w}");
            }
            println!("{json}");
            return Ok(());
        }
        Command::Reproduce { out, budget } => {
            let scenarios = SHIPPED
                .iter()
                .map(|(path, text)| Scenario::from_toml_with(path, text, &shipped_model))
                .collect::<Result<Vec<_>, _>>()?;
            for s in &scenarios {
                s.check_budget(&budget.budget())?;
            }
            (scenarios, out)
        }
        Command::Run {
            files,
            out,
            strict,
            budget,
        } => {
            let mut scenarios: Vec<Scenario> = Vec::new();
            for file in &files {
                let text = usde_urdf::read_text(file)
                    .with_context(|| format!("cannot read scenario {}", file.display()))?;
                let s = Scenario::from_toml(&file.display().to_string(), &text)?;
                let warnings = s.warnings();
                if strict && !warnings.is_empty() {
                    bail!("{} (refused with --strict)", warnings.join("; "));
                }
                for w in warnings {
                    eprintln!("warning: {w}");
                }
                s.check_budget(&budget.budget())?;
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
            (scenarios, out)
        }
    };
    figures::register_font()?;
    let mut staging = output::Staging::create(&out)?;
    let results = jobs::run_all(&scenarios)?;
    report::write(&mut staging, &results)?;
    let written = staging.commit()?;
    eprintln!("wrote {written} files to {}", out.display());
    println!("{}", report::summary(&results));
    Ok(())
}
