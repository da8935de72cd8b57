//! Scenarios as data: a TOML file fixes the plant, its disturbances, the reference, the gains
//! (shared by every controller, as in the paper), the execution mode and the sensors.
//! [`Scenario::from_toml`] validates every field and names the bad one; [`Scenario::run`] runs
//! one controller. See `scenarios/*.toml` in the repository for the shipped ones.

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::Vector3;
use serde::Deserialize;
use usde_core::control_loop::{self, ContinuousLoop, SampledLoop};
use usde_core::controller::{Controller, MudeControl, UsdeControl};
use usde_core::estimator::{Estimator, Gmo, Mude, Ndo, NdoScheme, NoEstimator, Quantity, Usde};
use usde_core::model::{CoriolisForm, RobotModel, Scara, ScaraParams};
use usde_core::{Matrix, Real, Vector};
use usde_urdf::{with_dof, Selection, UrdfArm, MAX_DOF};

use crate::disturbance::{Additive, Friction, FrictionSign};
use crate::metrics::Metrics;
use crate::plant::Plant;
use crate::reference::Trajectory;
use crate::sensor::{SensorModel, Velocity};
use crate::simulate::{self, ContinuousTiming, SampledTiming, SimError};
use crate::trace::Trace;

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

// ---- the file format -------------------------------------------------------------------------

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    duration: f64,
    controllers: Vec<ControllerKind>,
    plant: PlantSpec,
    #[serde(default)]
    controller_model: Option<ModelOverride>,
    reference: ReferenceSpec,
    gains: Gains,
    execution: Execution,
    #[serde(default)]
    sensor: Option<SensorSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ModelName {
    Scara,
    Urdf,
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
enum CoriolisName {
    #[default]
    Christoffel,
    Printed,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantSpec {
    model: ModelName,
    /// The URDF file, relative to the scenario file (`model = "urdf"` only).
    #[serde(default)]
    urdf: Option<String>,
    /// Gravity in the URDF root frame [m/s^2] (`model = "urdf"` only; default `[0, 0, -9.81]`).
    #[serde(default)]
    gravity: Option<Vec<f64>>,
    /// Which arm of a URDF tree: the path from `root` to `tip`, other joints held at `lock` or 0.
    #[serde(default)]
    tip: Option<String>,
    #[serde(default)]
    root: Option<String>,
    #[serde(default)]
    lock: Option<BTreeMap<String, f64>>,
    #[serde(default)]
    coriolis: CoriolisName,
    #[serde(default)]
    params: ModelOverride,
    #[serde(default)]
    friction: Option<FrictionChoice>,
    #[serde(default)]
    disturbance: Vec<AdditiveSpec>,
}

/// The arm chosen in a URDF tree (`plant.tip`, `plant.root`, `plant.lock`; the same in
/// `controller_model`); `lock` maps a joint name to the value it is held at [rad or m].
#[derive(Debug, Clone, Default)]
struct ChainSpec {
    tip: Option<String>,
    root: Option<String>,
    lock: Option<BTreeMap<String, f64>>,
}

impl ChainSpec {
    fn is_set(&self) -> bool {
        self.tip.is_some() || self.root.is_some() || self.lock.is_some()
    }

    /// This selection, with what `over` sets replacing it.
    fn selection(&self, over: Option<&ChainSpec>) -> Selection {
        let pick = |a: &Option<String>, b: Option<&Option<String>>| match b {
            Some(Some(x)) => Some(x.clone()),
            _ => a.clone(),
        };
        let lock = over
            .and_then(|o| o.lock.as_ref())
            .or(self.lock.as_ref())
            .map(|l| l.iter().map(|(k, v)| (k.clone(), *v)).collect())
            .unwrap_or_default();
        Selection {
            tip: pick(&self.tip, over.map(|o| &o.tip)),
            root: pick(&self.root, over.map(|o| &o.root)),
            lock,
        }
    }
}

/// `plant.friction`: the paper's (28)-(30) with given constants, or `"urdf"` for the file's
/// `<dynamics damping friction>` (viscous `psi` and Coulomb `zeta`, `ell` = 0.1 rad/s, opposing
/// motion).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum FrictionChoice {
    Named(String),
    Table(FrictionSpec),
}

/// A model's parameters, changed: Table I with any field overridden (SCARA), or the URDF arm
/// with its last link's mass and inertia scaled (a payload), read from another file, or chosen
/// or held otherwise in the tree.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelOverride {
    l1: Option<f64>,
    l2: Option<f64>,
    m1: Option<f64>,
    m2: Option<f64>,
    m3: Option<f64>,
    m4: Option<f64>,
    last_mass_scale: Option<f64>,
    /// Another URDF file for the controllers' model (its arm must have the plant's joints).
    urdf: Option<String>,
    tip: Option<String>,
    root: Option<String>,
    lock: Option<BTreeMap<String, f64>>,
}

