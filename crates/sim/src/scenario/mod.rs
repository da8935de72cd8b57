//! Scenarios as data: a TOML file fixes the plant, its disturbances, the reference, the gains
//! (shared by every controller, as in the paper), the execution mode and the sensors. See
//! `scenarios/*.toml` in the repository for the shipped ones.
//!
//! Three stages, one per module: the file as written (`schema`, serde), the validated spec
//! (`spec`: every field checked once, naming the bad one, and kept as plain values), and the run
//! (here: [`Scenario::run`] builds one controller's typed parts from the spec and simulates).
//! Loading also builds every controller once in the chosen scalar, so that a run can only fail
//! by diverging.

mod schema;
mod spec;

use std::fmt;

use serde::Deserialize;
use usde_core::control_loop::{self, ContinuousLoop, SampledLoop};
use usde_core::controller::{Controller, MudeControl, UsdeControl};
use usde_core::estimator::{Estimator, Gmo, Mude, Ndo, NoEstimator, Quantity, Usde};
use usde_core::model::{RobotModel, Scara};
use usde_core::{Matrix, Real, Vector};
use usde_urdf::{with_dof, MAX_DOF};

use crate::disturbance::{Additive, Friction};
use crate::metrics::Metrics;
use crate::plant::Plant;
use crate::reference::Trajectory;
use crate::simulate::{self, SimError};
use crate::trace::Trace;
use schema::{FeedbackName, ScalarName};
use spec::{AdditiveValues, Arm, Check, ReferenceValues, Spec, Timing};

/// The controllers a scenario can run, by the name of their estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// PD: controller (23) with `d_hat = 0`.
    Pd,
    /// NDO + controller (23).
    Ndo,
    /// USDE + controller (15).
    Usde,
    /// MUDE + controller (23).
    Mude,
    /// GMO (`K_O = I/k`) + controller (23).
    Gmo,
}

impl ControllerKind {
    /// Every kind, in the order of the paper's figures.
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::Pd,
        ControllerKind::Ndo,
        ControllerKind::Usde,
        ControllerKind::Mude,
        ControllerKind::Gmo,
    ];

    /// The name used in files and `metrics.json`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pd => "pd",
            ControllerKind::Ndo => "ndo",
            ControllerKind::Usde => "usde",
            ControllerKind::Mude => "mude",
            ControllerKind::Gmo => "gmo",
        }
    }

    /// A label for figures and tables.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Pd => "PD",
            ControllerKind::Ndo => "NDO",
            ControllerKind::Usde => "USDE",
            ControllerKind::Mude => "MUDE",
            ControllerKind::Gmo => "GMO",
        }
    }

    /// What this controller's estimator estimates.
    pub fn quantity(self) -> Quantity {
        match self {
            ControllerKind::Pd => <NoEstimator as Estimator<1>>::QUANTITY,
            ControllerKind::Usde => <Usde as Estimator<1>>::QUANTITY,
            ControllerKind::Ndo => <Ndo as Estimator<1>>::QUANTITY,
            ControllerKind::Mude => <Mude as Estimator<1>>::QUANTITY,
            ControllerKind::Gmo => <Gmo<1> as Estimator<1>>::QUANTITY,
        }
    }
}

