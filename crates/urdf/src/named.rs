//! [`NamedArm`]: an arm as every front end opens it (the CLI's commands and `rt-bench`, C and
//! Python): its dynamics, its joints' names, the runaway limits its file gives, what was said
//! on reading it, and the URDF itself (the geometry the pages draw). Gravity is checked in one
//! place ([`gravity`]).

use std::path::Path;

use nalgebra::Vector3;
use usde_core::compose::Kind;
use usde_core::dynamic::{Config, DynArm};

use crate::{Selection, UrdfArm, UrdfError, UrdfFriction};

/// Gravity in the root frame from three values \[m/s^2\]: the one check, whose words every
/// front end uses (each under its own error type, after the name it gives gravity: `--gravity:`,
/// `` `plant.gravity`: ``, `` `gravity` ``).
pub fn gravity(g: &[f64]) -> Result<Vector3<f64>, String> {
    match g {
        [x, y, z] if g.iter().all(|v| v.is_finite()) => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(format!("must be 3 finite numbers [m/s^2], got {g:?}")),
    }
}

/// The URDF file an arm was read from, as its front end named it, and its text (what
/// `identify` writes its model into).
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfSource {
    /// The file as named (in messages and reports).
    pub file: String,
    /// Its text.
    pub text: String,
}

/// An arm, opened once for every front end.
#[derive(Debug, Clone)]
pub struct NamedArm {
    /// The dynamics, for a loop.
    pub arm: DynArm,
    /// The joints' names, root to tip.
    pub names: Vec<String>,
    /// The runaway limits on each joint's velocity (a URDF's
    /// [`UrdfArm::runaway_velocity_limits`]); `None`: the defaults by the joint's kind.
    pub velocity_limits: Option<Vec<f64>>,
    /// What reading the file warned about.
    pub warnings: Vec<String>,
    /// How the file's friction was taken, if it says something ([`UrdfArm::with_friction_source`]).
    pub note: Option<String>,
    /// The URDF arm (its scene: the geometry pages draw), if it came from one.
    pub urdf: Option<UrdfArm>,
    /// The file it came from, if it came from one.
    pub source: Option<UrdfSource>,
    /// Gravity in the root frame \[m/s^2\] (the dynamics' own).
    pub gravity: Vector3<f64>,
}

impl NamedArm {
    /// The paper's SCARA.
    pub fn scara() -> Self {
        Self {
            arm: DynArm::scara(),
            names: usde_core::model::Scara::<f64>::JOINT_NAMES
                .map(String::from)
                .to_vec(),
            velocity_limits: None,
            warnings: Vec::new(),
            note: None,
            urdf: None,
            source: None,
            gravity: Vector3::new(0.0, 0.0, -9.81),
        }
    }

    /// The arm of the URDF at `path` (the chain `selection` picks; `strict` refuses implausible
    /// inertias), its friction taken as `friction` says, under `gravity`.
    pub fn open(
        path: &Path,
        selection: &Selection,
        strict: bool,
        friction: UrdfFriction,
        gravity: Vector3<f64>,
    ) -> Result<Self, UrdfError> {
        let file = path.display().to_string();
        let text = crate::read_text(path).map_err(|e| UrdfError {
            file: file.clone(),
            message: format!("cannot read: {e}"),
        })?;
        Self::open_text(&file, text, selection, strict, friction, gravity)
    }

    /// As [`NamedArm::open`], on the URDF text of `file` (`file` names it in messages).
    pub fn open_text(
        file: &str,
        text: String,
        selection: &Selection,
        strict: bool,
        friction: UrdfFriction,
        gravity: Vector3<f64>,
    ) -> Result<Self, UrdfError> {
        let urdf = UrdfArm::open_text(file, &text, selection, strict)?;
        let (urdf, note) = urdf.with_friction_source(friction);
        Ok(Self {
            arm: urdf.dyn_arm(gravity)?,
            names: urdf.joint_names.clone(),
            velocity_limits: Some(urdf.runaway_velocity_limits()),
            warnings: urdf.warnings.clone(),
            note,
            urdf: Some(urdf),
            source: Some(UrdfSource {
                file: file.to_string(),
                text,
            }),
            gravity,
        })
    }

    /// The default loop of `kind` on this arm at `period` (`Config::new`), with the runaway
    /// limits the file gives: what C, Python, `usde run`'s bindings and `usde rt-bench` start
    /// from alike.
    pub fn config(&self, kind: Kind, period: f64) -> Config {
        Config {
            velocity_limits: self.velocity_limits.clone(),
            ..Config::new(kind, self.arm.dof(), period)
        }
    }
}
