//! # usde-urdf
//!
//! Loads a serial arm from a URDF file (parsed by `urdf-rs`) into the [`Chain`] of `usde-core`.
//!
//! * `revolute` and `continuous` joints become revolute joints (a continuous joint's coordinate
//!   is its angle), `prismatic` joints prismatic; joint origins and axes exactly as URDF defines
//!   them (`rpy` is roll about x, then pitch about y, then yaw about z, in fixed axes).
//! * `fixed` joints are merged: the child link's inertial joins its parent body, and whatever
//!   hangs on the child is re-attached to the parent with the composed transform.
//! * Link inertials are moved from their own `origin` (position and rotation) into the body
//!   frame and summed with the parallel-axis theorem.
//! * The root link (the one that is no joint's child) is the fixed base; its inertial, and those
//!   of links fixed to it, do not move and are ignored.
//!
//! Errors name the file and the link or joint: a missing inertial, zero or negative mass, an
//! inertia that is not positive definite, a branching tree (two moving joints after one body),
//! an unknown or unsupported joint type, a dangling parent or child, no moving joint at all.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use usde_core::model::{Chain, JointKind, Link};

/// The most moving joints a chain may have here (the simulator and CLI are instantiated for
/// 1 to `MAX_DOF` joints).
pub const MAX_DOF: usize = 8;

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

/// A serial arm read from URDF, with runtime size; turn it into a [`Chain`] with
/// [`UrdfArm::chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    /// The robot's name.
    pub name: String,
    /// The moving joints' names, root to tip.
    pub joint_names: Vec<String>,
    /// The moving links, root to tip.
    pub links: Vec<Link>,
    /// Each moving joint's `<limit effort>` [N m or N], if the file gives a positive one.
    pub effort_limits: Vec<Option<f64>>,
    /// The link the last moving joint carries (the chain's tip; links fixed to it are merged).
    pub tip: String,
}

