//! Loading URDF: the shipped models, the SCARA against the closed form (26), and errors that name
//! the file and the link or joint, never a panic.

use std::path::PathBuf;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use usde_core::model::{JointKind, RobotModel, Scara};
use usde_core::Vector;
use usde_urdf::{Selection, UrdfArm};

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(name)
}

const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// The largest absolute entry, or infinity if any entry is NaN or infinite (`amax` skips NaN).
fn err<const R: usize, const C: usize>(m: nalgebra::SMatrix<f64, R, C>) -> f64 {
    if m.iter().all(|x| x.is_finite()) {
        m.amax()
    } else {
        f64::INFINITY
    }
}

#[test]
fn shipped_models_load_with_their_joints() {
    let scara = UrdfArm::from_file(&model("scara.urdf")).unwrap();
    assert_eq!(scara.joint_names, ["joint_1", "joint_2"]);
    let v2r = UrdfArm::from_file(&model("vertical-2r.urdf")).unwrap();
    assert_eq!(v2r.joint_names, ["shoulder", "elbow"]);
    // The elbow motor (fixed joint) is merged into the upper arm: 2.0 + 0.5 kg.
    assert!((v2r.links[0].mass - 2.5).abs() < 1e-12);
    assert_eq!(UrdfArm::from_file(&model("puma560.urdf")).unwrap().dof(), 6);
    let panda = UrdfArm::from_file(&model("panda-like.urdf")).unwrap();
    assert_eq!(panda.dof(), 7);
    assert!(panda.links.iter().all(|l| l.kind == JointKind::Revolute));
}

#[test]
fn scara_urdf_equals_the_closed_form_26() {
    let arm = UrdfArm::from_file(&model("scara.urdf"))
        .unwrap()
        .chain::<2>(G)
        .unwrap();
    let closed = Scara::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..500 {
        let q = Vector::<2>::new(rng.gen_range(-4.0..4.0), rng.gen_range(-4.0..4.0));
        let qd = Vector::<2>::new(rng.gen_range(-4.0..4.0), rng.gen_range(-4.0..4.0));
        assert!(err(arm.mass_matrix(&q) - closed.mass_matrix(&q)) < 1e-12);
        assert!(err(arm.coriolis_matrix(&q, &qd) - closed.coriolis_matrix(&q, &qd)) < 1e-12);
        assert!(err(arm.mass_matrix_dot(&q, &qd) - closed.mass_matrix_dot(&q, &qd)) < 1e-12);
        assert!(err(arm.gravity(&q) - closed.gravity(&q)) < 1e-12);
        assert!(err(arm.h(&q, &qd) - closed.h(&q, &qd)) < 1e-12);
    }
}

const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="a">
    <inertial><origin xyz="0 0 0.2"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="b">
    <inertial><origin xyz="0 0 0.1"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
</robot>
"#;

fn refuse(text: &str, expect: &[&str]) {
    let e = UrdfArm::from_urdf("arm.urdf", text)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("arm.urdf: "), "{e}");
    assert!(!e.contains('\n'), "not one line: {e}");
    for x in expect {
        assert!(e.contains(x), "{x:?} not in {e:?}");
    }
}

#[test]
fn the_good_one_loads() {
    let arm = UrdfArm::from_urdf("arm.urdf", GOOD).unwrap();
    assert_eq!(arm.joint_names, ["j1", "j2"]);
    assert_eq!(arm.links[1].kind, JointKind::Prismatic);
    assert!(arm.chain::<2>(G).is_ok());
    assert!(arm
        .chain::<3>(G)
        .unwrap_err()
        .to_string()
        .contains("2 moving joints, not 3"));
}

