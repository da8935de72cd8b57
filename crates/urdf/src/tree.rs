//! The URDF's kinematic tree: its links and joints, the root-to-tip path chosen from it, the
//! joints held (locked, mimic, fixed) and the bodies they carry.

use super::*;

pub(crate) fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// Whether a joint type has one coordinate (can be an arm joint).
pub(crate) fn one_dof(j: &urdf_rs::Joint) -> bool {
    matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

pub(crate) fn type_name(j: &urdf_rs::Joint) -> String {
    format!("{:?}", j.joint_type).to_lowercase()
}

pub(crate) fn quoted<'s>(names: impl IntoIterator<Item = &'s str>) -> String {
    names
        .into_iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The file's kinematic tree, checked: one root, every link reached once.
pub(crate) struct Tree<'a> {
    pub(crate) file: &'a str,
    pub(crate) links: HashMap<&'a str, &'a urdf_rs::Link>,
    pub(crate) joints: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// In file order.
    pub(crate) joint_list: &'a [urdf_rs::Joint],
    pub(crate) children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    /// The joint whose child each link is.
    pub(crate) parent: HashMap<&'a str, &'a urdf_rs::Joint>,
    pub(crate) root: &'a str,
}

/// The arm's joints and the values of every held joint.
pub(crate) struct Chosen<'a> {
    pub(crate) root: &'a str,
    pub(crate) tip: &'a str,
    pub(crate) arm: Vec<&'a urdf_rs::Joint>,
    pub(crate) held: HashMap<&'a str, f64>,
    /// Mimic joints whose master does not exist.
    pub(crate) warnings: Vec<String>,
}

impl<'a> Tree<'a> {
    pub(crate) fn fail(&self, message: impl Into<String>) -> UrdfError {
        UrdfError {
            file: self.file.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn new(file: &'a str, robot: &'a urdf_rs::Robot) -> Result<Self, UrdfError> {
        let mut tree = Tree {
            file,
            links: HashMap::new(),
            joints: HashMap::new(),
            joint_list: &robot.joints,
            children: HashMap::new(),
            parent: HashMap::new(),
            root: "",
        };
        for l in &robot.links {
            if tree.links.insert(&l.name, l).is_some() {
                return Err(tree.fail(format!("link `{}` is defined twice", l.name)));
            }
        }
        for j in &robot.joints {
            if tree.joints.insert(&j.name, j).is_some() {
                return Err(tree.fail(format!("joint `{}` is defined twice", j.name)));
            }
            for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !tree.links.contains_key(name.as_str()) {
                    return Err(tree.fail(format!(
                        "joint `{}`: {role} link `{name}` does not exist",
                        j.name
                    )));
                }
            }
            if let Some(other) = tree.parent.insert(&j.child.link, j) {
                return Err(tree.fail(format!(
                    "link `{}` is the child of both joint `{}` and joint `{}`",
                    j.child.link, other.name, j.name
                )));
            }
            tree.children.entry(&j.parent.link).or_default().push(j);
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !tree.parent.contains_key(n))
            .collect();
        tree.root = match roots.as_slice() {
            [one] => one,
            [] if robot.links.is_empty() => return Err(tree.fail("the robot has no links")),
            [] => return Err(tree.fail("no root link: the joints form a cycle")),
            many => {
                return Err(tree.fail(format!(
                    "{} root links ({}): a single tree is needed",
                    many.len(),
                    many.join(", ")
                )))
            }
        };
        // Every link must hang from the root (a cycle elsewhere would leave some unreachable).
        let reached = tree.below(tree.root);
        if reached.len() < robot.links.len() {
            let reached: HashSet<&str> = reached.into_iter().collect();
            let lost = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !reached.contains(n));
            return Err(tree.fail(format!(
                "links {} are not connected to the root link `{}` (the joints form a cycle)",
                quoted(lost),
                tree.root
            )));
        }
        Ok(tree)
    }

