//! A scenario's arm: the plant's model and the controllers' model (the SCARA, or a URDF with
//! its selection, gravity and mass scales).

use nalgebra::Vector3;
use usde_core::model::{RobotModel, Scara};
use usde_urdf::UrdfArm;

/// The friction steepness used with `plant.friction = "urdf"` [rad/s] (the paper's).
pub(super) const URDF_FRICTION_ELL: f64 = 0.1;

/// `path` with every `${NAME}` replaced by that environment variable (so that a scenario can
/// name a file where the user keeps it, such as a package's robot descriptions).
pub(super) fn expand_env(path: &str) -> Result<String, String> {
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

/// The arm of a scenario: the plant's model and the controllers' model.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per scenario
pub(crate) enum Arm {
    Scara {
        plant: Scara,
        controller: Scara,
    },
    Urdf {
        plant: UrdfArm,
        /// The plant's file as the scenario names it (environment variables expanded).
        plant_path: String,
        /// The controllers' arm: the plant's, or read again with `controller_model`'s file or
        /// selection (the same joints).
        controller: UrdfArm,
        gravity: Vector3<f64>,
        /// Last-link mass scale of the plant and of the controllers' model.
        plant_scale: f64,
        controller_scale: f64,
    },
}

impl Arm {
    /// Each joint's `M_ii` at the zero pose of the controllers' model (the default `K` scales
    /// with it).
    pub(crate) fn controller_inertia(&self) -> Result<Vec<f64>, String> {
        match self {
            Arm::Scara { controller, .. } => {
                let m = controller.mass_matrix(&usde_core::Vector::<2>::zeros());
                Ok(vec![m[(0, 0)], m[(1, 1)]])
            }
            Arm::Urdf {
                controller,
                gravity,
                controller_scale,
                ..
            } => with_scaled_inertia(controller, *gravity, *controller_scale),
        }
    }
}

/// `M_ii(0)` of `arm`'s chain with its last mass scaled by `scale`.
fn with_scaled_inertia(
    arm: &UrdfArm,
    gravity: Vector3<f64>,
    scale: f64,
) -> Result<Vec<f64>, String> {
    usde_urdf::with_dof!(arm.dof(), N => {
        let chain = arm.chain::<N>(gravity).map_err(|e| e.to_string())?.with_last_mass_scaled(scale);
        let m = chain.mass_matrix(&usde_core::Vector::<N>::zeros());
        Ok((0..N).map(|i| m[(i, i)]).collect())
    }, Err(format!("{} moving joints", arm.dof())))
}

impl Arm {
    /// Number of joints.
    pub(crate) fn dof(&self) -> usize {
        match self {
            Arm::Scara { .. } => 2,
            Arm::Urdf { plant, .. } => plant.dof(),
        }
    }
}