impl PlantSpec {
    fn chain(&self) -> ChainSpec {
        ChainSpec {
            tip: self.tip.clone(),
            root: self.root.clone(),
            lock: self.lock.clone(),
        }
    }
}

impl ModelOverride {
    fn chain(&self) -> ChainSpec {
        ChainSpec {
            tip: self.tip.clone(),
            root: self.root.clone(),
            lock: self.lock.clone(),
        }
    }

    fn has_urdf_fields(&self) -> bool {
        self.urdf.is_some() || self.chain().is_set()
    }
}

impl ModelOverride {
    fn has_scara_fields(&self) -> bool {
        [self.l1, self.l2, self.m1, self.m2, self.m3, self.m4]
            .iter()
            .any(Option::is_some)
    }

    fn apply(&self, base: ScaraParams) -> ScaraParams {
        ScaraParams {
            l1: self.l1.unwrap_or(base.l1),
            l2: self.l2.unwrap_or(base.l2),
            m1: self.m1.unwrap_or(base.m1),
            m2: self.m2.unwrap_or(base.m2),
            m3: self.m3.unwrap_or(base.m3),
            m4: self.m4.unwrap_or(base.m4),
        }
    }
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
enum SignName {
    #[default]
    Paper,
    Physical,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrictionSpec {
    ell: f64,
    zeta: Vec<f64>,
    psi: Vec<f64>,
    #[serde(default)]
    sign: SignName,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum AdditiveSpec {
    Sine { amplitude: Vec<f64>, frequency: f64 },
    Constant { value: Vec<f64> },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum ReferenceSpec {
    Sine {
        amplitude: Vec<f64>,
        omega: f64,
    },
    Step {
        target: Vec<f64>,
        start: f64,
        smoothing: f64,
    },
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum SchemeName {
    #[default]
    Exponential,
    ForwardEuler,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Gains {
    k: f64,
    eta: Vec<f64>,
    #[serde(rename = "K")]
    k_s: Vec<f64>,
    sigma: f64,
    #[serde(default)]
    ndo_scheme: SchemeName,
}

/// `[execution]` as written: a plain table, so that a wrong value is reported with its field's
/// path (an internally tagged enum would report only `execution`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExecutionSpec {
    mode: ModeName,
    #[serde(default)]
    step: Option<f64>,
    #[serde(default)]
    output_every: Option<f64>,
    #[serde(default)]
    period: Option<f64>,
    #[serde(default)]
    substeps: Option<usize>,
    #[serde(default)]
    scalar: ScalarName,
    #[serde(default)]
    torque_limits: Option<LimitsSpec>,
    #[serde(default)]
    torque_feedback: Option<FeedbackName>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ModeName {
    Continuous,
    Sampled,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(try_from = "ExecutionSpec")]
enum Execution {
    Continuous {
        step: f64,
        output_every: f64,
        scalar: ScalarName,
    },
    Sampled {
        period: f64,
        substeps: usize,
        output_every: Option<f64>,
        scalar: ScalarName,
        torque_limits: Option<LimitsSpec>,
        torque_feedback: FeedbackName,
    },
}

impl TryFrom<ExecutionSpec> for Execution {
    type Error = String;

    fn try_from(s: ExecutionSpec) -> Result<Self, String> {
        let required = |name: &str, mode: &str| {
            format!("`execution.{name}` is required with `mode = \"{mode}\"`")
        };
        match s.mode {
            ModeName::Continuous => {
                let sampled_only = [
                    ("period", s.period.is_some()),
                    ("substeps", s.substeps.is_some()),
                    ("torque_limits", s.torque_limits.is_some()),
                    ("torque_feedback", s.torque_feedback.is_some()),
                ];
                if let Some((name, _)) = sampled_only.iter().find(|(_, set)| *set) {
                    return Err(format!(
                        "`execution.{name}` only applies to `mode = \"sampled\"`"
                    ));
                }
                Ok(Execution::Continuous {
                    step: s.step.ok_or_else(|| required("step", "continuous"))?,
                    output_every: s
                        .output_every
                        .ok_or_else(|| required("output_every", "continuous"))?,
                    scalar: s.scalar,
                })
            }
            ModeName::Sampled => {
                if s.step.is_some() {
                    return Err(
                        "`execution.step` only applies to `mode = \"continuous\"`".to_string()
                    );
                }
                Ok(Execution::Sampled {
                    period: s.period.ok_or_else(|| required("period", "sampled"))?,
                    substeps: s.substeps.ok_or_else(|| required("substeps", "sampled"))?,
                    output_every: s.output_every,
                    scalar: s.scalar,
                    torque_limits: s.torque_limits,
                    torque_feedback: s.torque_feedback.unwrap_or_default(),
                })
            }
        }
    }
}

/// The drive's torque limits: one per joint, or `"urdf"` for the file's `effort` limits.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum LimitsSpec {
    Values(Vec<f64>),
    Named(String),
}

/// What the estimator is fed when the drive saturates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum FeedbackName {
    /// The loop knows the limits, clamps its command and gets the drive's report.
    #[default]
    Applied,
    /// The naive loop: it knows no limits and feeds its unclamped command (winds up).
    Commanded,
}

/// The scalar the controllers compute in (the plant is always `f64`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ScalarName {
    #[default]
    F64,
    F32,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum VelocityName {
    #[default]
    Exact,
    BackwardDifference,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorSpec {
    #[serde(default)]
    quantization: Option<f64>,
    #[serde(default)]
    noise_std: f64,
    #[serde(default)]
    velocity: VelocityName,
    #[serde(default)]
    velocity_filter: Option<f64>,
    #[serde(default)]
    seed: u64,
}

// ---- validation ------------------------------------------------------------------------------

struct Check<'a> {
    source: &'a str,
}

impl Check<'_> {
    fn fail(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            source: self.source.to_string(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if !v.is_finite() {
            return Err(self.fail(field, format!("must be finite, got {v}")));
        }
        if v <= 0.0 {
            return Err(self.fail(field, format!("must be positive, got {v}")));
        }
        Ok(v)
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(field, format!("must be finite, got {v}")))
        }
    }

    fn vector<const N: usize>(
        &self,
        field: &str,
        v: &[f64],
        positive: bool,
    ) -> Result<Vector<N>, ScenarioError> {
        if v.len() != N {
            return Err(self.fail(
                field,
                format!("needs {N} entries (one per joint), got {}", v.len()),
            ));
        }
        for (i, &x) in v.iter().enumerate() {
            let f = format!("{field}[{i}]");
            if positive {
                self.positive(&f, x)?;
            } else {
                self.finite(&f, x)?;
            }
        }
        Ok(Vector::<N>::from_column_slice(v))
    }
}

/// The friction steepness used with `plant.friction = "urdf"` [rad/s] (the paper's).
const URDF_FRICTION_ELL: f64 = 0.1;

/// `path` with every `${NAME}` replaced by that environment variable (so that a scenario can
/// name a file where the user keeps it, such as a package's robot descriptions).
fn expand_env(path: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = path;
    while let Some(start) = rest.find("${") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after
            .find('}')
            .ok_or_else(|| format!("`{path}`: `${{` without its closing `}}`"))?;
        let name = &after[..end];
        let value = std::env::var(name)
            .map_err(|_| format!("`{path}`: the environment variable {name} is not set"))?;
        out.push_str(&value);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Everything a run needs, built and validated for an arm of `N` joints.
struct Setup<P, const N: usize> {
    plant: Plant<P, N>,
    reference: Trajectory<N>,
    eta: Matrix<N>,
    k_s: Matrix<N>,
    k: f64,
    ndo: Ndo,
}

/// The arm of a scenario: the plant's model and the controllers' model.
#[derive(Debug, Clone)]
enum Arm {
    Scara {
        plant: Scara,
        controller: Scara,
    },
    Urdf {
        plant: UrdfArm,
        /// The controllers' arm: the plant's, or read again with `controller_model`'s file or
        /// selection (the same joints).
        controller: UrdfArm,
        gravity: Vector3<f64>,
        /// Last-link mass scale of the plant and of the controllers' model.
        plant_scale: f64,
        controller_scale: f64,
    },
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
    file: File,
    arm: Arm,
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
        let file: File = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let mut message = inner.message().to_string();
            if let Some(span) = inner.span() {
                let line = text[..span.start.min(text.len())].lines().count().max(1);
                message = format!("{message} (line {line})");
            }
            check.fail(if path == "." { "" } else { &path }, message)
        })?;
        let scenario = Self::validate(&check, file, read)?;
        Ok(scenario)
    }