    /// `link` and every link below it, parents before children (iterative: a file's depth cannot
    /// reach the stack).
    pub(crate) fn below(&self, link: &'a str) -> Vec<&'a str> {
        let mut out = vec![link];
        let mut seen = HashSet::from([link]);
        let mut k = 0;
        while k < out.len() {
            for j in self.children.get(out[k]).into_iter().flatten() {
                if seen.insert(j.child.link.as_str()) {
                    out.push(&j.child.link);
                }
            }
            k += 1;
        }
        out
    }

    pub(crate) fn link(&self, role: &str, name: &str) -> Result<&'a str, UrdfError> {
        self.links
            .get_key_value(name)
            .map(|(k, _)| *k)
            .ok_or_else(|| {
                // Name the links there are (the first 40, alphabetically).
                let mut names: Vec<&str> = self.links.keys().copied().collect();
                names.sort_unstable();
                let shown = names.len().min(40);
                let more = if names.len() > shown {
                    format!(" and {} more", names.len() - shown)
                } else {
                    String::new()
                };
                self.fail(format!(
                    "{role} link `{name}` does not exist; the links are {}{more}",
                    quoted(names[..shown].to_vec())
                ))
            })
    }

    /// The joints from `root` down to `tip`, in that order.
    pub(crate) fn path(
        &self,
        root: &str,
        tip: &'a str,
    ) -> Result<Vec<&'a urdf_rs::Joint>, UrdfError> {
        if root == tip {
            return Err(self.fail(format!("root and tip are the same link `{tip}`")));
        }
        let mut path = Vec::new();
        let mut link = tip;
        while link != root {
            let Some(j) = self.parent.get(link) else {
                return Err(self.fail(format!(
                    "tip link `{tip}` does not hang below root link `{root}`"
                )));
            };
            path.push(*j);
            link = &j.parent.link;
        }
        path.reverse();
        Ok(path)
    }

    /// The one end of the moving joints below `root` (joints in `locked`, and mimics of them, do
    /// not move): the child link of the only moving joint with no moving joint below it.
    pub(crate) fn default_tip(
        &self,
        root: &'a str,
        locked: &HashMap<&str, f64>,
    ) -> Result<&'a str, UrdfError> {
        // A mimic joint moves if its master does.
        // A mimic joint moves if its master does (a cycle of mimics is refused later, when the
        // held values are resolved).
        let moving = |j: &urdf_rs::Joint| {
            one_dof(j)
                && self
                    .master(j)
                    .is_some_and(|(m, _, _)| one_dof(m) && !locked.contains_key(m.name.as_str()))
        };
        let order = self.below(root);
        let mut moves_below: HashMap<&str, bool> = HashMap::new();
        for link in order.iter().rev() {
            let any = self
                .children
                .get(link)
                .into_iter()
                .flatten()
                .any(|j| moving(j) || moves_below[j.child.link.as_str()]);
            moves_below.insert(link, any);
        }
        let ends: Vec<&'a str> = order
            .iter()
            .filter_map(|l| self.parent.get(l).filter(|j| *l != root && moving(j)))
            .filter(|j| !moves_below[j.child.link.as_str()])
            .map(|j| j.child.link.as_str())
            .collect();
        match ends.as_slice() {
            [] => Err(self.fail(if root == self.root {
                "no moving joint (revolute, continuous or prismatic)".to_string()
            } else {
                format!("no moving joint below root link `{root}`")
            })),
            [one] => Ok(one),
            many => Err(self.fail(format!(
                "the tree has {} ends of moving joints below link `{root}`; choose the arm's tip among {}",
                many.len(),
                quoted(many.iter().copied())
            ))),
        }
    }

    /// The arm's joints for `sel`, and the value of every other one-coordinate joint.
    pub(crate) fn choose(&self, sel: &Selection) -> Result<Chosen<'a>, UrdfError> {
        let mut lock: HashMap<&str, f64> = HashMap::new();
        for (name, value) in &sel.lock {
            let Some(j) = self.joints.get(name.as_str()) else {
                return Err(self.fail(format!("lock: joint `{name}` does not exist")));
            };
            if !value.is_finite() {
                return Err(self.fail(format!("lock: joint `{name}`: the value must be finite")));
            }
            if !one_dof(j) {
                return Err(self.fail(format!(
                    "lock: joint `{name}` is {}; only revolute, continuous and prismatic joints take a value (others are held at their zero pose)",
                    type_name(j)
                )));
            }
            if let Some(m) = self.mimic(j) {
                return Err(self.fail(format!(
                    "lock: joint `{name}` mimics joint `{}` and follows it; lock that one",
                    m.joint
                )));
            }
            if lock.insert(&j.name, *value).is_some() {
                return Err(self.fail(format!("lock: joint `{name}` is locked twice")));
            }
        }
        let root = match &sel.root {
            Some(r) => self.link("root", r)?,
            None => self.root,
        };
        let tip = match &sel.tip {
            Some(t) => self.link("tip", t)?,
            None => self.default_tip(root, &lock)?,
        };
        let mut arm = Vec::new();
        for j in self.path(root, tip)? {
            if lock.contains_key(j.name.as_str()) || self.mimic(j).is_some() {
                continue;
            }
            match j.joint_type {
                urdf_rs::JointType::Fixed => {}
                _ if one_dof(j) => arm.push(j),
                _ => {
                    return Err(self.fail(format!(
                        "joint `{}`: type `{}` is not supported between the root and the tip (revolute, continuous, prismatic, fixed); choose a root below it",
                        j.name,
                        type_name(j)
                    )))
                }
            }
        }
        if arm.is_empty() {
            return Err(self.fail(format!(
                "no moving joint between root link `{root}` and tip link `{tip}`"
            )));
        }
        let in_arm: HashSet<&str> = arm.iter().map(|j| j.name.as_str()).collect();
        let mut held = HashMap::new();
        let mut warnings = Vec::new();
        for j in self.joint_list.iter().filter(|j| one_dof(j)) {
            if !in_arm.contains(j.name.as_str()) {
                held.insert(j.name.as_str(), self.held_value(j, &in_arm, &lock)?);
            }
            if let Some(m) = j.mimic.as_ref().filter(|_| self.mimic(j).is_none()) {
                warnings.push(format!(
                    "joint `{}` mimics joint `{}`, which does not exist; it is taken as an independent joint",
                    j.name, m.joint
                ));
            }
        }
        Ok(Chosen {
            root,
            tip,
            arm,
            held,
            warnings,
        })
    }

    /// The joint's mimic element, if it names a joint of the file. (One that names no joint,
    /// as some generated files do, is a warning, and the joint is independent.)
    pub(crate) fn mimic(&self, j: &urdf_rs::Joint) -> Option<&'a urdf_rs::Mimic> {
        let joint: &'a urdf_rs::Joint = self.joints.get(j.name.as_str())?;
        joint
            .mimic
            .as_ref()
            .filter(|m| self.joints.contains_key(m.joint.as_str()))
    }

    /// The joint that `j` follows through its mimic masters (`j` itself if it mimics none), and
    /// `(scale, shift)` with `q_j = scale * q_master + shift`; `None` for a cycle of mimics.
    pub(crate) fn master(&self, j: &'a urdf_rs::Joint) -> Option<(&'a urdf_rs::Joint, f64, f64)> {
        let (mut j, mut scale, mut shift) = (j, 1.0, 0.0);
        for _ in 0..=self.joint_list.len() {
            let Some(m) = self.mimic(j) else {
                return Some((j, scale, shift));
            };
            shift += scale * m.offset.unwrap_or(0.0);
            scale *= m.multiplier.unwrap_or(1.0);
            j = self.joints[m.joint.as_str()];
        }
        None
    }

    /// A held joint's value: its lock, 0, or (a mimic joint) `multiplier * master + offset`.
    pub(crate) fn held_value(
        &self,
        j: &'a urdf_rs::Joint,
        arm: &HashSet<&str>,
        lock: &HashMap<&str, f64>,
    ) -> Result<f64, UrdfError> {
        let Some((master, scale, shift)) = self.master(j) else {
            return Err(self.fail(format!(
                "joint `{}`: its mimic masters form a cycle",
                j.name
            )));
        };
        // An arm joint mimics nothing, so the chain ends at it if it reaches one.
        if arm.contains(master.name.as_str()) {
            return Err(self.fail(format!(
                "joint `{}` mimics joint `{}`, an arm joint: coupled joints are not supported; lock `{}` or choose a tip before it",
                j.name, master.name, master.name
            )));
        }
        if !one_dof(master) {
            return Err(self.fail(format!(
                "joint `{}` mimics joint `{}`, which is {}",
                j.name,
                master.name,
                type_name(master)
            )));
        }
        Ok(scale * lock.get(master.name.as_str()).copied().unwrap_or(0.0) + shift)
    }

    /// The motion of a held joint at `value`.
    pub(crate) fn held_motion(
        &self,
        j: &urdf_rs::Joint,
        value: f64,
    ) -> Result<Isometry3<f64>, UrdfError> {
        if value == 0.0 {
            return Ok(Isometry3::identity());
        }
        let axis = self.axis(j)?;
        Ok(match j.joint_type {
            urdf_rs::JointType::Prismatic => {
                Isometry3::translation(axis[0] * value, axis[1] * value, axis[2] * value)
            }
            _ => Isometry3::rotation(axis.into_inner() * value),
        })
    }

    pub(crate) fn axis(&self, j: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>, UrdfError> {
        let axis = Vector3::from(j.axis.xyz.0);
        if !axis.iter().all(|x| x.is_finite()) || axis.norm() == 0.0 {
            return Err(self.fail(format!(
                "joint `{}`: axis must be a non-zero vector",
                j.name
            )));
        }
        Ok(Unit::new_normalize(axis))
    }

    /// The inertial of `link` in the body frame, where the link frame sits at `at`.
    pub(crate) fn inertial(
        &self,
        link: &urdf_rs::Link,
        at: &Isometry3<f64>,
    ) -> Result<MassProps, UrdfError> {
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
        let frame = at * pose(&i.origin);
        let r = frame.rotation.to_rotation_matrix();
        Ok(MassProps {
            mass: m,
            com: frame.translation.vector,
            inertia: r * tensor * r.transpose(),
        })
    }

    /// The rigid body that starts at `link` (its frame at `at`): that link and everything held
    /// to it, merged into `props` (not for the `base`, which does not move); its links into
    /// `members`; the arm joints that leave it, with
    /// their origins in the body frame, into `moving`.
    pub(crate) fn body(
        &self,
        chosen: &Chosen<'a>,
        link: &'a str,
        base: bool,
        props: &mut MassProps,
        members: &mut Vec<&'a str>,
        moving: &mut Vec<(&'a urdf_rs::Joint, Isometry3<f64>)>,
    ) -> Result<(), UrdfError> {
        let arm: HashSet<&str> = chosen.arm.iter().map(|j| j.name.as_str()).collect();
        let mut stack = vec![(link, Isometry3::identity())];
        while let Some((link, at)) = stack.pop() {
            members.push(link);
            if !base {
                *props = props.add(&self.inertial(self.links[link], &at)?);
            }
            // Held children are pushed in reverse, so that bodies merge in the file's order
            // (depth first), as a recursion would.
            let held_from = stack.len();
            for j in self.children.get(link).into_iter().flatten() {
                let origin = at * pose(&j.origin);
                if arm.contains(j.name.as_str()) {
                    moving.push((j, origin));
                } else {
                    let value = chosen.held.get(j.name.as_str()).copied().unwrap_or(0.0);
                    stack.push((&j.child.link, origin * self.held_motion(j, value)?));
                }
            }
            stack[held_from..].reverse();
        }
        Ok(())
    }
}