/// Mass, centre of mass and rotational inertia about the centre of mass, in one frame.
#[derive(Debug, Clone, Copy)]
struct MassProps {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl MassProps {
    const ZERO: MassProps = MassProps {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The union of two bodies (parallel-axis theorem).
    fn add(&self, o: &MassProps) -> MassProps {
        let mass = self.mass + o.mass;
        if mass == 0.0 {
            return MassProps {
                inertia: self.inertia + o.inertia,
                ..MassProps::ZERO
            };
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let shift = |p: &MassProps| {
            let d = p.com - com;
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
        };
        MassProps {
            mass,
            com,
            inertia: shift(self) + shift(o),
        }
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

struct Loader<'a> {
    file: &'a str,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Loader<'a> {
    fn fail(&self, message: impl Into<String>) -> UrdfError {
        UrdfError {
            file: self.file.to_string(),
            message: message.into(),
        }
    }

    /// The inertial of `link` in the body frame, where the link frame sits at `at`.
    fn inertial(&self, link: &urdf_rs::Link, at: &Isometry3<f64>) -> Result<MassProps, UrdfError> {
        let i = &link.inertial;
        let m = i.mass.value;
        let t = &i.inertia;
        let tensor = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        let name = &link.name;
        if !m.is_finite() || m < 0.0 {
            return Err(self.fail(format!(
                "link `{name}`: mass must be a non-negative number, got {m}"
            )));
        }
        if !tensor.iter().all(|x| x.is_finite()) {
            return Err(self.fail(format!("link `{name}`: inertia must be finite")));
        }
        if m == 0.0 {
            if tensor.amax() > 0.0 {
                return Err(self.fail(format!("link `{name}`: zero mass with a non-zero inertia")));
            }
            return Ok(MassProps::ZERO);
        }
        if tensor.cholesky().is_none() {
            return Err(self.fail(format!(
                "link `{name}`: inertia (ixx {}, iyy {}, izz {}, ixy {}, ixz {}, iyz {}) is not positive definite",
                t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz
            )));
        }
        let frame = at * pose(&i.origin);
        let r = frame.rotation.to_rotation_matrix();
        Ok(MassProps {
            mass: m,
            com: frame.translation.vector,
            inertia: r * tensor * r.transpose(),
        })
    }

    /// Collects the body that starts at `link` (frame `at` in the body frame): its own inertial,
    /// those of links fixed to it, and the moving joints that leave it, with their origins in the
    /// body frame.
    /// The rigid body made of `link` and everything fixed to it (iteratively: a file's depth
    /// cannot reach the stack), its moving child joints into `moving`.
    fn body(
        &self,
        link: &'a str,
        at: Isometry3<f64>,
        props: &mut MassProps,
        moving: &mut Vec<(&'a urdf_rs::Joint, Isometry3<f64>)>,
    ) -> Result<(), UrdfError> {
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![(link, at)];
        while let Some((link, at)) = stack.pop() {
            if !seen.insert(link) {
                return Err(self.fail(format!(
                    "link `{link}`: reached twice through fixed joints (a link has one parent)"
                )));
            }
            let l = self.links[link];
            *props = props.add(&self.inertial(l, &at)?);
            // Fixed children are pushed in reverse, so that bodies merge in the file's order
            // (depth first), as a recursion would.
            let fixed_from = stack.len();
            for j in self.children.get(link).into_iter().flatten() {
                let origin = at * pose(&j.origin);
                match j.joint_type {
                    urdf_rs::JointType::Fixed => stack.push((&j.child.link, origin)),
                    urdf_rs::JointType::Revolute
                    | urdf_rs::JointType::Continuous
                    | urdf_rs::JointType::Prismatic => moving.push((j, origin)),
                    ref other => {
                        return Err(self.fail(format!(
                            "joint `{}`: type `{}` is not supported (revolute, continuous, prismatic, fixed)",
                            j.name,
                            format!("{other:?}").to_lowercase()
                        )))
                    }
                }
            }
            stack[fixed_from..].reverse();
        }
        Ok(())
    }
}

/// The deepest element nesting a URDF may have (the XML parser recurses per level).
pub const MAX_XML_DEPTH: usize = 64;

/// The line where the element nesting of `xml` first exceeds `limit`, if it does. A scan of the
/// tags only (comments, CDATA, declarations and processing instructions skipped), so that the
/// parser is never handed a file that would exhaust its stack.
fn too_deep(xml: &str, limit: usize) -> Option<usize> {
    let b = xml.as_bytes();
    let (mut i, mut depth, mut line) = (0, 0usize, 1);
    let skip_to = |from: usize, end: &str| {
        xml[from..]
            .find(end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' if xml[i..].starts_with("<!--") => i = skip_to(i, "-->"),
            b'<' if xml[i..].starts_with("<![CDATA[") => i = skip_to(i, "]]>"),
            b'<' if b.get(i + 1).is_some_and(|c| *c == b'?' || *c == b'!') => i = skip_to(i, ">"),
            b'<' if b.get(i + 1) == Some(&b'/') => {
                depth = depth.saturating_sub(1);
                i = skip_to(i, ">");
            }
            b'<' => {
                let end = skip_to(i, ">");
                if !xml[i..end].ends_with("/>") {
                    depth += 1;
                    if depth > limit {
                        return Some(line);
                    }
                }
                line += xml[i..end].matches('\n').count();
                i = end;
            }
            _ => i += 1,
        }
    }
    None
}

/// The attributes of URDF elements that hold numbers.
const NUMERIC: [(&str, &[&str]); 6] = [
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("origin", &["xyz", "rpy"]),
    ("axis", &["xyz"]),
    ("limit", &["lower", "upper", "effort", "velocity"]),
    ("dynamics", &["damping", "friction"]),
];

/// On a parse failure, the first numeric attribute that is not a number, named with its link or
/// joint, element, attribute and line (the parser's own message names none of them).
fn bad_number(xml: &str) -> Option<String> {
    let mut owners: Vec<(String, usize)> = Vec::new(); // ("link `x`", depth)
    let mut depth = 0usize;
    let mut rest = xml;
    let mut offset = 0;
    while let Some(start) = rest.find('<') {
        let tag_end = rest[start..].find('>')? + start;
        let tag = &rest[start + 1..tag_end];
        let line = xml[..offset + start].matches('\n').count() + 1;
        if tag.starts_with('/') {
            depth = depth.saturating_sub(1);
            while owners.last().is_some_and(|o| o.1 > depth) {
                owners.pop();
            }
        } else if !tag.starts_with('!') && !tag.starts_with('?') {
            let closed = tag.ends_with('/');
            let body = tag.trim_end_matches('/');
            let name = body.split_whitespace().next().unwrap_or("");
            let attrs = attributes(body);
            if !closed {
                depth += 1;
            }
            if name == "link" || name == "joint" {
                let n = attrs
                    .iter()
                    .find(|(k, _)| *k == "name")
                    .map_or("?", |a| a.1);
                owners.push((format!("{name} `{n}`"), depth));
            }
            if let Some((_, numeric)) = NUMERIC.iter().find(|(e, _)| *e == name) {
                for (k, v) in &attrs {
                    if numeric.contains(k)
                        && v.split_whitespace().any(|x| x.parse::<f64>().is_err())
                    {
                        let owner = owners.last().map_or("robot", |o| o.0.as_str());
                        return Some(format!(
                            "{owner}: <{name} {k}=\"{v}\">: `{k}` is not a number (line {line})"
                        ));
                    }
                }
            }
        }
        offset += tag_end + 1;
        rest = &rest[tag_end + 1..];
    }
    None
}

/// `key="value"` (or single-quoted) pairs of a start tag's text.
fn attributes(tag: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut rest = tag;
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].split_whitespace().last().unwrap_or("");
        let after = rest[eq + 1..].trim_start();
        let Some(quote) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(close) = after[1..].find(quote) else {
            break;
        };
        out.push((key, &after[1..1 + close]));
        rest = &after[close + 2..];
    }
    out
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
    /// Reads and converts the URDF file at `path`.
    pub fn from_file(path: &Path) -> Result<Self, UrdfError> {
        let text = read_text(path).map_err(|e| UrdfError {
            file: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_urdf(&path.display().to_string(), &text)
    }

    /// Converts URDF text; `file` names it in errors.
    pub fn from_urdf(file: &str, text: &str) -> Result<Self, UrdfError> {
        if let Some(line) = too_deep(text, MAX_XML_DEPTH) {
            return Err(UrdfError {
                file: file.to_string(),
                message: format!(
                    "line {line}: elements nested deeper than {MAX_XML_DEPTH} (a URDF needs 5)"
                ),
            });
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError {
            file: file.to_string(),
            message: bad_number(text).unwrap_or_else(|| {
                format!("not a valid URDF: {}", e.to_string().replace('\n', " "))
            }),
        })?;
        let mut loader = Loader {
            file,
            links: HashMap::new(),
            children: HashMap::new(),
        };
        for l in &robot.links {
            if loader.links.insert(&l.name, l).is_some() {
                return Err(loader.fail(format!("link `{}` is defined twice", l.name)));
            }
        }
        let mut is_child: HashMap<&str, &str> = HashMap::new();
        for j in &robot.joints {
            for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !loader.links.contains_key(name.as_str()) {
                    return Err(loader.fail(format!(
                        "joint `{}`: {role} link `{name}` does not exist",
                        j.name
                    )));
                }
            }
            if j.mimic.is_some() {
                return Err(loader.fail(format!(
                    "joint `{}`: mimic joints are not supported",
                    j.name
                )));
            }
            if let Some(other) = is_child.insert(&j.child.link, &j.name) {
                return Err(loader.fail(format!(
                    "link `{}` is the child of both joint `{other}` and joint `{}`",
                    j.child.link, j.name
                )));
            }
            loader.children.entry(&j.parent.link).or_default().push(j);
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !is_child.contains_key(n))
            .collect();
        let root = match roots.as_slice() {
            [one] => *one,
            [] => return Err(loader.fail("no root link: the joints form a cycle")),
            many => {
                return Err(loader.fail(format!(
                    "{} root links ({}): a single tree is needed",
                    many.len(),
                    many.join(", ")
                )))
            }
        };
        // Every link must hang from the root (a cycle elsewhere would leave some unreachable).
        let mut reached = std::collections::HashSet::from([root]);
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            for j in loader.children.get(l).into_iter().flatten() {
                if reached.insert(j.child.link.as_str()) {
                    stack.push(&j.child.link);
                }
            }
        }
        if reached.len() < robot.links.len() {
            let lost: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !reached.contains(n))
                .collect();
            return Err(loader.fail(format!(
                "links {} are not connected to the root link `{root}` (the joints form a cycle)",
                lost.iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }

        let mut joint_names = Vec::new();
        let mut effort_limits = Vec::new();
        let mut links = Vec::new();
        let mut start = root;
        let mut incoming: Option<(&urdf_rs::Joint, Isometry3<f64>)> = None;
        loop {
            let mut props = MassProps::ZERO;
            let mut moving = Vec::new();
            loader.body(start, Isometry3::identity(), &mut props, &mut moving)?;
            if let Some((j, origin)) = incoming {
                if props.mass <= 0.0 {
                    let has_inertial = text_has_inertial(text, start);
                    return Err(loader.fail(if has_inertial {
                        format!("link `{start}` (moved by joint `{}`): zero mass; every moving body needs a mass", j.name)
                    } else {
                        format!("link `{start}` (moved by joint `{}`): missing inertial", j.name)
                    }));
                }
                let axis = Vector3::from(j.axis.xyz.0);
                if !axis.iter().all(|x| x.is_finite()) || axis.norm() == 0.0 {
                    return Err(loader.fail(format!(
                        "joint `{}`: axis must be a non-zero vector",
                        j.name
                    )));
                }
                let kind = match j.joint_type {
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    _ => JointKind::Revolute,
                };
                joint_names.push(j.name.clone());
                let effort = j.limit.effort;
                effort_limits.push((effort.is_finite() && effort > 0.0).then_some(effort));
                links.push(Link {
                    kind,
                    origin,
                    axis: Unit::new_normalize(axis),
                    mass: props.mass,
                    com: props.com,
                    inertia: props.inertia,
                });
            }
            match moving.as_slice() {
                [] => break,
                [(j, origin)] => {
                    incoming = Some((j, *origin));
                    start = &j.child.link;
                }
                many => {
                    return Err(loader.fail(format!(
                        "link `{start}`: the tree branches into moving joints {}; a serial chain is needed",
                        many.iter().map(|(j, _)| format!("`{}`", j.name)).collect::<Vec<_>>().join(" and ")
                    )))
                }
            }
        }
        if links.is_empty() {
            return Err(loader.fail("no moving joint (revolute, continuous or prismatic)"));
        }
        if links.len() > MAX_DOF {
            return Err(loader.fail(format!(
                "{} moving joints; at most {MAX_DOF} are supported",
                links.len()
            )));
        }
        Ok(Self {
            name: robot.name.clone(),
            joint_names,
            links,
            effort_limits,
            tip: start.to_string(),
        })
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// The arm as a [`usde_core::dynamic::DynArm`] (sized at run time, for bindings), with
    /// gravity `gravity` in the root frame [m/s^2].
    pub fn dyn_arm(&self, gravity: Vector3<f64>) -> Result<usde_core::dynamic::DynArm, UrdfError> {
        use usde_core::dynamic::{ArmError, DynArm};
        DynArm::chain(&self.links, gravity.into()).map_err(|e| UrdfError {
            file: self.name.clone(),
            message: match e {
                ArmError::Chain(c) => {
                    format!("{c} (joint `{}`)", self.joint_names[chain_index(&c)])
                }
                other => other.to_string(),
            },
        })
    }

    /// The torque limits for a loop ([`usde_core::control_loop::SampledLoop::with_torque_limits`]):
    /// each joint's `effort`, infinity where the file gives none. `None` if `N` is not
    /// [`UrdfArm::dof`].
    pub fn torque_limits<const N: usize>(&self) -> Option<usde_core::Vector<N>> {
        (self.effort_limits.len() == N).then(|| {
            usde_core::Vector::<N>::from_fn(|i, _| self.effort_limits[i].unwrap_or(f64::INFINITY))
        })
    }

    /// The chain with `N` joints and gravity `gravity` in the root frame [m/s^2].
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
        Chain::new(links, gravity).map_err(|e| {
            fail(format!(
                "{e} (joint `{}`)",
                self.joint_names[chain_index(&e)]
            ))
        })
    }
}

fn chain_index(e: &usde_core::model::ChainError) -> usize {
    use usde_core::model::ChainError::*;
    match *e {
        Mass { index } | Inertia { index } | NotFinite { index } => index,
    }
}

/// Whether the `<link name="...">` element of `link` has an `<inertial>` child (urdf-rs fills a
/// missing one with zeros, so the text is asked).
fn text_has_inertial(text: &str, link: &str) -> bool {
    for quote in ['"', '\''] {
        let open = format!("name={quote}{link}{quote}");
        let mut from = 0;
        while let Some(pos) = text[from..].find(&open) {
            let at = from + pos;
            let head = text[..at].rfind('<').map(|s| &text[s..at]).unwrap_or("");
            if head.trim_start_matches('<').trim().starts_with("link") {
                let rest = &text[at..];
                let tag_end = rest.find('>').unwrap_or(0);
                if rest[..tag_end].ends_with('/') {
                    return false; // <link name="..."/>
                }
                let end = rest.find("</link>").unwrap_or(rest.len());
                return rest[..end].contains("<inertial");
            }
            from = at + open.len();
        }
    }
    false
}

/// Runs `$body` with `$n` (a runtime joint count, 1 to [`MAX_DOF`]) bound as the const `$N`;
/// evaluates `$otherwise` for any other count.
#[macro_export]
macro_rules! with_dof {
    ($n:expr, $N:ident => $body:expr, $otherwise:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            8 => {
                const $N: usize = 8;
                $body
            }
            _ => $otherwise,
        }
    };
}