#[test]
fn errors_name_the_link_or_joint() {
    let no_inertial = GOOD.replace(
        r#"<inertial><origin xyz="0 0 0.1"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>"#,
        "",
    );
    refuse(
        &no_inertial,
        &["joint `j2`", "singular", "links `b` have no <inertial>"],
    );
    // A prismatic joint moving a massless body moves nothing, whatever its rotational inertia.
    refuse(
        &GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="0"/>"#),
        &["joint `j2`", "singular"],
    );
    refuse(
        &GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-2"/>"#),
        &["link `b`", "mass"],
    );
    refuse(
        &GOOD.replace(r#"ixx="0.002" ixy="0""#, r#"ixx="-0.002" ixy="0""#),
        &["joint `j2`", "links `b`", "not positive semidefinite"],
    );
    // Beyond the end of the moving joints, a planar joint is held at its zero pose; asked to
    // be part of the arm, it is refused.
    for kind in ["planar", "floating"] {
        let text = GOOD.replace(r#"type="prismatic""#, &format!("type=\"{kind}\""));
        let held = UrdfArm::from_urdf("arm.urdf", &text).unwrap();
        assert_eq!(held.joint_names, ["j1"]);
        assert_eq!(held.tip, "a");
        assert!(
            (held.links[0].mass - 1.5).abs() < 1e-12,
            "link b is carried"
        );
        let e = UrdfArm::load("arm.urdf", &text, &Selection::tip("b"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("joint `j2`") && e.contains(&format!("`{kind}` is not supported")),
            "{e}"
        );
    }
    refuse(
        &GOOD.replace(r#"type="prismatic""#, r#"type="wobbly""#),
        &["not a valid URDF"],
    );
    refuse(
        &GOOD.replace(
            r#"<parent link="a"/><child link="b"/>"#,
            r#"<parent link="a"/><child link="c"/>"#,
        ),
        &["joint `j2`", "child link `c` does not exist"],
    );
    refuse(
        &GOOD.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#),
        &["joint `j2`", "axis"],
    );
    refuse(
        "<robot name=\"x\"><link name=\"l\"/></robot>",
        &["no moving joint"],
    );
    refuse("this is not xml", &["not a valid URDF"]);
    // A branch: a second moving joint on link `a`.
    let branch = GOOD.replace(
        "</robot>",
        r#"  <joint name="j3" type="revolute"><parent link="a"/><child link="c"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="c"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
</robot>"#,
    );
    refuse(
        &branch,
        &[
            "2 ends of moving joints",
            "choose the arm's tip among `b`, `c`",
        ],
    );
    // A cycle: no root.
    let cycle = GOOD.replace(
        r#"<parent link="base"/><child link="a"/>"#,
        r#"<parent link="b"/><child link="a"/>"#,
    );
    refuse(
        &cycle,
        &["`a`", "`b`", "not connected to the root link `base`"],
    );
}

#[test]
fn a_fixed_branch_without_moving_joints_is_merged_not_refused() {
    let text = GOOD.replace(
        "</robot>",
        r#"  <joint name="camera_mount" type="fixed"><parent link="a"/><child link="camera"/>
    <origin xyz="0.1 0 0"/></joint>
  <link name="camera"><inertial><mass value="0.25"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
</robot>"#,
    );
    let arm = UrdfArm::from_urdf("arm.urdf", &text).unwrap();
    assert!((arm.links[0].mass - 1.25).abs() < 1e-12);
    // Centre of mass of 1 kg at (0, 0, 0.2) and 0.25 kg at (0.1, 0, 0).
    assert!(err(arm.links[0].com - Vector3::new(0.02, 0.0, 0.16)) < 1e-12);
}

#[test]
fn mangled_files_never_panic() {
    // Random byte edits and truncations of a valid file: every outcome is Ok or an Err, no panic.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let bytes = GOOD.as_bytes();
    let alphabet = b"<>/=\" -.0123456789abcdefghijklmnopqrstuvwxyz";
    let (mut loaded, mut refused, mut panics) = (0, 0, 0);
    for _ in 0..2000 {
        let mut b = bytes.to_vec();
        match rng.gen_range(0..3) {
            0 => b.truncate(rng.gen_range(0..bytes.len())),
            1 => {
                for _ in 0..rng.gen_range(1..6) {
                    let i = rng.gen_range(0..b.len());
                    b[i] = alphabet[rng.gen_range(0..alphabet.len())];
                }
            }
            _ => {
                let i = rng.gen_range(0..b.len());
                let j = rng.gen_range(i..b.len());
                b.drain(i..j);
            }
        }
        let text = String::from_utf8_lossy(&b);
        // Caught, so that a panic is counted here with the edit that caused it.
        let outcome = std::panic::catch_unwind(|| match UrdfArm::from_urdf("fuzz.urdf", &text) {
            // (The chain of another joint count is refused too, naming the robot.)
            Ok(arm) => arm.chain::<2>(G).err().map(|e| (e.to_string(), None)),
            Err(e) => Some((e.to_string(), Some("fuzz.urdf"))),
        });
        match outcome {
            Err(_) => panics += 1,
            Ok(None) => loaded += 1,
            Ok(Some((message, file))) => {
                refused += 1;
                // A refusal is the CLI's one line; the loader's names the file.
                assert!(!message.contains('\n'), "{message:?}");
                assert!(file.is_none_or(|f| message.contains(f)), "{message:?}");
            }
        }
    }
    assert_eq!(panics, 0, "{panics} of 2000 edits panicked");
    // The edits reach both outcomes (else the test would prove nothing about one of them).
    assert!(
        loaded >= 50 && refused >= 500,
        "{loaded} loaded, {refused} refused"
    );
}

#[test]
fn a_bad_number_names_its_link_element_and_attribute() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/vertical-2r.urdf"
    ))
    .unwrap();
    let heavy = text.replacen("<mass value=\"", "<mass value=\"heavy\" was=\"", 1);
    let e = UrdfArm::from_urdf("arm.urdf", &heavy)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link `")
            && e.contains("<mass value=\"heavy\">")
            && e.contains("`value` is not a number"),
        "{e}"
    );
    let axis = text.replacen("<axis xyz=\"0 1 0\"", "<axis xyz=\"0 one 0\"", 1);
    let e = UrdfArm::from_urdf("arm.urdf", &axis)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint `shoulder`") && e.contains("`xyz` is not a number"),
        "{e}"
    );
}

#[test]
fn deep_files_are_errors_or_load_without_exhausting_the_stack() {
    let inertial = r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    // 50,000 nested elements: refused before the XML parser recurses into them.
    let nested = format!(
        "<robot name=\"n\"><link name=\"a\">{}{}</link></robot>",
        "<visual>".repeat(50_000),
        "</visual>".repeat(50_000)
    );
    let e = UrdfArm::from_urdf("deep.urdf", &nested)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nested deeper than"), "{e}");
    // 10,000 links fixed to one another and one moving joint: merged into one body, no recursion.
    let n = 10_000;
    let mut urdf = String::from("<robot name=\"long\">");
    for i in 0..=n {
        urdf += &format!("<link name=\"l{i}\">{inertial}</link>");
    }
    for i in 0..n - 1 {
        urdf += &format!("<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{i}\"/><child link=\"l{}\"/></joint>", i + 1);
    }
    urdf += &format!("<joint name=\"m\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{n}\"/><axis xyz=\"0 0 1\"/><limit effort=\"1\" velocity=\"1\" lower=\"-1\" upper=\"1\"/></joint></robot>", n - 1);
    let arm = UrdfArm::from_urdf("long.urdf", &urdf).unwrap();
    assert_eq!(arm.dof(), 1);
    assert_eq!(arm.tip, format!("l{n}"));
}