    fn arm(
        check: &Check,
        file: &File,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Arm, ScenarioError> {
        let p = &file.plant;
        let overrides = [
            ("plant.params", Some(&p.params)),
            ("controller_model", file.controller_model.as_ref()),
        ];
        if p.params.has_urdf_fields() {
            return Err(check.fail(
                "plant.params",
                "urdf, tip, root and lock are set on `plant` itself (plant.urdf, plant.tip, ...)",
            ));
        }
        match p.model {
            ModelName::Scara => {
                let urdf_only = [
                    ("plant.urdf", p.urdf.is_some()),
                    ("plant.gravity", p.gravity.is_some()),
                    ("plant.tip", p.tip.is_some()),
                    ("plant.root", p.root.is_some()),
                    ("plant.lock", p.lock.is_some()),
                    (
                        "controller_model",
                        file.controller_model
                            .as_ref()
                            .is_some_and(ModelOverride::has_urdf_fields),
                    ),
                ];
                if let Some((field, _)) = urdf_only.iter().find(|(_, set)| *set) {
                    return Err(check.fail(field, "only applies to `model = \"urdf\"`"));
                }
                for (field, o) in overrides {
                    if o.is_some_and(|o| o.last_mass_scale.is_some()) {
                        return Err(check.fail(
                            &format!("{field}.last_mass_scale"),
                            "only applies to `model = \"urdf\"` (set m4 for the SCARA)",
                        ));
                    }
                }
                let form = match p.coriolis {
                    CoriolisName::Christoffel => CoriolisForm::Christoffel,
                    CoriolisName::Printed => CoriolisForm::Printed,
                };
                let scara = |field: &str, o: &ModelOverride| {
                    Scara::new(o.apply(ScaraParams::PAPER), form)
                        .map_err(|e| check.fail(field, e.to_string()))
                };
                let plant = scara("plant.params", &p.params)?;
                let controller = match &file.controller_model {
                    Some(o) => scara("controller_model", o)?,
                    None => plant,
                };
                Ok(Arm::Scara { plant, controller })
            }
            ModelName::Urdf => {
                let Some(path) = &p.urdf else {
                    return Err(check.fail("plant.urdf", "is required with `model = \"urdf\"`"));
                };
                let mut scale = [1.0; 2];
                for (k, (field, o)) in overrides.iter().enumerate() {
                    let Some(o) = o else { continue };
                    if o.has_scara_fields() {
                        return Err(check.fail(field, "l1 to m4 only apply to `model = \"scara\"`"));
                    }
                    if let Some(x) = o.last_mass_scale {
                        scale[k] = check.positive(&format!("{field}.last_mass_scale"), x)?;
                    }
                }
                if file.controller_model.is_none() {
                    scale[1] = scale[0]; // the controllers know the plant
                }
                if matches!(p.coriolis, CoriolisName::Printed) {
                    return Err(check.fail("plant.coriolis", "`printed` only applies to the SCARA"));
                }
                let load = |field: &str, path: &str, sel: &Selection| {
                    let path = expand_env(path).map_err(|e| check.fail(field, e))?;
                    let text = read(&path)
                        .map_err(|e| check.fail(field, format!("cannot read {path}: {e}")))?;
                    UrdfArm::load(&path, &text, sel).map_err(|e| check.fail(field, e.to_string()))
                };
                let chain = p.chain();
                let plant = load("plant.urdf", path, &chain.selection(None))?;
                let controller = match &file.controller_model {
                    Some(o) if o.has_urdf_fields() => {
                        let field = if o.urdf.is_some() {
                            "controller_model.urdf"
                        } else {
                            "controller_model"
                        };
                        let other = o.chain();
                        let arm = load(
                            field,
                            o.urdf.as_deref().unwrap_or(path),
                            &chain.selection(Some(&other)),
                        )?;
                        if arm.joint_names != plant.joint_names {
                            return Err(check.fail(
                                field,
                                format!(
                                    "the controllers' arm has joints {:?}, the plant's {:?}; they must be the same",
                                    arm.joint_names, plant.joint_names
                                ),
                            ));
                        }
                        arm
                    }
                    _ => plant.clone(),
                };
                let g = match &p.gravity {
                    None => Vector3::new(0.0, 0.0, -9.81),
                    Some(g) => Vector3::from(check.vector::<3>("plant.gravity", g, false)?),
                };
                Ok(Arm::Urdf {
                    plant,
                    controller,
                    gravity: g,
                    plant_scale: scale[0],
                    controller_scale: scale[1],
                })
            }
        }
    }

    fn validate(
        check: &Check,
        file: File,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, ScenarioError> {
        if file.name.trim().is_empty()
            || !file
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(check.fail(
                "name",
                "must be non-empty and use only letters, digits, '-' and '_' (it names folders)",
            ));
        }
        check.positive("duration", file.duration)?;
        if file.controllers.is_empty() {
            return Err(check.fail("controllers", "must list at least one controller"));
        }
        for (i, c) in file.controllers.iter().enumerate() {
            if file.controllers[..i].contains(c) {
                return Err(check.fail(
                    "controllers",
                    format!("`{}` is listed twice (each names an output file)", c.name()),
                ));
            }
        }
        let arm = Self::arm(check, &file, read)?;
        let scenario = Self {
            source: check.source.to_string(),
            file,
            arm,
        };
        // Build everything once, so that a run cannot fail on a parameter.
        match &scenario.arm {
            Arm::Scara { plant, .. } => {
                scenario.setup::<2, _>(check, *plant)?;
            }
            Arm::Urdf {
                plant: arm,
                controller,
                gravity,
                ..
            } => {
                with_dof!(arm.dof(), N => {
                    let chain = arm.chain::<N>(*gravity).map_err(|e| check.fail("plant.urdf", e.to_string()))?;
                    controller.chain::<N>(*gravity).map_err(|e| check.fail("controller_model", e.to_string()))?;
                    scenario.setup::<N, _>(check, chain)?;
                }, return Err(check.fail("plant.urdf", format!("{} moving joints; 1 to {MAX_DOF} are supported", arm.dof()))))
            }
        }
        scenario.metric_windows(check)?;
        scenario.sensor(check)?;
        Ok(scenario)
    }

    fn setup<const N: usize, P: RobotModel<N>>(
        &self,
        check: &Check,
        model: P,
    ) -> Result<Setup<P, N>, ScenarioError> {
        let f = &self.file;
        let friction = match &f.plant.friction {
            None => None,
            Some(FrictionChoice::Table(fr)) => Some(Friction {
                ell: check.positive("plant.friction.ell", fr.ell)?,
                zeta: check.vector("plant.friction.zeta", &fr.zeta, true)?,
                psi: {
                    let psi: Vector<N> = check.vector("plant.friction.psi", &fr.psi, false)?;
                    if psi.iter().any(|&x| x < 0.0) {
                        return Err(check.fail("plant.friction.psi", "must not be negative"));
                    }
                    psi
                },
                sign: match fr.sign {
                    SignName::Paper => FrictionSign::Paper,
                    SignName::Physical => FrictionSign::Physical,
                },
            }),
            Some(FrictionChoice::Named(name)) if name == "urdf" => {
                let Arm::Urdf { plant, .. } = &self.arm else {
                    return Err(check.fail("plant.friction", "`\"urdf\"` needs a URDF plant"));
                };
                if plant
                    .damping
                    .iter()
                    .chain(&plant.friction)
                    .all(|&x| x == 0.0)
                {
                    return Err(check.fail(
                        "plant.friction",
                        "the URDF gives no <dynamics damping friction> on the arm's joints",
                    ));
                }
                Some(Friction {
                    ell: URDF_FRICTION_ELL,
                    zeta: Vector::<N>::from_fn(|i, _| plant.friction[i]),
                    psi: Vector::<N>::from_fn(|i, _| plant.damping[i]),
                    sign: FrictionSign::Physical,
                })
            }
            Some(FrictionChoice::Named(other)) => {
                return Err(check.fail(
                    "plant.friction",
                    format!("expected a table (ell, zeta, psi) or \"urdf\", got {other:?}"),
                ))
            }
        };
        let mut additive = Vec::new();
        for (i, a) in f.plant.disturbance.iter().enumerate() {
            let field = format!("plant.disturbance[{i}]");
            additive.push(match a {
                AdditiveSpec::Sine {
                    amplitude,
                    frequency,
                } => Additive::Sine {
                    amplitude: check.vector(&format!("{field}.amplitude"), amplitude, false)?,
                    frequency: check.positive(&format!("{field}.frequency"), *frequency)?,
                },
                AdditiveSpec::Constant { value } => Additive::Constant {
                    value: check.vector(&format!("{field}.value"), value, false)?,
                },
            });
        }
        let reference = match &f.reference {
            ReferenceSpec::Sine { amplitude, omega } => Trajectory::Sine {
                amplitude: check.vector("reference.amplitude", amplitude, false)?,
                omega: check.positive("reference.omega", *omega)?,
            },
            ReferenceSpec::Step {
                target,
                start,
                smoothing,
            } => Trajectory::Step {
                target: check.vector("reference.target", target, false)?,
                start: check.finite("reference.start", *start)?,
                smoothing: check.positive("reference.smoothing", *smoothing)?,
            },
        };
        let g = &f.gains;
        let k = check.positive("gains.k", g.k)?;
        let eta = Matrix::<N>::from_diagonal(&check.vector::<N>("gains.eta", &g.eta, true)?);
        let k_s = Matrix::<N>::from_diagonal(&check.vector::<N>("gains.K", &g.k_s, true)?);
        let ndo = Ndo::new(check.positive("gains.sigma", g.sigma)?)
            .map_err(|e| check.fail("gains.sigma", e.to_string()))?
            .with_scheme(match g.ndo_scheme {
                SchemeName::Exponential => NdoScheme::Exponential,
                SchemeName::ForwardEuler => NdoScheme::ForwardEuler,
            });
        Ok(Setup {
            plant: Plant {
                model,
                friction,
                additive,
                torque_limits: self.torque_limits::<N>(check)?,
            },
            reference,
            eta,
            k_s,
            k,
            ndo,
        })
    }

    /// The drive's torque limits, if the scenario sets any.
    fn torque_limits<const N: usize>(
        &self,
        check: &Check,
    ) -> Result<Option<Vector<N>>, ScenarioError> {
        let field = "execution.torque_limits";
        let Execution::Sampled {
            torque_limits: Some(spec),
            ..
        } = &self.file.execution
        else {
            return Ok(None);
        };
        match spec {
            LimitsSpec::Values(v) => Ok(Some(check.vector(field, v, true)?)),
            LimitsSpec::Named(name) if name == "urdf" => match &self.arm {
                Arm::Urdf { plant: arm, .. } => {
                    let limits = arm
                        .torque_limits::<N>()
                        .ok_or_else(|| check.fail(field, "joint count mismatch"))?;
                    if limits.iter().all(|l| l.is_infinite()) {
                        return Err(check.fail(field, "the URDF gives no `effort` limit"));
                    }
                    Ok(Some(limits))
                }
                Arm::Scara { .. } => Err(check.fail(field, "`\"urdf\"` needs a URDF plant")),
            },
            LimitsSpec::Named(other) => Err(check.fail(
                field,
                format!("expected a list of limits or \"urdf\", got {other:?}"),
            )),
        }
    }

    fn feedback(&self) -> FeedbackName {
        match self.file.execution {
            Execution::Sampled {
                torque_feedback, ..
            } => torque_feedback,
            Execution::Continuous { .. } => FeedbackName::Applied,
        }
    }

    fn timing(&self, check: &Check) -> Result<Timing, ScenarioError> {
        let duration = self.file.duration;
        let steps_of = |field: &str, every: f64, unit: f64| -> Result<usize, ScenarioError> {
            check.positive(field, every)?;
            let n = (every / unit).round();
            if n < 1.0 || ((n * unit) - every).abs() > 1e-9 * every {
                return Err(check.fail(
                    field,
                    format!("must be a whole multiple of the step {unit}, got {every}"),
                ));
            }
            Ok(n as usize)
        };
        match self.file.execution {
            Execution::Continuous {
                step, output_every, ..
            } => {
                let step = check.positive("execution.step", step)?;
                if step > duration {
                    return Err(check.fail("execution.step", "is longer than the run"));
                }
                let every = steps_of("execution.output_every", output_every, step)?;
                Ok(Timing::Continuous(ContinuousTiming {
                    duration,
                    step,
                    output_every: every,
                }))
            }
            Execution::Sampled {
                period,
                substeps,
                output_every,
                ..
            } => {
                let period = check.positive("execution.period", period)?;
                if period > duration {
                    return Err(check.fail("execution.period", "is longer than the run"));
                }
                if substeps == 0 {
                    return Err(check.fail("execution.substeps", "must be at least 1"));
                }
                let every = match output_every {
                    None => 1,
                    Some(e) => steps_of("execution.output_every", e, period)?,
                };
                Ok(Timing::Sampled(
                    period,
                    SampledTiming {
                        duration,
                        substeps,
                        output_every: every,
                    },
                ))
            }
        }
    }

    /// The output interval [s]: the time between two recorded samples.
    fn output_interval(timing: &Timing) -> f64 {
        match timing {
            Timing::Continuous(t) => t.step * t.output_every as f64,
            Timing::Sampled(ts, t) => ts * t.output_every as f64,
        }
    }

    /// Every metric needs samples: at least two in the second half (late max |e|) and two in
    /// [1 s, end] (estimation error).
    fn metric_windows(&self, check: &Check) -> Result<(), ScenarioError> {
        let timing = self.timing(check)?;
        let dt = Self::output_interval(&timing);
        let start = crate::metrics::ESTIMATION_WINDOW_START;
        let d = self.file.duration;
        if d < start + dt {
            return Err(check.fail(
                "duration",
                format!(
                    "{d} s is too short: the estimation error is measured over [{start} s, end], \
                     which needs at least two output samples ({dt} s apart)"
                ),
            ));
        }
        if d / 2.0 < dt {
            return Err(check.fail(
                "execution.output_every",
                format!(
                    "{dt} s between samples leaves fewer than two in the second half of the run"
                ),
            ));
        }
        Ok(())
    }

    /// What one controller's run costs: plant integration steps and recorded samples.
    pub fn work(&self) -> Work {
        let check = Check {
            source: &self.source,
        };
        match self.timing(&check) {
            Ok(Timing::Continuous(t)) => {
                let steps = t.duration / t.step;
                Work {
                    steps,
                    samples: steps / t.output_every as f64,
                }
            }
            Ok(Timing::Sampled(ts, t)) => {
                let ticks = t.duration / ts;
                Work {
                    steps: ticks * t.substeps as f64,
                    samples: ticks / t.output_every as f64,
                }
            }
            Err(_) => Work {
                steps: f64::INFINITY,
                samples: f64::INFINITY,
            },
        }
    }

    /// Refuses a scenario whose runs would cost more than `budget`, naming the field to change.
    pub fn check_budget(&self, budget: &Budget) -> Result<(), ScenarioError> {
        let check = Check {
            source: &self.source,
        };
        let w = self.work();
        let field = match self.file.execution {
            Execution::Continuous { .. } => "execution.step",
            Execution::Sampled { .. } => "execution.substeps",
        };
        if w.steps.is_nan() || w.steps > budget.steps {
            return Err(check.fail(
                if self.file.duration > 1e6 {
                    "duration"
                } else {
                    field
                },
                format!(
                    "the run needs {:.3e} plant steps per controller ({} s); the budget is {:.0e} \
                     (raise it with --max-steps)",
                    w.steps, self.file.duration, budget.steps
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

    fn sensor(&self, check: &Check) -> Result<SensorModel, ScenarioError> {
        let Some(s) = &self.file.sensor else {
            return Ok(SensorModel::EXACT);
        };
        if matches!(self.file.execution, Execution::Continuous { .. }) {
            return Err(check.fail(
                "sensor",
                "sensor models need `execution.mode = \"sampled\"` (continuous runs see the exact state)",
            ));
        }
        let quantization = match s.quantization {
            None => None,
            Some(q) => Some(check.positive("sensor.quantization", q)?),
        };
        let noise_std = check.finite("sensor.noise_std", s.noise_std)?;
        if noise_std < 0.0 {
            return Err(check.fail("sensor.noise_std", "must not be negative"));
        }
        let velocity = match (s.velocity, s.velocity_filter) {
            (VelocityName::Exact, None) => Velocity::Exact,
            (VelocityName::Exact, Some(_)) => {
                return Err(check.fail(
                    "sensor.velocity_filter",
                    "only applies to `velocity = \"backward-difference\"`",
                ))
            }
            (VelocityName::BackwardDifference, Some(f)) => Velocity::BackwardDifference {
                filter: check.positive("sensor.velocity_filter", f)?,
            },
            (VelocityName::BackwardDifference, None) => {
                return Err(check.fail(
                    "sensor.velocity_filter",
                    "is required with `velocity = \"backward-difference\"`",
                ))
            }
        };
        Ok(SensorModel {
            quantization,
            noise_std,
            velocity,
            seed: s.seed,
            applied_torque: false,
        })
    }

    /// Where the scenario came from (the `source` given to [`Scenario::from_toml`]).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The scenario's name (it names the output folder).
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Its one-line description.
    pub fn description(&self) -> &str {
        &self.file.description
    }

    /// The controllers it compares, in file order.
    pub fn controllers(&self) -> &[ControllerKind] {
        &self.file.controllers
    }

    /// Run length \[s\].
    pub fn duration(&self) -> f64 {
        self.file.duration
    }

    /// What is implausible but loadable in the scenario's URDF files (see
    /// [`UrdfArm::warnings`]), each naming the field; `usde run --strict` refuses them.
    pub fn warnings(&self) -> Vec<String> {
        let Arm::Urdf {
            plant, controller, ..
        } = &self.arm
        else {
            return Vec::new();
        };
        let mut out: Vec<String> = plant
            .warnings
            .iter()
            .map(|w| format!("{}: plant.urdf: {w}", self.source))
            .collect();
        for w in &controller.warnings {
            let line = format!("{}: controller_model: {w}", self.source);
            if !plant.warnings.contains(w) {
                out.push(line);
            }
        }
        out
    }

    /// Number of joints of the arm.
    pub fn joints(&self) -> usize {
        match &self.arm {
            Arm::Scara { .. } => 2,
            Arm::Urdf { plant, .. } => plant.dof(),
        }
    }

    /// Whether the run is sampled-data (otherwise continuous).
    pub fn is_sampled(&self) -> bool {
        matches!(self.file.execution, Execution::Sampled { .. })
    }

    /// Number of output samples after `t = 0`, for progress bars.
    pub fn output_samples(&self) -> u64 {
        let check = Check {
            source: &self.source,
        };
        match self.timing(&check) {
            Ok(Timing::Continuous(t)) => {
                ((t.duration / t.step).round() as u64) / t.output_every as u64
            }
            Ok(Timing::Sampled(ts, t)) => {
                ((t.duration / ts).round() as u64) / t.output_every as u64
            }
            Err(_) => 0,
        }
    }

    /// Runs one controller. `progress` is called with the number of output samples done since
    /// its last call.
    pub fn run(
        &self,
        kind: ControllerKind,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<RunResult, RunError> {
        let check = Check {
            source: &self.source,
        };
        let f32_model = |e: String| check.fail("execution.scalar", e);
        let trace = match &self.arm {
            Arm::Scara { plant, controller } => {
                let setup = self.setup::<2, _>(&check, *plant)?;
                match self.scalar() {
                    ScalarName::F64 => {
                        self.run_setup(&check, &setup, controller, kind, progress)?
                    }
                    ScalarName::F32 => {
                        let model =
                            Scara::<f32>::new(controller.params(), controller.coriolis_form())
                                .map_err(|e| f32_model(e.to_string()))?;
                        self.run_setup(&check, &setup, &model, kind, progress)?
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
                let chain = plant
                    .chain::<N>(*gravity)
                    .map_err(|e| check.fail("plant.urdf", e.to_string()))?
                    .with_last_mass_scaled(*plant_scale);
                let model = controller
                    .chain::<N>(*gravity)
                    .map_err(|e| check.fail("controller_model", e.to_string()))?
                    .with_last_mass_scaled(*controller_scale);
                let setup = self.setup::<N, _>(&check, chain)?;
                match self.scalar() {
                    ScalarName::F64 => self.run_setup(&check, &setup, &model, kind, progress)?,
                    ScalarName::F32 => {
                        let model = model.cast::<f32>().map_err(|e| f32_model(e.to_string()))?;
                        self.run_setup(&check, &setup, &model, kind, progress)?
                    }
                }
            }, return Err(check.fail("plant.urdf", "unsupported number of joints").into())),
        };
        let metrics = Metrics::of(&trace, kind.quantity());
        Ok(RunResult {
            controller: kind,
            trace,
            metrics,
        })
    }

    fn scalar(&self) -> ScalarName {
        match self.file.execution {
            Execution::Continuous { scalar, .. } | Execution::Sampled { scalar, .. } => scalar,
        }
    }

    fn run_setup<P, R, T, const N: usize>(
        &self,
        check: &Check,
        s: &Setup<P, N>,
        model: &R,
        kind: ControllerKind,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Trace, RunError>
    where
        P: RobotModel<N>,
        T: Real,
        R: RobotModel<N, T>,
    {
        let core = |field: &'static str| {
            move |e: usde_core::error::Error| check.fail(field, e.to_string())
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
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Trace, RunError>
    where
        P: RobotModel<N>,
        T: Real,
        R: RobotModel<N, T>,
        E: Estimator<N, T>,
        C: Controller<N, T>,
    {
        let trace = match self.timing(check)? {
            Timing::Continuous(timing) => {
                let control = ContinuousLoop::new(estimator, controller);
                simulate::continuous(&s.plant, model, &control, &s.reference, timing, progress)?
            }
            Timing::Sampled(period, timing) => {
                let mut sensor = self.sensor(check)?;
                let mut control = SampledLoop::new(estimator, controller, T::of(period))
                    .map_err(|e| check.fail("execution.period", e.to_string()))?;
                if let (Some(limits), FeedbackName::Applied) =
                    (&s.plant.torque_limits, self.feedback())
                {
                    control = control
                        .with_torque_limits(limits.map(T::of))
                        .map_err(|e| check.fail("execution.torque_limits", e.to_string()))?;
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
                    .map_err(|e| check.fail("sensor.velocity_filter", e.to_string()))?;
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
        Ok(trace)
    }
}

enum Timing {
    Continuous(ContinuousTiming),
    Sampled(f64, SampledTiming),
}

/// A run that could not complete.
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// A parameter was refused (cannot happen for a scenario that loaded).
    Invalid(ScenarioError),
    /// The simulation diverged.
    Sim(SimError),
}

impl From<ScenarioError> for RunError {
    fn from(e: ScenarioError) -> Self {
        RunError::Invalid(e)
    }
}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Invalid(e) => e.fmt(f),
            RunError::Sim(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for RunError {}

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
