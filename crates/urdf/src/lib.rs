//! # usde-urdf
//!
//! Loads a robot arm from a URDF file (parsed by `urdf-rs`) into the [`Chain`] of `usde-core`.
//!
//! * **The arm is a path in the tree** ([`Selection`]), in the manner of KDL's `getChain` but
//!   physically complete: the moving joints on the path from the root link to the tip link are the
//!   arm's joints. Every other joint (fingers, a second arm, a head, wheels, whatever hangs beyond
//!   the tip) is *held*: at 0, or at the value the selection locks it at, and its links stay on
//!   the robot as rigid bodies merged into their parents, as Pinocchio's `buildReducedModel`
//!   does. A mimic joint that is held follows its master (`q = multiplier q_master + offset`); one
//!   whose master is an arm joint (a coupled joint) is refused. Without a tip, the tree must have
//!   one end of moving joints (a serial arm, possibly on a fixed tree); several are an error that
//!   lists them.
//! * `revolute` and `continuous` joints become revolute joints (a continuous joint's coordinate
//!   is its angle), `prismatic` joints prismatic; joint origins and axes exactly as URDF defines
//!   them (`rpy` is roll about x, then pitch about y, then yaw about z, in fixed axes).
//!   `floating`, `planar` and `spherical` joints can only be held (at their zero pose).
//! * Link inertials are moved from their own `origin` (position and rotation) into the body
//!   frame and summed with the parallel-axis theorem. The rules are those of the mature
//!   libraries: masses must not be negative; the *merged* bodies must have positive
//!   semidefinite inertias (a zero-inertia dummy frame is fine) and the mass matrix must stay
//!   positive definite (a massless link is fine if its joint still moves something); an inertia
//!   that no mass distribution has (the triangle inequality) is a warning
//!   ([`UrdfArm::warnings`]), an error with [`UrdfArm::strict`].
//! * The file's root link is the fixed base: its inertial, and those of everything held to it,
//!   do not move and are ignored. Gravity and joint poses are in the frame of that link.
//!
//! Errors name the file and the link or joint: a negative mass, a singular mass matrix, a
//! coupled mimic joint, a tree with several ends and no tip, a tip that is not below the root, an
//! unknown joint type, a dangling parent or child, a cycle, no moving joint at all.

mod elements;
mod frame;
mod inertia;
pub mod named;
mod tree;
pub mod view;
pub mod words;
pub mod write;
mod xml;

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use usde_core::model::{Chain, ChainError, JointKind, Link};

use inertia::MassProps;
pub use named::{NamedArm, UrdfSource};
use tree::{quoted, Tree};
pub use xml::MAX_XML_DEPTH;

/// The most moving joints an arm may have here (the simulator and CLI are instantiated for
/// 1 to `MAX_DOF` joints): a 7-joint arm on a lift and a two-joint torso. Longer chains can
/// hold joints they do not need ([`Selection::lock`]).
pub use usde_core::dof::MAX_DOF;

/// A URDF that could not be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UrdfError {
    /// The file (or source name).
    pub file: String,
    /// What is wrong, naming the link or joint.
    pub message: String,
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.message)
    }
}

impl std::error::Error for UrdfError {}

/// The README's Rust quick start, compiled as a doc test (it names files from the repository
/// root, so `.ci/run` runs it there as `examples/quick_start.rs`, which `tests/readme.rs` checks
/// is the same code).
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

/// Which path of a URDF tree is the arm, and where the other joints are held.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// The link the arm starts from (its base); the file's root link if `None`.
    pub root: Option<String>,
    /// The link the arm ends at; if `None`, the one end of the moving joints below the root.
    pub tip: Option<String>,
    /// Joints held at a value [rad or m] instead of 0. A joint named here that lies on the
    /// root-to-tip path is held too (it is not an arm joint).
    pub lock: Vec<(String, f64)>,
}

impl Selection {
    /// A selection by tip alone.
    pub fn tip(tip: impl Into<String>) -> Self {
        Self {
            tip: Some(tip.into()),
            ..Self::default()
        }
    }

