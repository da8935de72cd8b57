//! Scenarios as data: a TOML file fixes the plant, its disturbances, the reference, the gains
//! (shared by every controller, as in the paper), the execution mode and the sensors. See
//! `scenarios/*.toml` in the repository for the shipped ones.
//!
//! Three stages, one per module: the file as written (`schema`, serde), the validated spec
//! (`spec`: every field checked once, naming the bad one, and kept as plain values), and the run
//! (here: [`Scenario::run`] builds one controller's typed parts from the spec and simulates).
//! Loading also builds every controller once in the chosen scalar, so that a run can only fail
//! by diverging.

mod arm;
mod build;
mod error;
mod run;
mod schema;
mod spec;

use build::{Runner, Runners};
pub use error::ScenarioError;
pub use run::{RunResult, RunStatus};

use std::fmt;

use std::sync::Arc;

pub use usde_core::compose::Kind;
use usde_core::compose::{Compose, Gains};
use usde_core::control_loop::{self, ContinuousLoop, LoopOptions, SampledLoop};
use usde_core::controller::Controller;
use usde_core::estimator::Estimator;
use usde_core::model::{RobotModel, Scara};
use usde_core::{Matrix, Real, Vector};
use usde_urdf::{with_dof, MAX_DOF};

use crate::disturbance::{Additive, Friction};
use crate::plant::Plant;
use crate::reference::Trajectory;
use crate::sensor::SensorModel;
use crate::simulate::{self, ContinuousTiming, SampledTiming, SimError, Stopped};
use crate::trace::Trace;
use schema::{AdditiveSpec, FeedbackName, ReferenceSpec, ScalarName};
use spec::{Arm, Check, Spec, Timing};

/// The one reader of the files a scenario names (`plant.urdf`, `controller_model.urdf`), for the
/// scenario file `source`: a relative path is taken from that file's folder, and its error says
/// so (with the folder), so that a user sees where it was looked for.
pub fn files_beside(source: &str) -> impl Fn(&str) -> Result<String, String> + Send + Sync {
    let dir = std::path::Path::new(source)
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    move |path: &str| {
        let relative = std::path::Path::new(path).is_relative();
        usde_urdf::read_text(&dir.join(path)).map_err(|e| {
            if relative {
                let folder = if dir.as_os_str().is_empty() {
                    ".".to_string()
                } else {
                    dir.display().to_string()
                };
                format!("{e} (a relative path is taken from the scenario file's folder, {folder})")
            } else {
                e.to_string()
            }
        })
    }
}

/// The 1-based line of byte `at` of `text`.
fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

/// Where the key (or list entry) at `path`, then `last` in it, is written in `text`: as far
/// down the path as the file holds it (a missing field: its table's key). `None` if the text
/// does not parse.
fn key_offset(text: &str, path: &serde_path_to_error::Path, last: Option<&str>) -> Option<usize> {
    use serde_path_to_error::Segment;
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let mut item = doc.as_item().clone();
    let mut at = None;
    for segment in path.iter() {
        let next = match segment {
            Segment::Map { key } => {
                let Some((k, v)) = item.as_table_like().and_then(|t| t.get_key_value(key)) else {
                    break;
                };
                at = k.span().map(|s| s.start).or(at);
                v.clone()
            }
            Segment::Seq { index } => match &item {
                toml_edit::Item::ArrayOfTables(a) => match a.get(*index) {
                    Some(t) => {
                        at = t.span().map(|s| s.start).or(at);
                        toml_edit::Item::Table(t.clone())
                    }
                    None => break,
                },
                _ => match item.as_array().and_then(|a| a.get(*index)) {
                    Some(v) => {
                        at = v.span().map(|s| s.start).or(at);
                        toml_edit::Item::Value(v.clone())
                    }
                    None => break,
                },
            },
            _ => break,
        };
        item = next;
    }
    if let Some(key) = last {
        let found = item.as_table_like().and_then(|t| t.get_key_value(key));
        return found.and_then(|(k, _)| k.span()).map(|s| s.start).or(at);
    }
    at
}

