//! The validated scenario: every field of the file checked once, at load, and kept as plain
//! values (per-joint lists of checked length), so that a run builds its typed parts from them
//! without checking again. The raw file ([`super::schema`]) is not kept.

use nalgebra::Vector3;
use usde_core::estimator::{Ndo, NdoScheme};
use usde_core::model::{CoriolisForm, Scara, ScaraParams};
use usde_urdf::{named, NamedArm, Selection};

pub(crate) use super::arm::Arm;
use super::arm::{expand_env, URDF_FRICTION_ELL};
use super::error::ScenarioError;
use super::schema::*;
use crate::disturbance::FrictionSign;
use crate::sensor::{SensorModel, Velocity};
use crate::simulate::{ContinuousTiming, SampledTiming};
use usde_core::compose::{defaults, Kind};
use usde_urdf::UrdfFriction;

pub(crate) struct Check<'a> {
    pub(crate) source: &'a str,
}

impl Check<'_> {
    pub(crate) fn fail(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            source: self.source.to_string(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if !v.is_finite() {
            return Err(self.fail(field, format!("must be finite, got {v}")));
        }
        if v <= 0.0 {
            return Err(self.fail(field, format!("must be positive, got {v}")));
        }
        Ok(v)
    }

    pub(crate) fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(field, format!("must be finite, got {v}")))
        }
    }

    /// A per-joint list: `n` entries, each finite (or positive).
    pub(crate) fn values(
        &self,
        field: &str,
        v: &[f64],
        n: usize,
        positive: bool,
    ) -> Result<Vec<f64>, ScenarioError> {
        if v.len() != n {
            return Err(self.fail(
                field,
                format!("needs {n} entries (one per joint), got {}", v.len()),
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
        Ok(v.to_vec())
    }
}

/// When the plant is stepped and the trace recorded.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Timing {
    Continuous(ContinuousTiming),
    Sampled(f64, SampledTiming),
}

/// A scenario, validated.
#[derive(Debug, Clone)]
pub(crate) struct Spec {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) duration: f64,
    pub(crate) controllers: Vec<Kind>,
    pub(crate) arm: Arm,
    pub(crate) friction: Option<FrictionValues>,
    /// The additive disturbances, checked.
    pub(crate) additive: Vec<AdditiveSpec>,
    /// The reference, checked.
    pub(crate) reference: ReferenceSpec,
    /// The filter constant `k` of the USDE, MUDE and GMO.
    pub(crate) k: f64,
    pub(crate) eta: Vec<f64>,
    pub(crate) k_s: Vec<f64>,
    pub(crate) ndo: Ndo,
    pub(crate) timing: Timing,
    /// The sensors of a sampled run (exact for a continuous one).
    pub(crate) sensor: SensorModel,
    pub(crate) torque_limits: Option<Vec<f64>>,
    pub(crate) feedback: FeedbackName,
    pub(crate) scalar: ScalarName,
}

/// The friction (28)-(30), checked.
#[derive(Debug, Clone)]
pub(crate) struct FrictionValues {
    pub(crate) ell: f64,
    pub(crate) zeta: Vec<f64>,
    pub(crate) psi: Vec<f64>,
    pub(crate) sign: FrictionSign,
}