    /// Parses `JOINT=VALUE` (as `--lock` takes it).
    pub fn parse_lock(text: &str) -> Result<(String, f64), String> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}`: expected JOINT=VALUE"))?;
        let name = name.trim();
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("`{text}`: `{}` is not a number", value.trim()))?;
        if name.is_empty() {
            return Err(format!("`{text}`: the joint name is empty"));
        }
        if !value.is_finite() {
            return Err(format!("`{text}`: the value must be finite"));
        }
        Ok((name.to_string(), value))
    }
}

/// The comment `usde identify` writes into the URDF it identified (just inside `<robot>`): a file
/// with it has measured friction, which [`UrdfFriction::Auto`] uses.
pub const IDENTIFIED_MARK: &str =
    "<!-- usde identify: inertials, <dynamics> friction and rotor inertia identified from logs -->";

/// Whether the controllers' model takes the file's `<dynamics damping friction>` as known friction
/// (which the MUDE, GMO, NDO and PD compensate; the USDE never does).
///
/// A published URDF's `<dynamics>` is a simulator hint (a damping of 0.5 on every joint of
/// iiwa_stack's file, 1.0 everywhere in others), not a measurement: compensated on an arm that
/// has less, it is negative damping, and on a light wrist it runs the loop away. So by default
/// (`Auto`) only a file `usde identify` wrote ([`IDENTIFIED_MARK`]) gives its friction; any other
/// file's is left out, and said so ([`UrdfArm::with_friction_source`]). Whatever is used is then
/// checked against the loop when a controller is built
/// ([`usde_core::dynamic::FrictionCheck`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UrdfFriction {
    /// The file's friction if `usde identify` wrote it, else none. The default.
    #[default]
    Auto,
    /// The file's friction, whoever wrote it.
    Use,
    /// No friction in the model.
    Ignore,
}

impl UrdfFriction {
    /// Its name in flags, files, Python and C: `auto`, `use` or `ignore`.
    pub const fn name(self) -> &'static str {
        match self {
            UrdfFriction::Auto => "auto",
            UrdfFriction::Use => "use",
            UrdfFriction::Ignore => "ignore",
        }
    }

    /// Every choice, as [`UrdfFriction::name`] spells them.
    pub const NAMES: [&'static str; 3] = ["auto", "use", "ignore"];
}

impl std::str::FromStr for UrdfFriction {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(UrdfFriction::Auto),
            "use" => Ok(UrdfFriction::Use),
            "ignore" => Ok(UrdfFriction::Ignore),
            other => Err(format!(
                "urdf friction `{other}`: expected \"auto\", \"use\" or \"ignore\""
            )),
        }
    }
}

/// An arm read from URDF, with runtime size; turn it into a [`Chain`] with [`UrdfArm::chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    /// The robot's name.
    pub name: String,
    /// The arm's joints' names, root to tip.
    pub joint_names: Vec<String>,
    /// The moving bodies, root to tip (each with everything held to it merged in).
    pub links: Vec<Link>,
    /// Each arm joint's `<limit effort>` [N m or N], if the file gives a positive one.
    pub effort_limits: Vec<Option<f64>>,
    /// Each arm joint's `<limit velocity>` [rad/s or m/s], if the file gives a positive one.
    pub velocity_limits: Vec<Option<f64>>,
    /// Each arm joint's `<dynamics damping>` [N m s/rad or N s/m], 0 where the file gives none.
    pub damping: Vec<f64>,
    /// Each arm joint's `<dynamics friction>` (Coulomb) [N m or N], 0 where the file gives none.
    pub friction: Vec<f64>,
    /// Each arm joint's rotor inertia reflected to the joint [kg m^2 or kg], from a Drake-style
    /// `<transmission>` (`<drake:rotor_inertia>` times `<drake:gear_ratio>` squared); 0 where
    /// the file gives none.
    pub rotor_inertia: Vec<f64>,
    /// The links whose inertials make each moving body, root to tip: the joint's child link
    /// first, then every link held to it.
    pub body_links: Vec<Vec<String>>,
    /// The link the arm starts from.
    pub root: String,
    /// The link the last arm joint carries (the chain's tip).
    pub tip: String,
    /// Every other revolute, continuous or prismatic joint, held at its value, in file order.
    pub held: Vec<(String, f64)>,
    /// What is implausible but loadable (an inertia that breaks the triangle inequality, a lock
    /// outside the joint's limits), one line each, naming the link or joint.
    pub warnings: Vec<String>,
    /// Whether the file was written by `usde identify` ([`IDENTIFIED_MARK`]): its friction and
    /// rotor inertia were measured on the arm.
    pub identified: bool,
    /// Whether the controllers' model ([`UrdfArm::dyn_arm`], [`UrdfArm::model`]) takes the
    /// file's friction ([`UrdfArm::with_friction_source`]; [`UrdfFriction::Auto`] when read).
    pub friction_source: UrdfFriction,
    /// The whole robot for a 3-D view: every link's visual geometry and every joint, the arm's
    /// with their index in `q`, the others where they are held.
    pub scene: view::Scene,
}