/// The parameters a scenario's runs use, with their units in the names (`metrics.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Parameters {
    /// The arm.
    pub model: String,
    /// Its joints, root to tip.
    pub joints: Vec<String>,
    /// Run length \[s\].
    pub duration_s: f64,
    /// The filter constant `k` of the USDE, MUDE and GMO \[s\].
    pub filter_constant_s: f64,
    /// The NDO's `sigma` [1/s].
    pub sigma_per_s: f64,
    /// The feedback gain `K` per joint (`K1` of (15), `K2` of (23)).
    pub feedback_gain: Vec<f64>,
    /// `eta` of the sliding variable (14) per joint [1/s].
    pub eta_per_s: Vec<f64>,
    /// `continuous` or `sampled`.
    pub mode: &'static str,
    /// The RK4 step of a continuous run \[s\].
    pub step_s: Option<f64>,
    /// The control period of a sampled run \[s\].
    pub period_s: Option<f64>,
    /// Plant sub-steps per period.
    pub substeps: Option<usize>,
    /// The controllers' scalar.
    pub scalar: &'static str,
    /// The drive's torque limits [N m or N].
    pub torque_limits: Option<Vec<f64>>,
    /// Encoder step \[rad\].
    pub quantization_rad: Option<f64>,
    /// Position noise \[rad\] (sampled runs).
    pub noise_std_rad: Option<f64>,
    /// The velocity filter of backward-difference velocity \[s\].
    pub velocity_filter_s: Option<f64>,
    /// The noise seed (sampled runs).
    pub seed: Option<u64>,
}

/// What one controller's run of a scenario costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// Plant integration steps (RK4 steps in continuous time, sub-steps when sampled).
    pub steps: f64,
    /// Recorded output samples.
    pub samples: f64,
}

/// The most a run may cost; [`Scenario::check_budget`] refuses a scenario beyond it, before it
/// starts. The default (2e8 steps, about a minute of one core; 2e7 samples, a few GB of trace
/// for a 7-joint arm) can be raised with the CLI's `--max-steps` and `--max-samples`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Plant integration steps per controller.
    pub steps: f64,
    /// Recorded samples per controller.
    pub samples: f64,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            steps: 2e8,
            samples: 2e7,
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    source: String,
    /// The TOML as given.
    text: String,
    spec: Spec,
    runners: Runners,
}

impl Scenario {
    /// Parses and validates a scenario. `source` names it in errors and, if it is a path, is
    /// where a `plant.urdf` path is resolved from (its folder).
    pub fn from_toml(source: &str, text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(source, text, &files_beside(source))
    }

