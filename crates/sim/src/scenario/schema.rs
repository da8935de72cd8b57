//! The scenario file's schema, as written (serde): what [`super::spec`] validates, once. Nothing
//! here is used after loading.

use std::collections::BTreeMap;

use serde::Deserialize;
use usde_core::model::ScaraParams;
use usde_urdf::Selection;

use usde_core::compose::Kind;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct File {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) description: String,
    pub(crate) duration: f64,
    pub(crate) controllers: Vec<Kind>,
    pub(crate) plant: PlantSpec,
    #[serde(default)]
    pub(crate) controller_model: Option<ModelOverride>,
    pub(crate) reference: ReferenceSpec,
    #[serde(default)]
    pub(crate) gains: Gains,
    pub(crate) execution: Execution,
    #[serde(default)]
    pub(crate) sensor: Option<SensorSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum ModelName {
    Scara,
    Urdf,
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum CoriolisName {
    #[default]
    Christoffel,
    Printed,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlantSpec {
    pub(crate) model: ModelName,
    /// The URDF file, relative to the scenario file (`model = "urdf"` only).
    #[serde(default)]
    pub(crate) urdf: Option<String>,
    /// Gravity in the URDF root frame [m/s^2] (`model = "urdf"` only; default `[0, 0, -9.81]`).
    #[serde(default)]
    pub(crate) gravity: Option<Vec<f64>>,
    /// Which arm of a URDF tree: the path from `root` to `tip`, other joints held at `lock` or 0.
    #[serde(default)]
    pub(crate) tip: Option<String>,
    #[serde(default)]
    pub(crate) root: Option<String>,
    #[serde(default)]
    pub(crate) lock: Option<BTreeMap<String, f64>>,
    #[serde(default)]
    pub(crate) coriolis: CoriolisName,
    #[serde(default)]
    pub(crate) params: ModelOverride,
    #[serde(default)]
    pub(crate) friction: Option<FrictionChoice>,
    #[serde(default)]
    pub(crate) disturbance: Vec<AdditiveSpec>,
}

/// The arm chosen in a URDF tree (`plant.tip`, `plant.root`, `plant.lock`; the same in
/// `controller_model`); `lock` maps a joint name to the value it is held at [rad or m].
#[derive(Debug, Clone, Default)]
pub(crate) struct ChainSpec {
    pub(crate) tip: Option<String>,
    pub(crate) root: Option<String>,
    pub(crate) lock: Option<BTreeMap<String, f64>>,
}

impl ChainSpec {
    pub(crate) fn is_set(&self) -> bool {
        self.tip.is_some() || self.root.is_some() || self.lock.is_some()
    }

    /// This selection, with what `over` sets replacing it.
    pub(crate) fn selection(&self, over: Option<&ChainSpec>) -> Selection {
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
pub(crate) type FrictionChoice = NameOr<FrictionSpec>;

/// A field that holds a name (`"urdf"`: take it from the URDF) or a value of its own form (a
/// table, a list). Read by what the file holds, so that an error inside the value (a
/// misspelled key, a bad `sign`, a bad entry) is reported as itself, not as serde's "did not
/// match any variant of untagged enum".
#[derive(Debug, Clone)]
pub(crate) enum NameOr<T> {
    Named(String),
    Value(T),
}

/// What a [`NameOr`] field expects, for its error message.
pub(crate) trait Expected {
    const EXPECTED: &'static str;
}

impl Expected for FrictionSpec {
    const EXPECTED: &'static str = "\"urdf\" or a table with ell, zeta, psi and optionally sign";
}

impl Expected for Vec<f64> {
    const EXPECTED: &'static str = "\"urdf\" or a list of one limit per joint";
}

impl<'de, T: Deserialize<'de> + Expected> Deserialize<'de> for NameOr<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Either<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Expected> serde::de::Visitor<'de> for Either<T> {
            type Value = NameOr<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(T::EXPECTED)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(NameOr::Named(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(NameOr::Value)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Self::Value, A::Error> {
                T::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(NameOr::Value)
            }
        }
        d.deserialize_any(Either(std::marker::PhantomData))
    }
}

/// A model's parameters, changed: Table I with any field overridden (SCARA), or the URDF arm
/// with its last link's mass and inertia scaled (a payload), read from another file, or chosen
/// or held otherwise in the tree.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ModelOverride {
    pub(crate) l1: Option<f64>,
    pub(crate) l2: Option<f64>,
    pub(crate) m1: Option<f64>,
    pub(crate) m2: Option<f64>,
    pub(crate) m3: Option<f64>,
    pub(crate) m4: Option<f64>,
    pub(crate) last_mass_scale: Option<f64>,
    /// Another URDF file for the controllers' model (its arm must have the plant's joints).
    pub(crate) urdf: Option<String>,
    /// Whether the controllers' model takes the URDF's `<dynamics>` friction: `auto` (only
    /// from a file `usde identify` wrote), `use` or `ignore`.
    pub(crate) friction: Option<String>,
    pub(crate) tip: Option<String>,
    pub(crate) root: Option<String>,
    pub(crate) lock: Option<BTreeMap<String, f64>>,
}

impl PlantSpec {
    pub(crate) fn chain(&self) -> ChainSpec {
        ChainSpec {
            tip: self.tip.clone(),
            root: self.root.clone(),
            lock: self.lock.clone(),
        }
    }
}

impl ModelOverride {
    pub(crate) fn chain(&self) -> ChainSpec {
        ChainSpec {
            tip: self.tip.clone(),
            root: self.root.clone(),
            lock: self.lock.clone(),
        }
    }

    pub(crate) fn has_urdf_fields(&self) -> bool {
        self.urdf.is_some() || self.chain().is_set()
    }
}

impl ModelOverride {
    pub(crate) fn has_scara_fields(&self) -> bool {
        [self.l1, self.l2, self.m1, self.m2, self.m3, self.m4]
            .iter()
            .any(Option::is_some)
    }

    pub(crate) fn apply(&self, base: ScaraParams) -> ScaraParams {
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
pub(crate) enum SignName {
    #[default]
    Paper,
    Physical,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FrictionSpec {
    pub(crate) ell: f64,
    pub(crate) zeta: Vec<f64>,
    pub(crate) psi: Vec<f64>,
    #[serde(default)]
    pub(crate) sign: SignName,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum AdditiveSpec {
    Sine { amplitude: Vec<f64>, frequency: f64 },
    Constant { value: Vec<f64> },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum ReferenceSpec {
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
pub(crate) enum SchemeName {
    #[default]
    Exponential,
    ForwardEuler,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Gains {
    #[serde(default)]
    pub(crate) k: Option<f64>,
    #[serde(default)]
    pub(crate) eta: Option<Vec<f64>>,
    #[serde(rename = "K", default)]
    pub(crate) k_s: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) sigma: Option<f64>,
    #[serde(default)]
    pub(crate) ndo_scheme: SchemeName,
}

/// `[execution]` as written: a plain table, so that a wrong value is reported with its field's
/// path (an internally tagged enum would report only `execution`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExecutionSpec {
    pub(crate) mode: ModeName,
    #[serde(default)]
    pub(crate) step: Option<f64>,
    #[serde(default)]
    pub(crate) output_every: Option<f64>,
    #[serde(default)]
    pub(crate) period: Option<f64>,
    #[serde(default)]
    pub(crate) substeps: Option<usize>,
    #[serde(default)]
    pub(crate) scalar: ScalarName,
    #[serde(default)]
    pub(crate) torque_limits: Option<LimitsSpec>,
    #[serde(default)]
    pub(crate) torque_feedback: Option<FeedbackName>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum ModeName {
    Continuous,
    Sampled,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(try_from = "ExecutionSpec")]
pub(crate) enum Execution {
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
pub(crate) type LimitsSpec = NameOr<Vec<f64>>;

/// What the estimator is fed when the drive saturates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum FeedbackName {
    /// The loop knows the limits, clamps its command and gets the drive's report.
    #[default]
    Applied,
    /// The naive loop: it knows no limits and feeds its unclamped command (winds up).
    Commanded,
}

/// The scalar the controllers compute in (the plant is always `f64`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum ScalarName {
    #[default]
    F64,
    F32,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum VelocityName {
    #[default]
    Exact,
    BackwardDifference,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SensorSpec {
    #[serde(default)]
    pub(crate) quantization: Option<f64>,
    #[serde(default)]
    pub(crate) noise_std: f64,
    #[serde(default)]
    pub(crate) velocity: VelocityName,
    #[serde(default)]
    pub(crate) velocity_filter: Option<f64>,
    #[serde(default)]
    pub(crate) seed: u64,
}