/// The largest input file usde reads (a URDF, a scenario) [bytes]: 16 MiB.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The text of the file at `path`, refused (without reading on) beyond [`MAX_FILE_BYTES`], so
/// that `/dev/zero` or a runaway file is an error, not gigabytes of memory.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB", MAX_FILE_BYTES >> 20),
        ));
    }
    Ok(text)
}

impl UrdfArm {
    /// Reads and converts the URDF file at `path`, the whole tree as the arm.
    pub fn from_file(path: &Path) -> Result<Self, UrdfError> {
        Self::from_file_with(path, &Selection::default())
    }

    /// Reads the URDF file at `path` and converts the arm `sel` chooses.
    pub fn from_file_with(path: &Path, sel: &Selection) -> Result<Self, UrdfError> {
        let text = read_text(path).map_err(|e| UrdfError {
            file: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        Self::load(&path.display().to_string(), &text, sel)
    }

    /// The one way an arm is opened from a file for use (the CLI, Python, C): the arm `sel`
    /// chooses, refused if `strict` and anything is implausible ([`UrdfArm::strict`]);
    /// otherwise its [`UrdfArm::warnings`] are the caller's to show.
    pub fn open(path: &Path, sel: &Selection, strict: bool) -> Result<Self, UrdfError> {
        let text = read_text(path).map_err(|e| UrdfError {
            file: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        Self::open_text(&path.display().to_string(), &text, sel, strict)
    }

    /// As [`UrdfArm::open`], on URDF text; `file` names it in errors.
    pub fn open_text(
        file: &str,
        text: &str,
        sel: &Selection,
        strict: bool,
    ) -> Result<Self, UrdfError> {
        let arm = Self::load(file, text, sel)?;
        if strict {
            arm.strict()
        } else {
            Ok(arm)
        }
    }

    /// Converts URDF text, the whole tree as the arm; `file` names it in errors.
    pub fn from_urdf(file: &str, text: &str) -> Result<Self, UrdfError> {
        Self::load(file, text, &Selection::default())
    }

    /// Converts the arm `sel` chooses from URDF text; `file` names it in errors.
    pub fn load(file: &str, text: &str, sel: &Selection) -> Result<Self, UrdfError> {
        let fail = |message: String| UrdfError {
            file: file.to_string(),
            message,
        };
        if let Some(line) = xml::too_deep(text, MAX_XML_DEPTH) {
            return Err(fail(format!(
                "line {line}: elements nested deeper than {MAX_XML_DEPTH} (a URDF needs 5)"
            )));
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| {
            fail(xml::bad_number(text).unwrap_or_else(|| {
                format!("not a valid URDF: {}", e.to_string().replace('\n', " "))
            }))
        })?;
        let tree = Tree::new(file, &robot)?;
        let chosen = tree.choose(sel)?;
        if chosen.arm.len() > MAX_DOF {
            return Err(fail(format!(
                "{} moving joints between root link `{}` and tip link `{}` ({}); at most {MAX_DOF} are supported: lock some (--lock JOINT=VALUE) or choose a shorter chain",
                chosen.arm.len(),
                chosen.root,
                chosen.tip,
                quoted(chosen.arm.iter().map(|j| j.name.as_str()))
            )));
        }
        let mut arm = UrdfArm {
            name: robot.name.clone(),
            joint_names: Vec::new(),
            links: Vec::new(),
            effort_limits: Vec::new(),
            velocity_limits: Vec::new(),
            damping: Vec::new(),
            friction: Vec::new(),
            rotor_inertia: Vec::new(),
            body_links: Vec::new(),
            root: chosen.root.to_string(),
            tip: chosen.tip.to_string(),
            held: robot
                .joints
                .iter()
                .filter_map(|j| {
                    chosen
                        .held
                        .get(j.name.as_str())
                        .map(|v| (j.name.clone(), *v))
                })
                .collect(),
            warnings: chosen.warnings.clone(),
            identified: xml::identified(text),
            friction_source: UrdfFriction::Auto,
            scene: view::Scene::default(),
        };
        for (name, value) in &sel.lock {
            let j = tree.joints[name.as_str()];
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            if j.joint_type != urdf_rs::JointType::Continuous
                && lo < hi
                && !(lo..=hi).contains(value)
            {
                arm.warnings.push(format!(
                    "joint `{name}`: locked at {value}, outside its limits [{lo}, {hi}]"
                ));
            }
        }
        // The bodies, from the file's root: the base (held to the world, ignored), then one per
        // arm joint.
        let mut start = tree.root;
        let mut incoming: Option<(&urdf_rs::Joint, Isometry3<f64>)> = None;
        let mut members_of = Vec::new();
        loop {
            let mut props = MassProps::ZERO;
            let mut members = Vec::new();
            let mut moving = Vec::new();
            tree.body(
                &chosen,
                start,
                incoming.is_none(),
                &mut props,
                &mut members,
                &mut moving,
            )?;
            if let Some((j, origin)) = incoming {
                for &l in &members {
                    let link = tree.links[l];
                    let t = &link.inertial.inertia;
                    let tensor = Matrix3::new(
                        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
                    );
                    if let Some(why) = inertia::implausible(&tensor) {
                        arm.warnings.push(format!("link `{l}`: {why}"));
                    }
                }
                if !inertia::semidefinite(&props.inertia) {
                    return Err(fail(format!(
                        "the body moved by joint `{}` (links {}): its inertia is not positive semidefinite",
                        j.name,
                        quoted(members.iter().copied())
                    )));
                }
                let dynamics = j.dynamics.clone().unwrap_or_default();
                for (what, x) in [
                    ("damping", dynamics.damping),
                    ("friction", dynamics.friction),
                ] {
                    if !(x.is_finite() && x >= 0.0) {
                        return Err(fail(format!(
                            "joint `{}`: <dynamics {what}> must be a non-negative number, got {x}",
                            j.name
                        )));
                    }
                }
                let effort = j.limit.effort;
                arm.joint_names.push(j.name.clone());
                arm.effort_limits
                    .push((effort.is_finite() && effort > 0.0).then_some(effort));
                let velocity = j.limit.velocity;
                arm.velocity_limits
                    .push((velocity.is_finite() && velocity > 0.0).then_some(velocity));
                arm.damping.push(dynamics.damping);
                arm.friction.push(dynamics.friction);
                arm.body_links
                    .push(members.iter().map(|l| l.to_string()).collect());
                arm.links.push(Link {
                    kind: match j.joint_type {
                        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                        _ => JointKind::Revolute,
                    },
                    origin,
                    axis: tree.axis(j)?,
                    mass: props.mass,
                    com: props.com,
                    inertia: props.inertia,
                });
                members_of.push(members);
            }
            match moving.as_slice() {
                [] => break,
                [(j, origin)] => {
                    incoming = Some((j, *origin));
                    start = &j.child.link;
                }
                // The arm joints are one path, so a body has at most one.
                _ => unreachable!("arm joints leave one body"),
            }
        }
        arm.scene = view::Scene::new(&robot, tree.root, &arm.joint_names, &arm.held);
        let rotors = xml::rotor_inertias(text).map_err(|e| fail(format!("<transmission>: {e}")))?;
        arm.rotor_inertia = arm
            .joint_names
            .iter()
            .map(|j| rotors.iter().find(|r| r.0 == *j).map_or(0.0, |r| r.1))
            .collect();
        // The mass matrix must stay positive definite: every joint must move something.
        let checked = with_dof!(arm.dof(), N => {
            match <[Link; N]>::try_from(arm.links.clone()) {
                Ok(links) => Chain::new(links, Vector3::zeros()).err(),
                Err(_) => None,
            }
        }, None);
        if let Some(e) = checked {
            let mut message = arm.chain_message(&e);
            if let ChainError::Singular { index } = e {
                let all = elements::elements(text).unwrap_or_default();
                let bare: Vec<&str> = members_of[index]
                    .iter()
                    .copied()
                    .filter(|l| !xml::has_inertial(&all, l))
                    .collect();
                if arm.links[index].mass == 0.0 && !bare.is_empty() {
                    message += &format!(" (links {} have no <inertial>)", quoted(bare));
                }
            }
            return Err(fail(message));
        }
        Ok(arm)
    }

    /// The same arm, or an error if anything was implausible (`--strict`).
    pub fn strict(self) -> Result<Self, UrdfError> {
        match self.warnings.as_slice() {
            [] => Ok(self),
            w => Err(UrdfError {
                file: self.name.clone(),
                message: format!("{} (refused as strict)", w.join("; ")),
            }),
        }
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// The controllers' model of the arm as a [`usde_core::dynamic::DynArm`] (sized at run
    /// time, for bindings), with gravity `gravity` in the root frame [m/s^2]: the file's
    /// rotor inertia and (where [`UrdfArm::uses_friction`]) friction included, as in
    /// [`UrdfArm::model`].
    pub fn dyn_arm(&self, gravity: Vector3<f64>) -> Result<usde_core::dynamic::DynArm, UrdfError> {
        use usde_core::dynamic::{ArmError, DynArm, JointTerms};
        let (viscous, coulomb) = self.model_friction();
        let terms = JointTerms {
            armature: &self.rotor_inertia,
            viscous: &viscous,
            coulomb: &coulomb,
        };
        DynArm::chain_with(&self.links, terms, gravity.into()).map_err(|e| UrdfError {
            file: self.name.clone(),
            message: match e {
                ArmError::Chain(c) => self.chain_message(&c),
                other => other.to_string(),
            },
        })
    }

    /// The arm with its model's friction as `source` says ([`UrdfFriction`]), and
    /// [`UrdfArm::friction_note`] for the front end to print.
    pub fn with_friction_source(self, source: UrdfFriction) -> (Self, Option<String>) {
        let arm = Self {
            friction_source: source,
            ..self
        };
        let note = arm.friction_note();
        (arm, note)
    }

    /// Whether the controllers' model takes the file's `<dynamics damping friction>`.
    pub fn uses_friction(&self) -> bool {
        match self.friction_source {
            UrdfFriction::Use => true,
            UrdfFriction::Ignore => false,
            UrdfFriction::Auto => self.identified,
        }
    }

    /// What [`UrdfFriction::Auto`] left out of the model, if it left anything out: a note for
    /// the front end to print (not a warning: `--strict` does not refuse it).
    pub fn friction_note(&self) -> Option<String> {
        if self.uses_friction()
            || self.friction_source != UrdfFriction::Auto
            || !self.has_friction()
        {
            return None;
        }
        let joints = self
            .joint_names
            .iter()
            .zip(self.damping.iter().zip(&self.friction))
            .filter(|(_, (d, f))| **d != 0.0 || **f != 0.0)
            .map(|(n, _)| n.as_str());
        Some(format!(
            "the <dynamics damping friction> of {} is left out of the controllers' model: the \
             file was not written by `usde identify`, so it is taken as a simulator hint, not a \
             measurement (identify the arm, or take it anyway with urdf friction `use`)",
            quoted(joints)
        ))
    }

    /// The model's friction per joint, `(viscous, coulomb)`: the file's, or zeros where the
    /// friction source leaves it out.
    pub fn model_friction(&self) -> (Vec<f64>, Vec<f64>) {
        if self.uses_friction() {
            (self.damping.clone(), self.friction.clone())
        } else {
            (vec![0.0; self.dof()], vec![0.0; self.dof()])
        }
    }

    /// Whether the file gives any joint a `<dynamics damping friction>`.
    pub fn has_friction(&self) -> bool {
        self.damping.iter().chain(&self.friction).any(|&x| x != 0.0)
    }

    /// The torque limits for a loop ([`usde_core::control_loop::SampledLoop::with_torque_limits`]):
    /// each joint's `effort`, infinity where the file gives none. `None` if `N` is not
    /// [`UrdfArm::dof`].
    pub fn torque_limits<const N: usize>(&self) -> Option<usde_core::Vector<N>> {
        (self.effort_limits.len() == N).then(|| {
            usde_core::Vector::<N>::from_fn(|i, _| self.effort_limits[i].unwrap_or(f64::INFINITY))
        })
    }

    /// The runaway limits on each joint's velocity for a controller of this arm:
    /// [`usde_core::compose::defaults::RUNAWAY_VELOCITY_FACTOR`] times its `<limit velocity>`,
    /// or the default for its kind where the file gives none.
    pub fn runaway_velocity_limits(&self) -> Vec<f64> {
        use usde_core::compose::defaults;
        self.links
            .iter()
            .zip(&self.velocity_limits)
            .map(|(l, v)| match (v, l.kind) {
                (Some(v), _) => defaults::RUNAWAY_VELOCITY_FACTOR * v,
                (None, JointKind::Prismatic) => defaults::RUNAWAY_VELOCITY_M_S,
                (None, JointKind::Revolute) => defaults::RUNAWAY_VELOCITY_RAD_S,
            })
            .collect()
    }

    /// Whether each moving joint is prismatic.
    pub fn prismatic(&self) -> Vec<bool> {
        self.links
            .iter()
            .map(|l| l.kind == JointKind::Prismatic)
            .collect()
    }

    /// The chain with `N` joints and gravity `gravity` in the root frame [m/s^2], each joint's
    /// [`UrdfArm::rotor_inertia`] added to `M` ([`Chain::with_armature`]).
    pub fn chain<const N: usize>(&self, gravity: Vector3<f64>) -> Result<Chain<N>, UrdfError> {
        let fail = |message: String| UrdfError {
            file: self.name.clone(),
            message,
        };
        let links: [Link; N] = self
            .links
            .clone()
            .try_into()
            .map_err(|_| fail(format!("has {} moving joints, not {N}", self.links.len())))?;
        let armature: [f64; N] =
            core::array::from_fn(|i| self.rotor_inertia.get(i).copied().unwrap_or(0.0));
        Chain::new(links, gravity)
            .and_then(|c| c.with_armature(armature))
            .map_err(|e| fail(self.chain_message(&e)))
    }

    /// The controllers' model: [`UrdfArm::chain`] with each joint's `<dynamics damping friction>`
    /// (where [`UrdfArm::uses_friction`]) as a known friction `f(q') = damping q' + friction
    /// tanh(q' / v_c)` ([`Chain::with_friction`], `v_c` = [`usde_core::model::COULOMB_VELOCITY`]),
    /// so that the MUDE, GMO, NDO and controller (23) subtract it. (A simulated plant takes [`UrdfArm::chain`]
    /// and its friction from the scenario's `plant.friction`.)
    pub fn model<const N: usize>(&self, gravity: Vector3<f64>) -> Result<Chain<N>, UrdfError> {
        let each =
            |v: &[f64]| -> [f64; N] { core::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0)) };
        let (viscous, coulomb) = self.model_friction();
        self.chain::<N>(gravity)?
            .with_friction(usde_core::model::JointFriction {
                viscous: each(&viscous),
                coulomb: each(&coulomb),
                coulomb_velocity: usde_core::model::COULOMB_VELOCITY,
            })
            .map_err(|e| UrdfError {
                file: self.name.clone(),
                message: self.chain_message(&e),
            })
    }

    /// A chain error, with the joint named.
    fn chain_message(&self, e: &ChainError) -> String {
        match e.index() {
            Some(i) => format!("joint `{}`: {}", self.joint_names[i], e.reason()),
            None => e.reason().to_string(),
        }
    }
}
pub use usde_core::with_dof;