    /// As [`Scenario::from_toml`], with `read` giving the text of the `plant.urdf` file.
    pub fn from_toml_with(
        source: &str,
        text: &str,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, ScenarioError> {
        let check = Check { source };
        let de = toml::Deserializer::new(text);
        let file: schema::File = serde_path_to_error::deserialize(de).map_err(|e| {
            let segments = e.path().clone();
            let mut path = segments.to_string();
            let mut at = key_offset(text, &segments, None);
            let inner = e.into_inner();
            let mut message = inner.message().to_string();
            // A tagged table's unknown key is not on serde's path: find it in the table.
            if let Some(key) = message
                .strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
            {
                if !path.ends_with(key) {
                    if let Some(offset) = key_offset(text, &segments, Some(key)) {
                        at = Some(offset);
                    }
                    path = if path == "." {
                        key.to_string()
                    } else {
                        format!("{path}.{key}")
                    };
                }
            }
            if let Some(at) = at.or(inner.span().map(|s| s.start)) {
                message = format!("{message} (line {})", line_of(text, at));
            }
            check.fail(if path == "." { "" } else { &path }, message)
        })?;
        let spec = Spec::new(&check, file, read)?;
        // Every kind's controller is built here, once, in the chosen scalar (not only the listed
        // ones: `run` takes any kind): a run can then fail only by diverging.
        let runners = Runners(build::build(&check, &spec)?);
        Ok(Self {
            source: source.to_string(),
            text: text.to_string(),
            spec,
            runners,
        })
    }

    /// What one controller's run costs: plant integration steps and recorded samples.
    pub fn work(&self) -> Work {
        match &self.spec.timing {
            Timing::Continuous(t) => {
                let steps = t.duration / t.step;
                Work {
                    steps,
                    samples: steps / t.output_every as f64,
                }
            }
            Timing::Sampled(ts, t) => {
                let ticks = t.duration / ts;
                Work {
                    steps: ticks * t.substeps as f64,
                    samples: ticks / t.output_every as f64,
                }
            }
        }
    }

    /// Refuses a scenario whose runs would cost more than `budget`, naming the field to change.
    pub fn check_budget(&self, budget: &Budget) -> Result<(), ScenarioError> {
        let check = Check {
            source: &self.source,
        };
        let w = self.work();
        let field = match self.spec.timing {
            Timing::Continuous(_) => "execution.step",
            Timing::Sampled(..) => "execution.substeps",
        };
        if w.steps.is_nan() || w.steps > budget.steps {
            return Err(check.fail(
                if self.spec.duration > 1e6 {
                    "duration"
                } else {
                    field
                },
                format!(
                    "the run needs {:.3e} plant steps per controller ({} s); the budget is {:.0e} \
                     (raise it with --max-steps)",
                    w.steps, self.spec.duration, budget.steps
                ),
            ));
        }
        if w.samples.is_nan() || w.samples > budget.samples {
            return Err(check.fail(
                "execution.output_every",
                format!(
                    "the run records {:.3e} samples per controller; the budget is {:.0e} (record \
                     less often, or raise it with --max-samples)",
                    w.samples, budget.samples
                ),
            ));
        }
        Ok(())
    }

    /// Where the scenario came from (the `source` given to [`Scenario::from_toml`]).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The scenario file's text, as given.
    pub fn toml(&self) -> &str {
        &self.text
    }

    /// The plant's URDF arm and where its file is (a relative path taken from the scenario
    /// file's folder, as it was read), for a URDF scenario.
    pub fn plant_urdf(&self) -> Option<(&usde_urdf::UrdfArm, std::path::PathBuf)> {
        let Arm::Urdf {
            plant, plant_path, ..
        } = &self.spec.arm
        else {
            return None;
        };
        let dir = std::path::Path::new(&self.source)
            .parent()
            .unwrap_or(std::path::Path::new(""));
        Some((plant, dir.join(plant_path)))
    }

    /// The scenario's name (it names the output folder).
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Its one-line description.
    pub fn description(&self) -> &str {
        &self.spec.description
    }

    /// The controllers it compares, in file order.
    pub fn controllers(&self) -> &[Kind] {
        &self.spec.controllers
    }

    /// Run length \[s\].
    pub fn duration(&self) -> f64 {
        self.spec.duration
    }

    /// What is implausible but loadable in the scenario's URDF files (see
    /// [`usde_urdf::UrdfArm::warnings`]), each naming the field; `usde run --strict` refuses
    /// them.
    pub fn warnings(&self) -> Vec<String> {
        let Arm::Urdf {
            plant, controller, ..
        } = &self.spec.arm
        else {
            return Vec::new();
        };
        let mut out: Vec<String> = plant
            .warnings
            .iter()
            .map(|w| format!("{}: plant.urdf: {w}", self.source))
            .collect();
        for w in &controller.warnings {
            if !plant.warnings.contains(w) {
                out.push(format!("{}: controller_model: {w}", self.source));
            }
        }
        if let Some(note) = controller.friction_note() {
            out.push(format!("{}: controller_model: {note}", self.source));
        }
        for c in self.friction_clamps() {
            out.push(format!(
                "{}: controller_model: {}",
                self.source,
                c.describe(&controller.joint_names)
            ));
        }
        if controller.uses_friction() && controller.has_friction() && self.spec.friction.is_none() {
            out.push(format!(
                "{}: controller_model: the URDF's <dynamics damping friction> is in the \
                 controllers' model as known friction, but the plant has none (set \
                 plant.friction = \"urdf\" to give it the file's)",
                self.source
            ));
        }
        out
    }

    /// The joints whose known friction in the controllers' model is steeper at rest than their
    /// feedback gain `K` holds: scaled down to it in the runs (as
    /// [`usde_core::dynamic::FrictionCheck::Clamp`] does in a controller).
    pub fn friction_clamps(&self) -> Vec<usde_core::dynamic::FrictionClamp> {
        match &self.spec.arm {
            Arm::Urdf { controller, .. } => {
                usde_core::dynamic::steep_friction(&controller.model_friction().0, &self.spec.k_s)
            }
            Arm::Scara { .. } => Vec::new(),
        }
    }

    /// The parameters the runs use, as validated (what `metrics.json` records beside the
    /// metrics, so that a copied scenario is reported with its own values, not its description's).
    pub fn parameters(&self) -> Parameters {
        let s = &self.spec;
        let (mode, step_s, period_s, substeps) = match &s.timing {
            Timing::Continuous(t) => ("continuous", Some(t.step), None, None),
            Timing::Sampled(ts, t) => ("sampled", None, Some(*ts), Some(t.substeps)),
        };
        let sampled = matches!(s.timing, Timing::Sampled(..));
        Parameters {
            model: match &s.arm {
                Arm::Scara { .. } => "scara (Table I)".into(),
                Arm::Urdf { plant, .. } => format!(
                    "urdf `{}` from link `{}` to link `{}`",
                    plant.name, plant.root, plant.tip
                ),
            },
            joints: match &s.arm {
                Arm::Scara { .. } => Scara::<f64>::JOINT_NAMES.map(String::from).to_vec(),
                Arm::Urdf { plant, .. } => plant.joint_names.clone(),
            },
            duration_s: s.duration,
            filter_constant_s: s.k,
            sigma_per_s: s.ndo.sigma(),
            feedback_gain: s.k_s.clone(),
            eta_per_s: s.eta.clone(),
            mode,
            step_s,
            period_s,
            substeps,
            scalar: match s.scalar {
                ScalarName::F64 => "f64",
                ScalarName::F32 => "f32",
            },
            torque_limits: s.torque_limits.clone(),
            quantization_rad: s.sensor.quantization,
            noise_std_rad: sampled.then_some(s.sensor.noise_std),
            velocity_filter_s: match s.sensor.velocity {
                crate::sensor::Velocity::BackwardDifference { filter } => Some(filter),
                crate::sensor::Velocity::Exact => None,
            },
            seed: sampled.then_some(s.sensor.seed),
        }
    }

    /// Number of joints of the arm.
    pub fn joints(&self) -> usize {
        self.spec.arm.dof()
    }

    /// Whether each joint of the arm is prismatic (the SCARA's are revolute).
    pub fn prismatic(&self) -> Vec<bool> {
        match &self.spec.arm {
            Arm::Scara { .. } => vec![false; 2],
            Arm::Urdf { plant, .. } => plant.prismatic(),
        }
    }

    /// The tracking error past which a loop on this arm has run away, per joint: the loop's
    /// default by the joint's kind ([`defaults::RUNAWAY_ERROR_RAD`] on a revolute joint,
    /// [`defaults::RUNAWAY_ERROR_M`] on a prismatic one). A sweep marks the runs that pass it.
    ///
    /// [`defaults::RUNAWAY_ERROR_RAD`]: usde_core::compose::defaults::RUNAWAY_ERROR_RAD
    /// [`defaults::RUNAWAY_ERROR_M`]: usde_core::compose::defaults::RUNAWAY_ERROR_M
    pub fn runaway_error_limits(&self) -> Vec<f64> {
        use usde_core::compose::defaults;
        self.prismatic()
            .into_iter()
            .map(|p| {
                if p {
                    defaults::RUNAWAY_ERROR_M
                } else {
                    defaults::RUNAWAY_ERROR_RAD
                }
            })
            .collect()
    }

    /// Whether its runs draw random numbers (sampled, with sensor noise): else every seed runs
    /// the same.
    pub fn draws_noise(&self) -> bool {
        self.is_sampled() && self.spec.sensor.noise_std > 0.0
    }

    /// Whether the run is sampled-data (otherwise continuous).
    pub fn is_sampled(&self) -> bool {
        matches!(self.spec.timing, Timing::Sampled(..))
    }

    /// Number of output samples after `t = 0`, for progress bars.
    pub fn output_samples(&self) -> u64 {
        match &self.spec.timing {
            Timing::Continuous(t) => ((t.duration / t.step).round() as u64) / t.output_every as u64,
            Timing::Sampled(ts, t) => ((t.duration / ts).round() as u64) / t.output_every as u64,
        }
    }

    /// Runs one controller. `progress` is called with the number of output samples done since
    /// its last call. The only way it fails is a diverging simulation: [`Scenario::run_kept`]
    /// keeps what it recorded until then.
    pub fn run(&self, kind: Kind, progress: &(dyn Fn(u64) + Sync)) -> Result<RunResult, SimError> {
        self.run_kept(kind, progress).finished()
    }

    /// Runs one controller to the end or until it diverges: its trace (up to there) and its
    /// [`RunStatus`], metrics if it went to the end.
    pub fn run_kept(&self, kind: Kind, progress: &(dyn Fn(u64) + Sync)) -> RunResult {
        let run = self.runners.0[kind.index()].run(progress);
        RunResult::of(kind, run, &self.runaway_error_limits())
    }

    /// [`Scenario::run_kept`] of `kind` on each of `scenarios` (a sweep's grid points), the same
    /// results in the same order: up to [`Scenario::LANES`] sampled runs of one arm and timing
    /// are stepped in lockstep ([`simulate::sampled_lanes`], the same bits as one at a time),
    /// and the others one after the other.
    pub fn run_together(
        scenarios: &[&Scenario],
        kind: Kind,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Vec<RunResult> {
        let mut out = Vec::with_capacity(scenarios.len());
        for group in scenarios.chunks(Self::LANES) {
            match Self::lockstep(group, kind, progress) {
                Some(runs) => out.extend(runs),
                None => out.extend(group.iter().map(|s| s.run_kept(kind, progress))),
            }
        }
        out
    }

    /// [`Scenario::run_kept`] of `kind` on each of `scenarios`, stepped in lockstep
    /// ([`simulate::sampled_lanes`]); `None` if they cannot be: fewer than two or more than
    /// [`Scenario::LANES`], continuous time, or not one type of arm, scalar and timing.
    pub fn lockstep(
        scenarios: &[&Scenario],
        kind: Kind,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Option<Vec<RunResult>> {
        let runners: Vec<&dyn Runner> = scenarios
            .iter()
            .map(|s| &*s.runners.0[kind.index()])
            .collect();
        let (first, others) = runners.split_first()?;
        let traces = first.run_lanes(others, progress)?;
        Some(
            traces
                .into_iter()
                .zip(scenarios)
                .map(|(t, s)| RunResult::of(kind, t, &s.runaway_error_limits()))
                .collect(),
        )
    }

    /// How many runs [`Scenario::run_together`] steps in lockstep: four (eight measured slower,
    /// `BENCHMARKS.md`).
    pub const LANES: usize = 4;
}