impl Spec {
    /// Checks every field of `file`, naming the first bad one. `read` gives a URDF file's text.
    pub(crate) fn new(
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
        let n = arm.dof();
        let p = &file.plant;
        let friction = match &p.friction {
            None => None,
            Some(FrictionChoice::Value(fr)) => Some(FrictionValues {
                ell: check.positive("plant.friction.ell", fr.ell)?,
                zeta: check.values("plant.friction.zeta", &fr.zeta, n, true)?,
                psi: {
                    let psi = check.values("plant.friction.psi", &fr.psi, n, false)?;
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
                let Arm::Urdf { plant, .. } = &arm else {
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
                Some(FrictionValues {
                    ell: URDF_FRICTION_ELL,
                    zeta: plant.friction.clone(),
                    psi: plant.damping.clone(),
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
        for (i, a) in p.disturbance.iter().enumerate() {
            let field = format!("plant.disturbance[{i}]");
            additive.push(match a {
                AdditiveSpec::Sine {
                    amplitude,
                    frequency,
                } => AdditiveSpec::Sine {
                    amplitude: check.values(&format!("{field}.amplitude"), amplitude, n, false)?,
                    frequency: check.positive(&format!("{field}.frequency"), *frequency)?,
                },
                AdditiveSpec::Constant { value } => AdditiveSpec::Constant {
                    value: check.values(&format!("{field}.value"), value, n, false)?,
                },
            });
        }
        // The reference's acceleration must be a number too (`A omega^2`, `target / smoothing^2`):
        // else the first tick's torque is not finite and the field to blame is hidden.
        let accelerating = |field: &str, what: String, peak: f64, scale: f64| {
            if (peak * scale).is_finite() {
                Ok(())
            } else {
                Err(check.fail(field, what))
            }
        };
        let largest = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let reference = match &file.reference {
            ReferenceSpec::Sine { amplitude, omega } => {
                let amplitude = check.values("reference.amplitude", amplitude, n, false)?;
                let omega = check.positive("reference.omega", *omega)?;
                let what = format!(
                    "{omega:e} is too large: amplitude x omega^2, the reference's acceleration, is \
                     not a finite number"
                );
                accelerating("reference.omega", what, largest(&amplitude), omega * omega)?;
                ReferenceSpec::Sine { amplitude, omega }
            }
            ReferenceSpec::Step {
                target,
                start,
                smoothing,
            } => {
                let target = check.values("reference.target", target, n, false)?;
                let smoothing = check.positive("reference.smoothing", *smoothing)?;
                let what = format!(
                    "{smoothing:e} is too small: target / smoothing^2, the reference's \
                     acceleration, is not a finite number"
                );
                let scale = 1.0 / (smoothing * smoothing);
                accelerating("reference.smoothing", what, largest(&target), scale)?;
                ReferenceSpec::Step {
                    target,
                    start: check.finite("reference.start", *start)?,
                    smoothing,
                }
            }
        };
        // Every gain has its default (`usde_core::compose::defaults`), as the bindings do: `K`
        // the default bandwidth times each joint's `M_ii` at the zero pose of the controllers'
        // model.
        let g = &file.gains;
        let k = check.positive("gains.k", g.k.unwrap_or(defaults::K))?;
        let eta = match &g.eta {
            Some(eta) => check.values("gains.eta", eta, n, true)?,
            None => vec![defaults::ETA; n],
        };
        let k_s = match &g.k_s {
            Some(k_s) => check.values("gains.K", k_s, n, true)?,
            None => arm
                .controller_inertia()
                .map_err(|e| check.fail("gains.K", e))?
                .iter()
                .map(|m| defaults::feedback_gain(*m))
                .collect(),
        };
        let ndo = Ndo::new(check.positive("gains.sigma", g.sigma.unwrap_or(defaults::SIGMA))?)
            .map_err(|e| check.fail("gains.sigma", e.to_string()))?
            .with_scheme(match g.ndo_scheme {
                SchemeName::Exponential => NdoScheme::Exponential,
                SchemeName::ForwardEuler => NdoScheme::ForwardEuler,
            });
        let timing = Self::timing(check, &file)?;
        let sensor = Self::sensor(check, &file)?;
        let torque_limits = Self::torque_limits(check, &file, &arm)?;
        let (feedback, scalar) = match file.execution {
            Execution::Sampled {
                torque_feedback,
                scalar,
                ..
            } => (torque_feedback, scalar),
            Execution::Continuous { scalar, .. } => (FeedbackName::Applied, scalar),
        };
        let spec = Spec {
            name: file.name,
            description: file.description,
            duration: file.duration,
            controllers: file.controllers,
            arm,
            friction,
            additive,
            reference,
            k,
            eta,
            k_s,
            ndo,
            timing,
            sensor,
            torque_limits,
            feedback,
            scalar,
        };
        spec.metric_windows(check)?;
        Ok(spec)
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
                let friction_set = file
                    .controller_model
                    .as_ref()
                    .is_some_and(|o| o.friction.is_some());
                if friction_set {
                    return Err(check.fail(
                        "controller_model.friction",
                        "only applies to `model = \"urdf\"`",
                    ));
                }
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
                let g = match &p.gravity {
                    None => Vector3::new(0.0, 0.0, -9.81),
                    Some(g) => named::gravity(g).map_err(|e| check.fail("plant.gravity", e))?,
                };
                // Each arm opened as every front end opens one ([`NamedArm`]); the plant's
                // friction is the scenario's `plant.friction`, the controllers' as `friction` says.
                let load = |field: &str, path: &str, sel: &Selection, friction: UrdfFriction| {
                    let path = expand_env(path).map_err(|e| check.fail(field, e))?;
                    let text = read(&path)
                        .map_err(|e| check.fail(field, format!("cannot read {path}: {e}")))?;
                    let arm = NamedArm::open_text(&path, text, sel, false, friction, g)
                        .map_err(|e| check.fail(field, e.to_string()))?
                        .urdf
                        .ok_or_else(|| check.fail(field, "is not a URDF arm"))?;
                    Ok((arm, path))
                };
                let source = match file
                    .controller_model
                    .as_ref()
                    .and_then(|o| o.friction.as_deref())
                {
                    None => UrdfFriction::Auto,
                    Some(name) => name
                        .parse::<UrdfFriction>()
                        .map_err(|e| check.fail("controller_model.friction", e))?,
                };
                let chain = p.chain();
                let (plant, plant_path) = load("plant.urdf", path, &chain.selection(None), source)?;
                let controller = match &file.controller_model {
                    Some(o) if o.has_urdf_fields() => {
                        let field = if o.urdf.is_some() {
                            "controller_model.urdf"
                        } else {
                            "controller_model"
                        };
                        let other = o.chain();
                        let (arm, _) = load(
                            field,
                            o.urdf.as_deref().unwrap_or(path),
                            &chain.selection(Some(&other)),
                            source,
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
                Ok(Arm::Urdf {
                    plant,
                    plant_path,
                    controller,
                    gravity: g,
                    plant_scale: scale[0],
                    controller_scale: scale[1],
                })
            }
        }
    }

    fn timing(check: &Check, file: &File) -> Result<Timing, ScenarioError> {
        let duration = file.duration;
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
        match file.execution {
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

    fn sensor(check: &Check, file: &File) -> Result<SensorModel, ScenarioError> {
        let Some(s) = &file.sensor else {
            return Ok(SensorModel::EXACT);
        };
        if matches!(file.execution, Execution::Continuous { .. }) {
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

    /// The drive's torque limits, if the scenario sets any.
    fn torque_limits(
        check: &Check,
        file: &File,
        arm: &Arm,
    ) -> Result<Option<Vec<f64>>, ScenarioError> {
        let field = "execution.torque_limits";
        let Execution::Sampled {
            torque_limits: Some(spec),
            ..
        } = &file.execution
        else {
            return Ok(None);
        };
        match spec {
            LimitsSpec::Value(v) => Ok(Some(check.values(field, v, arm.dof(), true)?)),
            LimitsSpec::Named(name) if name == "urdf" => match arm {
                Arm::Urdf { plant, .. } => {
                    let limits: Vec<f64> = plant
                        .effort_limits
                        .iter()
                        .map(|l| l.unwrap_or(f64::INFINITY))
                        .collect();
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

    /// The time between two recorded samples [s].
    pub(crate) fn output_interval(&self) -> f64 {
        match &self.timing {
            Timing::Continuous(t) => t.step * t.output_every as f64,
            Timing::Sampled(ts, t) => ts * t.output_every as f64,
        }
    }

    /// Every metric needs samples: at least two in the second half (late max |e|) and two in
    /// [1 s, end] (estimation error).
    fn metric_windows(&self, check: &Check) -> Result<(), ScenarioError> {
        let dt = self.output_interval();
        let start = crate::metrics::ESTIMATION_WINDOW_START;
        let d = self.duration;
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
}
