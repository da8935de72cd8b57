//! What a 3-D view of the robot needs from its URDF: every link's visual geometry (boxes,
//! cylinders, capsules, spheres and meshes, with their colours) and every joint of the tree
//! (origin, axis, kind), each arm joint with its index in `q` and every other joint at the value
//! it is held at. The HTML report builds the robot from it and moves it over a run.
//!
//! Poses are the URDF's: a joint's child frame is `origin * motion(q)` in its parent's frame, with
//! `rpy` turned into a unit quaternion `Rz(yaw) Ry(pitch) Rx(roll)` here, once, so that no other
//! program has to agree on the angle convention. Mesh files are named as the URDF names them
//! (`package://`, `file://` or relative): [`resolve_mesh`] finds them.

use std::path::{Path, PathBuf};

use nalgebra::UnitQuaternion;

/// A frame relative to its parent: translation [m] and rotation as a unit quaternion
/// `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub xyz: [f64; 3],
    pub quaternion: [f64; 4],
}

impl Pose {
    fn of(p: &urdf_rs::Pose) -> Self {
        let q = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
        Pose {
            xyz: *p.xyz,
            quaternion: [q.i, q.j, q.k, q.w],
        }
    }
}

/// A visual shape, in the URDF's terms (cylinders and capsules along their frame's z axis).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A mesh file as the URDF names it, with its scale.
    Mesh {
        filename: String,
        scale: [f64; 3],
    },
}

/// One `<visual>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    pub origin: Pose,
    pub shape: Shape,
    /// The material's colour (its own or the robot-level material it names), if any.
    pub rgba: Option<[f64; 4]>,
}

/// A link and what it looks like.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewLink {
    pub name: String,
    pub visuals: Vec<Visual>,
}

/// How a joint moves its child.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Revolute,
    Prismatic,
    /// Fixed, or a floating, planar or spherical joint (drawn at its zero pose).
    Fixed,
}

/// A joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewJoint {
    pub name: String,
    pub parent: String,
    pub child: String,
    pub origin: Pose,
    /// The unit axis in the joint frame.
    pub axis: [f64; 3],
    pub motion: Motion,
    /// The joint's index in the arm's `q`, if it is an arm joint.
    pub arm_index: Option<usize>,
    /// Where a joint that is not the arm's is held [rad or m].
    pub held: f64,
}

/// The whole robot as a tree, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The file's root link (the view's world frame).
    pub root: String,
    pub links: Vec<ViewLink>,
    pub joints: Vec<ViewJoint>,
}

impl Scene {
    /// The scene of `robot`, whose root is `root`, for an arm with joints `arm` and the other
    /// joints held at `held` (0 where not listed).
    pub(crate) fn new(
        robot: &urdf_rs::Robot,
        root: &str,
        arm: &[String],
        held: &[(String, f64)],
    ) -> Self {
        let material = |m: &Option<urdf_rs::Material>| -> Option<[f64; 4]> {
            let m = m.as_ref()?;
            m.color.as_ref().map(|c| *c.rgba).or_else(|| {
                robot
                    .materials
                    .iter()
                    .find(|r| r.name == m.name)
                    .and_then(|r| r.color.as_ref().map(|c| *c.rgba))
            })
        };
        let links = robot
            .links
            .iter()
            .map(|l| ViewLink {
                name: l.name.clone(),
                visuals: l
                    .visual
                    .iter()
                    .map(|v| Visual {
                        origin: Pose::of(&v.origin),
                        shape: match &v.geometry {
                            urdf_rs::Geometry::Box { size } => Shape::Box { size: **size },
                            urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                                radius: *radius,
                                length: *length,
                            },
                            urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                                radius: *radius,
                                length: *length,
                            },
                            urdf_rs::Geometry::Sphere { radius } => {
                                Shape::Sphere { radius: *radius }
                            }
                            urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
                                filename: filename.clone(),
                                scale: scale.as_ref().map_or([1.0; 3], |s| **s),
                            },
                        },
                        rgba: material(&v.material),
                    })
                    .collect(),
            })
            .collect();
        let joints = robot
            .joints
            .iter()
            .map(|j| {
                let axis = nalgebra::Vector3::from(*j.axis.xyz);
                let norm = axis.norm();
                ViewJoint {
                    name: j.name.clone(),
                    parent: j.parent.link.clone(),
                    child: j.child.link.clone(),
                    origin: Pose::of(&j.origin),
                    axis: if norm > 0.0 {
                        (axis / norm).into()
                    } else {
                        [1.0, 0.0, 0.0]
                    },
                    motion: match j.joint_type {
                        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                            Motion::Revolute
                        }
                        urdf_rs::JointType::Prismatic => Motion::Prismatic,
                        _ => Motion::Fixed,
                    },
                    arm_index: arm.iter().position(|a| *a == j.name),
                    held: held
                        .iter()
                        .find(|(name, _)| *name == j.name)
                        .map_or(0.0, |h| h.1),
                }
            })
            .collect();
        Scene {
            root: root.to_string(),
            links,
            joints,
        }
    }

    /// Whether any link has visual geometry (without any, a view draws the joints and the
    /// segments between them).
    pub fn has_visuals(&self) -> bool {
        self.links.iter().any(|l| !l.visuals.is_empty())
    }
}