/// A scenario file that could not be read, naming the file, the field and the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file (or name) the scenario came from.
    pub source: String,
    /// The field, as a dotted path (`gains.k`), or empty for a syntax error.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.source, self.message)
        } else {
            write!(f, "{}: `{}`: {}", self.source, self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Everything a run needs, built for an arm of `N` joints from the validated spec.
struct Setup<P, const N: usize> {
    plant: Plant<P, N>,
    reference: Trajectory<N>,
    eta: Matrix<N>,
    k_s: Matrix<N>,
    k: f64,
    ndo: Ndo,
}

/// A per-joint list of the spec as a vector (its length was checked against the arm's).
fn vector<const N: usize>(v: &[f64]) -> Vector<N> {
    Vector::<N>::from_column_slice(v)
}

/// A typed part rebuilt at run time from values that built it when the scenario loaded.
const BUILT_AT_LOAD: &str = "built from the same values when the scenario loaded";

/// The parameters a scenario's runs use, with their units in the names (`metrics.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Parameters {
    /// The arm.
    pub model: String,
    /// Its joints, root to tip.
    pub joints: Vec<String>,
    /// Run length [s].
    pub duration_s: f64,
    /// The filter constant `k` of the USDE, MUDE and GMO [s].
    pub k_s: f64,
    /// The NDO's `sigma` [1/s].
    pub sigma_per_s: f64,
    /// The feedback gain `K` per joint.
    pub gains_k: Vec<f64>,
    /// `eta` per joint [1/s].
    pub eta: Vec<f64>,
    /// `continuous` or `sampled`.
    pub mode: &'static str,
    /// The RK4 step of a continuous run [s].
    pub step_s: Option<f64>,
    /// The control period of a sampled run [s].
    pub period_s: Option<f64>,
    /// Plant sub-steps per period.
    pub substeps: Option<usize>,
    /// The controllers' scalar.
    pub scalar: &'static str,
    /// The drive's torque limits [N m or N].
    pub torque_limits: Option<Vec<f64>>,
    /// Encoder step [rad].
    pub quantization_rad: Option<f64>,
    /// Position noise [rad] (sampled runs).
    pub noise_std_rad: Option<f64>,
    /// The velocity filter of backward-difference velocity [s].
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
    spec: Spec,
}

impl Scenario {
    /// Parses and validates a scenario. `source` names it in errors and, if it is a path, is
    /// where a `plant.urdf` path is resolved from (its folder).
    pub fn from_toml(source: &str, text: &str) -> Result<Self, ScenarioError> {
        let dir = std::path::Path::new(source)
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        Self::from_toml_with(source, text, &|path: &str| {
            usde_urdf::read_text(&dir.join(path)).map_err(|e| e.to_string())
        })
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
            let path = e.path().to_string();
            let inner = e.into_inner();
            let mut message = inner.message().to_string();
            if let Some(span) = inner.span() {
                let line = text[..span.start.min(text.len())].lines().count().max(1);
                message = format!("{message} (line {line})");
            }
            check.fail(if path == "." { "" } else { &path }, message)
        })?;
        let scenario = Self {
            source: source.to_string(),
            spec: Spec::new(&check, file, read)?,
        };
        // Build every controller once (not only the listed ones: `run` takes any kind), in the
        // chosen scalar: what a run builds again cannot fail then.
        for kind in ControllerKind::ALL {
            scenario.build(kind, None)?;
        }
        Ok(scenario)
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

    /// The scenario's name (it names the output folder).
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Its one-line description.
    pub fn description(&self) -> &str {
        &self.spec.description
    }

    /// The controllers it compares, in file order.
    pub fn controllers(&self) -> &[ControllerKind] {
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
        out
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
                Arm::Scara { .. } => vec!["joint_1".into(), "joint_2".into()],
                Arm::Urdf { plant, .. } => plant.joint_names.clone(),
            },
            duration_s: s.duration,
            k_s: s.k,
            sigma_per_s: s.ndo.sigma(),
            gains_k: s.k_s.clone(),
            eta: s.eta.clone(),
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
    /// its last call. The only way it fails is a diverging simulation.
    pub fn run(
        &self,
        kind: ControllerKind,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<RunResult, SimError> {
        let trace = match self.build(kind, Some(progress)) {
            Ok(trace) => trace.expect("a run records a trace"),
            Err(Fault::Sim(e)) => return Err(e),
            Err(Fault::Invalid(e)) => unreachable!("{BUILT_AT_LOAD}: {e}"),
        };
        let metrics = Metrics::of(&trace, kind.quantity());
        Ok(RunResult {
            controller: kind,
            trace,
            metrics,
        })
    }

    /// Builds one controller's typed parts from the spec and, given `progress`, runs it (without,
    /// it only builds: what loading does for every listed controller).
    fn build(
        &self,
        kind: ControllerKind,
        progress: Option<&(dyn Fn(u64) + Sync)>,
    ) -> Result<Option<Trace>, Fault> {
        let check = Check {
            source: &self.source,
        };
        let f32_model = |e: String| Fault::Invalid(check.fail("execution.scalar", e));
        match &self.spec.arm {
            Arm::Scara { plant, controller } => {
                let setup = self.setup::<2, _>(*plant);
                match self.spec.scalar {
                    ScalarName::F64 => self.run_setup(&check, &setup, controller, kind, progress),
                    ScalarName::F32 => {
                        let model =
                            Scara::<f32>::new(controller.params(), controller.coriolis_form())
                                .map_err(|e| f32_model(e.to_string()))?;
                        self.run_setup(&check, &setup, &model, kind, progress)
                    }
                }
            }
            Arm::Urdf {
                plant,
                controller,
                gravity,
                plant_scale,
                controller_scale,
            } => with_dof!(plant.dof(), N => {
                let chain = |arm: &usde_urdf::UrdfArm, field: &str, scale: f64| {
                    arm.chain::<N>(*gravity)
                        .map(|c| c.with_last_mass_scaled(scale))
                        .map_err(|e| Fault::Invalid(check.fail(field, e.to_string())))
                };
                let setup = self.setup::<N, _>(chain(plant, "plant.urdf", *plant_scale)?);
                let model = chain(controller, "controller_model", *controller_scale)?;
                match self.spec.scalar {
                    ScalarName::F64 => self.run_setup(&check, &setup, &model, kind, progress),
                    ScalarName::F32 => {
                        let model = model.cast::<f32>().map_err(|e| f32_model(e.to_string()))?;
                        self.run_setup(&check, &setup, &model, kind, progress)
                    }
                }
            }, Err(Fault::Invalid(check.fail(
                "plant.urdf",
                format!("{} moving joints; 1 to {MAX_DOF} are supported", plant.dof()),
            )))),
        }
    }

    /// The plant, reference and gains for `N` joints (the spec's lists have `N` entries).
    fn setup<const N: usize, P: RobotModel<N>>(&self, model: P) -> Setup<P, N> {
        let s = &self.spec;
        Setup {
            plant: Plant {
                model,
                friction: s.friction.as_ref().map(|f| Friction {
                    ell: f.ell,
                    zeta: vector(&f.zeta),
                    psi: vector(&f.psi),
                    sign: f.sign,
                }),
                additive: s
                    .additive
                    .iter()
                    .map(|a| match a {
                        AdditiveValues::Sine {
                            amplitude,
                            frequency,
                        } => Additive::Sine {
                            amplitude: vector(amplitude),
                            frequency: *frequency,
                        },
                        AdditiveValues::Constant { value } => Additive::Constant {
                            value: vector(value),
                        },
                    })
                    .collect(),
                torque_limits: s.torque_limits.as_deref().map(vector),
            },
            reference: match &s.reference {
                ReferenceValues::Sine { amplitude, omega } => Trajectory::Sine {
                    amplitude: vector(amplitude),
                    omega: *omega,
                },
                ReferenceValues::Step {
                    target,
                    start,
                    smoothing,
                } => Trajectory::Step {
                    target: vector(target),
                    start: *start,
                    smoothing: *smoothing,
                },
            },
            eta: Matrix::<N>::from_diagonal(&vector(&s.eta)),
            k_s: Matrix::<N>::from_diagonal(&vector(&s.k_s)),
            k: s.k,
            ndo: s.ndo,
        }
    }

    fn run_setup<P, R, T, const N: usize>(
        &self,
        check: &Check,
        s: &Setup<P, N>,
        model: &R,
        kind: ControllerKind,
        progress: Option<&(dyn Fn(u64) + Sync)>,
    ) -> Result<Option<Trace>, Fault>
    where
        P: RobotModel<N>,
        T: Real,
        R: RobotModel<N, T>,
    {
        let core = |field: &'static str| {
            move |e: usde_core::error::Error| Fault::Invalid(check.fail(field, e.to_string()))
        };
        let (k_s, eta) = (s.k_s.map(T::of), s.eta.map(T::of));
        let k = T::of(s.k);
        let mude_control = MudeControl::new(k_s, eta).map_err(core("gains.K"))?;
        let usde_control = UsdeControl::new(k_s, eta).map_err(core("gains.K"))?;
        match kind {
            ControllerKind::Pd => {
                self.execute(check, s, model, NoEstimator, mude_control, progress)
            }
            ControllerKind::Ndo => {
                let ndo = Ndo::new(T::of(s.ndo.sigma()))
                    .map_err(core("gains.sigma"))?
                    .with_scheme(s.ndo.scheme());
                self.execute(check, s, model, ndo, mude_control, progress)
            }
            ControllerKind::Usde => {
                let usde = Usde::new(k).map_err(core("gains.k"))?;
                self.execute(check, s, model, usde, usde_control, progress)
            }
            ControllerKind::Mude => {
                let mude = Mude::new(k).map_err(core("gains.k"))?;
                self.execute(check, s, model, mude, mude_control, progress)
            }
            ControllerKind::Gmo => {
                let gmo = Gmo::<N, T>::with_filter_constant(k).map_err(core("gains.k"))?;
                self.execute(check, s, model, gmo, mude_control, progress)
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn execute<P, R, E, C, T, const N: usize>(
        &self,
        check: &Check,
        s: &Setup<P, N>,
        model: &R,
        estimator: E,
        controller: C,
        progress: Option<&(dyn Fn(u64) + Sync)>,
    ) -> Result<Option<Trace>, Fault>
    where
        P: RobotModel<N>,
        T: Real,
        R: RobotModel<N, T>,
        E: Estimator<N, T>,
        C: Controller<N, T>,
    {
        let invalid = |field: &str, e: usde_core::error::Error| {
            Fault::Invalid(check.fail(field, e.to_string()))
        };
        let trace = match self.spec.timing {
            Timing::Continuous(timing) => {
                let control = ContinuousLoop::new(estimator, controller);
                let Some(progress) = progress else {
                    return Ok(None);
                };
                simulate::continuous(&s.plant, model, &control, &s.reference, timing, progress)?
            }
            Timing::Sampled(period, timing) => {
                let mut sensor = self.spec.sensor;
                let mut control = SampledLoop::new(estimator, controller, T::of(period))
                    .map_err(|e| invalid("execution.period", e))?;
                if let (Some(limits), FeedbackName::Applied) =
                    (&s.plant.torque_limits, self.spec.feedback)
                {
                    control = control
                        .with_torque_limits(limits.map(T::of))
                        .map_err(|e| invalid("execution.torque_limits", e))?;
                    sensor.applied_torque = true;
                }
                let control = control
                    .with_velocity(match sensor.loop_velocity() {
                        control_loop::Velocity::Measured => control_loop::Velocity::Measured,
                        control_loop::Velocity::FromPosition { filter } => {
                            control_loop::Velocity::FromPosition {
                                filter: T::of(filter),
                            }
                        }
                    })
                    .map_err(|e| invalid("sensor.velocity_filter", e))?;
                let Some(progress) = progress else {
                    return Ok(None);
                };
                simulate::sampled(
                    &s.plant,
                    model,
                    &control,
                    sensor,
                    &s.reference,
                    timing,
                    progress,
                )?
            }
        };
        Ok(Some(trace))
    }
}

/// Why building or running a controller stopped: a value refused (only when loading) or a
/// diverging simulation.
enum Fault {
    Invalid(ScenarioError),
    Sim(SimError),
}

impl From<SimError> for Fault {
    fn from(e: SimError) -> Self {
        Fault::Sim(e)
    }
}

impl From<Fault> for ScenarioError {
    fn from(f: Fault) -> Self {
        match f {
            Fault::Invalid(e) => e,
            Fault::Sim(e) => unreachable!("building a controller simulates nothing: {e}"),
        }
    }
}

/// The outcome of one controller on one scenario: plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Which controller ran.
    pub controller: ControllerKind,
    /// Everything recorded.
    pub trace: Trace,
    /// Its metrics (SPEC section 5).
    pub metrics: Metrics,
}