/// The file a mesh's `filename` names, for a URDF at `urdf`: `file://` paths as they are;
/// `package://NAME/rest` at `rest` under the nearest folder above the URDF that is named `NAME`
/// or holds a folder `NAME` (how a ROS workspace or an installed description package lays them
/// out), or under a folder of `ROS_PACKAGE_PATH` that holds `NAME`; anything else relative to the
/// URDF's folder. `None` if no such file exists.
pub fn resolve_mesh(urdf: &Path, filename: &str) -> Option<PathBuf> {
    let dir = urdf.parent().unwrap_or(Path::new("."));
    let found = |p: PathBuf| p.is_file().then_some(p);
    if let Some(path) = filename.strip_prefix("file://") {
        return found(PathBuf::from(path));
    }
    let Some(rest) = filename.strip_prefix("package://") else {
        return found(dir.join(filename));
    };
    let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
    let absolute = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    for up in absolute.ancestors() {
        if up.file_name().is_some_and(|n| n == package) {
            if let Some(p) = found(up.join(inside)) {
                return Some(p);
            }
        }
        if let Some(p) = found(up.join(package).join(inside)) {
            return Some(p);
        }
    }
    let paths = std::env::var_os("ROS_PACKAGE_PATH")?;
    std::env::split_paths(&paths).find_map(|p| found(p.join(package).join(inside)))
}

/// `text`, a URDF read from `from`, as it must be to be written at `to`: every `<mesh
/// filename>` that [`resolve_mesh`] finds from `from` but not from `to` (a path relative to the
/// old folder, a `package://` found by walking up from it) becomes the `file://` URI of the file
/// it named; one still found from `to` (an absolute path, a package on `ROS_PACKAGE_PATH`) or
/// found from neither is kept as written.
pub fn with_meshes_from(text: &str, from: &Path, to: &Path) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("<mesh") {
        let tag_end = rest[at..].find('>').map_or(rest.len(), |e| at + e);
        let tag = &rest[at..tag_end];
        let value = tag.find("filename").and_then(|f| {
            let after = tag[f + "filename".len()..].trim_start().strip_prefix('=')?;
            let after = after.trim_start();
            let quote = after.chars().next().filter(|c| *c == '"' || *c == '\'')?;
            let start = at + tag.len() - after.len() + 1;
            let len = after[1..].find(quote)?;
            Some((start, start + len))
        });
        let Some((start, end)) = value else {
            out.push_str(&rest[..tag_end]);
            rest = &rest[tag_end..];
            continue;
        };
        let name = &rest[start..end];
        out.push_str(&rest[..start]);
        match (resolve_mesh(to, name), resolve_mesh(from, name)) {
            (None, Some(file)) => {
                let file = std::path::absolute(&file).unwrap_or(file);
                out.push_str(&format!("file://{}", file.display()));
            }
            _ => out.push_str(name),
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="r">
      <material name="blue"><color rgba="0 0 1 1"/></material>
      <link name="base"><visual><geometry><box size="0.1 0.2 0.3"/></geometry>
        <material name="blue"/></visual></link>
      <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><origin xyz="0 0 0.5" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.05" length="1"/></geometry>
        <material name="red"><color rgba="1 0 0 0.5"/></material></visual></link>
      <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><geometry><mesh filename="package://pkg/meshes/b.stl" scale="0.001 0.001 0.001"/></geometry></visual></link>
      <link name="finger"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 0.1" rpy="0.3 0.2 0.1"/><axis xyz="0 0 2"/><limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 1"/><axis xyz="1 0 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
      <joint name="grip" type="revolute"><parent link="b"/><child link="finger"/>
        <axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
    </robot>"#;

    fn arm() -> crate::UrdfArm {
        let sel = crate::Selection {
            tip: Some("b".into()),
            lock: vec![("grip".into(), 0.25)],
            ..Default::default()
        };
        crate::UrdfArm::load("r.urdf", URDF, &sel).unwrap()
    }

    #[test]
    fn the_scene_is_the_files_tree_with_arm_indices_and_held_values() {
        let arm = arm();
        let s = &arm.scene;
        assert_eq!(s.root, "base");
        assert!(s.has_visuals());
        assert_eq!(
            s.links[0].visuals[0].shape,
            Shape::Box {
                size: [0.1, 0.2, 0.3]
            }
        );
        // A material by name from the robot level, and one of its own.
        assert_eq!(s.links[0].visuals[0].rgba, Some([0.0, 0.0, 1.0, 1.0]));
        assert_eq!(s.links[1].visuals[0].rgba, Some([1.0, 0.0, 0.0, 0.5]));
        assert_eq!(
            s.links[2].visuals[0].shape,
            Shape::Mesh {
                filename: "package://pkg/meshes/b.stl".into(),
                scale: [0.001; 3]
            }
        );
        let j: Vec<_> = s
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j.motion, j.arm_index, j.held))
            .collect();
        assert_eq!(
            j,
            [
                ("j1", Motion::Revolute, Some(0), 0.0),
                ("j2", Motion::Prismatic, Some(1), 0.0),
                ("grip", Motion::Revolute, None, 0.25)
            ]
        );
        assert_eq!(s.joints[0].axis, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn rpy_becomes_the_quaternion_of_rz_ry_rx() {
        let p = arm().scene.joints[0].origin;
        let q = nalgebra::Quaternion::new(
            p.quaternion[3],
            p.quaternion[0],
            p.quaternion[1],
            p.quaternion[2],
        );
        let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
        let expected = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.1)
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), 0.2)
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.3);
        let err = (r.matrix() - expected.matrix()).abs().max();
        assert!(err < 1e-15, "{err}");
        assert_eq!(p.xyz, [0.0, 0.0, 0.1]);
        // A break of the convention (roll and yaw swapped) is seen.
        let swapped = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.1)
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), 0.2)
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.3);
        assert!((r.matrix() - swapped.matrix()).abs().max() > 1e-2);
    }

    #[test]
    fn meshes_are_found_as_ros_lays_them_out() {
        let root = std::env::temp_dir().join(format!("usde-view-{}", std::process::id()));
        let urdf = root.join("pkg/urdf/r.urdf");
        std::fs::create_dir_all(urdf.parent().unwrap()).unwrap();
        std::fs::create_dir_all(root.join("pkg/meshes")).unwrap();
        std::fs::write(root.join("pkg/meshes/b.stl"), b"solid b\nendsolid b\n").unwrap();
        let mesh = root.join("pkg/meshes/b.stl");
        // A folder above named as the package, a sibling holding it, relative, file://.
        assert_eq!(
            resolve_mesh(&urdf, "package://pkg/meshes/b.stl"),
            Some(mesh.clone())
        );
        let beside = root.join("other/urdf/r.urdf");
        std::fs::create_dir_all(beside.parent().unwrap()).unwrap();
        assert_eq!(
            resolve_mesh(&beside, "package://pkg/meshes/b.stl").map(|p| p.canonicalize().unwrap()),
            Some(mesh.canonicalize().unwrap())
        );
        assert_eq!(
            resolve_mesh(&urdf, "../meshes/b.stl").map(|p| p.canonicalize().unwrap()),
            Some(mesh.canonicalize().unwrap())
        );
        let file = format!("file://{}", mesh.display());
        assert_eq!(resolve_mesh(&urdf, &file), Some(mesh.clone()));
        assert_eq!(resolve_mesh(&urdf, "package://pkg/meshes/none.stl"), None);
        // Written elsewhere, the file keeps every mesh it could find: those no longer found from
        // there become file:// URIs, the rest stay as written.
        let text = r#"<mesh filename="package://pkg/meshes/b.stl"/> <mesh scale="1 1 1" filename='package://pkg/meshes/none.stl'/> <mesh filename="/abs/x.stl"/>"#;
        let away = std::env::temp_dir()
            .join("usde-view-test-away")
            .join("identified.urdf");
        let moved = with_meshes_from(text, &urdf, &away);
        let file = resolve_mesh(&urdf, "package://pkg/meshes/b.stl").unwrap();
        let file = std::path::absolute(&file).unwrap();
        assert_eq!(
            moved,
            format!(
                r#"<mesh filename="file://{}"/> <mesh scale="1 1 1" filename='package://pkg/meshes/none.stl'/> <mesh filename="/abs/x.stl"/>"#,
                file.display()
            )
        );
        assert_eq!(
            resolve_mesh(&away, &format!("file://{}", file.display())),
            Some(file)
        );
        assert_eq!(
            with_meshes_from(text, &urdf, &urdf),
            text,
            "found from both: kept"
        );
        assert_eq!(resolve_mesh(&urdf, "package://nopkg/meshes/b.stl"), None);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
