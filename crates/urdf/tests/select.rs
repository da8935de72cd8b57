//! Choosing the arm in a tree: the root-to-tip path's joints move, every other joint is held (at
//! 0, at its lock, or following its mimic master) and its links are carried as rigid bodies. Each
//! held result is checked against the same robot written with fixed joints at the held pose.

use nalgebra::Vector3;
use usde_core::model::RobotModel;
use usde_core::Vector;
use usde_urdf::{Selection, UrdfArm};

const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

fn inertial(mass: f64, i: f64) -> String {
    format!(
        r#"<inertial><origin xyz="0.05 0.02 0.1"/><mass value="{mass}"/>
      <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>"#
    )
}

/// base -j1-> a -j2-> b, and on `a` a gripper: finger joint `jf` (prismatic along y) carrying
/// `f1`, and `jm` (mimic of `jf`: `-2 q + 0.01`) carrying `f2`. `{JF}` and `{JM}` are the two
/// finger joints' tags, so that a test can write them as fixed joints instead.
fn gripper(jf: &str, jm: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="gripper">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="40" velocity="1"/>
    <dynamics damping="0.5" friction="0.2"/></joint>
  <link name="a">{a}</link>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="20" velocity="1"/></joint>
  <link name="b">{b}</link>
  {jf}
  <link name="f1">{f}</link>
  {jm}
  <link name="f2">{f}</link>
</robot>
"#,
        a = inertial(2.0, 0.02),
        b = inertial(1.0, 0.01),
        f = inertial(0.1, 0.001),
    )
}

const JF: &str = r#"<joint name="jf" type="prismatic"><parent link="a"/><child link="f1"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="5" velocity="1"/></joint>"#;
const JM: &str = r#"<joint name="jm" type="prismatic"><parent link="a"/><child link="f2"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="-0.1" upper="0.1" effort="5" velocity="1"/>
    <mimic joint="jf" multiplier="-2" offset="0.01"/></joint>"#;

/// The finger joints as fixed joints at `jf = y1`, `jm = y2`.
fn fixed_fingers(y1: f64, y2: f64) -> String {
    gripper(
        &format!(
            r#"<joint name="jf" type="fixed"><parent link="a"/><child link="f1"/><origin xyz="0.1 {y1} 0"/></joint>"#
        ),
        &format!(
            r#"<joint name="jm" type="fixed"><parent link="a"/><child link="f2"/><origin xyz="0.1 {y2} 0"/></joint>"#
        ),
    )
}

fn load(text: &str, sel: &Selection) -> Result<UrdfArm, String> {
    UrdfArm::load("gripper.urdf", text, sel).map_err(|e| e.to_string())
}

/// The arm's dynamics agree with another's (M, C, g at a few states), to rounding.
fn same_dynamics(a: &UrdfArm, b: &UrdfArm) {
    assert_eq!(a.joint_names, b.joint_names);
    let (a, b) = (a.chain::<2>(G).unwrap(), b.chain::<2>(G).unwrap());
    for (q, qd) in [([0.3, -0.7], [1.0, 0.5]), ([2.0, 1.1], [-0.4, 2.0])] {
        let (q, qd) = (Vector::<2>::from(q), Vector::<2>::from(qd));
        let d = (a.mass_matrix(&q) - b.mass_matrix(&q)).abs().max()
            + (a.coriolis_matrix(&q, &qd) - b.coriolis_matrix(&q, &qd))
                .abs()
                .max()
            + (a.gravity(&q) - b.gravity(&q)).abs().max();
        assert!(d < 1e-12, "differ by {d}");
    }
}

#[test]
fn a_tree_without_a_tip_lists_its_ends() {
    let e = load(&gripper(JF, JM), &Selection::default()).unwrap_err();
    assert!(
        e.contains("3 ends of moving joints") && e.contains("`b`, `f1`, `f2`"),
        "{e}"
    );
}

#[test]
fn fingers_off_the_chain_are_held_and_carried() {
    let arm = load(&gripper(JF, JM), &Selection::tip("b")).unwrap();
    assert_eq!(arm.joint_names, ["j1", "j2"]);
    assert_eq!((arm.root.as_str(), arm.tip.as_str()), ("base", "b"));
    // jf at 0, and its mimic at -2 * 0 + 0.01.
    assert_eq!(
        arm.held,
        [("jf".to_string(), 0.0), ("jm".to_string(), 0.01)]
    );
    assert!(
        (arm.links[0].mass - 2.2).abs() < 1e-12,
        "the fingers ride on `a`"
    );
    same_dynamics(
        &arm,
        &load(&fixed_fingers(0.0, 0.01), &Selection::default()).unwrap(),
    );
    // Limits and joint friction come from the file.
    assert_eq!(arm.effort_limits, [Some(40.0), Some(20.0)]);
    assert_eq!(
        (arm.damping.as_slice(), arm.friction.as_slice()),
        (&[0.5, 0.0][..], &[0.2, 0.0][..])
    );
}

#[test]
fn a_locked_master_moves_its_mimic() {
    let sel = Selection {
        tip: Some("b".into()),
        lock: vec![("jf".into(), 0.04)],
        ..Selection::default()
    };
    let arm = load(&gripper(JF, JM), &sel).unwrap();
    let mimic = -2.0 * 0.04 + 0.01;
    assert_eq!(arm.held[1], ("jm".to_string(), mimic));
    same_dynamics(
        &arm,
        &load(&fixed_fingers(0.04, mimic), &Selection::default()).unwrap(),
    );
    // Wrong on purpose: the mimic left at its offset gives other dynamics.
    let wrong = load(&fixed_fingers(0.04, 0.01), &Selection::default()).unwrap();
    let (a, w) = (arm.chain::<2>(G).unwrap(), wrong.chain::<2>(G).unwrap());
    let q = Vector::<2>::new(0.3, 0.2);
    assert!((a.mass_matrix(&q) - w.mass_matrix(&q)).abs().max() > 1e-5);
}

#[test]
fn a_lock_on_the_path_holds_that_joint_and_a_root_starts_the_arm_lower() {
    // j2 locked at 0.4: a one-joint arm whose body is a + b rigidly, b turned by 0.4.
    let sel = Selection {
        tip: Some("b".into()),
        lock: vec![("j2".into(), 0.4)],
        ..Selection::default()
    };
    let arm = load(&gripper(JF, JM), &sel).unwrap();
    assert_eq!(arm.joint_names, ["j1"]);
    assert!((arm.links[0].mass - 3.2).abs() < 1e-12);
    // Root `a`: j1 is held at 0.5, so j2's frame in the base is turned by 0.5 about z.
    let sel = Selection {
        root: Some("a".into()),
        tip: Some("b".into()),
        lock: vec![("j1".into(), 0.5)],
    };
    let arm = load(&gripper(JF, JM), &sel).unwrap();
    assert_eq!(arm.joint_names, ["j2"]);
    let at = arm.links[0].origin.translation.vector;
    let expect = Vector3::new(0.3 * 0.5f64.cos(), 0.3 * 0.5f64.sin(), 0.1);
    assert!((at - expect).norm() < 1e-12, "{at}");
}

#[test]
fn selections_that_cannot_be_are_errors_naming_the_joint_or_link() {
    let text = gripper(JF, JM);
    let cases: [(Selection, &[&str]); 9] = [
        (
            Selection::tip("f1"),
            &["joint `jm` mimics joint `jf`, an arm joint", "coupled"],
        ),
        (
            Selection::tip("nowhere"),
            &["tip link `nowhere` does not exist; the links are `a`, `b`, `base`, `f1`, `f2`"],
        ),
        (
            Selection::tip("base"),
            &["root and tip are the same link `base`"],
        ),
        (
            Selection {
                root: Some("b".into()),
                tip: Some("f1".into()),
                ..Selection::default()
            },
            &["tip link `f1` does not hang below root link `b`"],
        ),
        (
            Selection {
                root: Some("b".into()),
                ..Selection::default()
            },
            &["no moving joint below root link `b`"],
        ),
        (
            Selection {
                tip: Some("b".into()),
                lock: vec![("jx".into(), 0.0)],
                ..Selection::default()
            },
            &["lock: joint `jx` does not exist"],
        ),
        (
            Selection {
                tip: Some("b".into()),
                lock: vec![("jm".into(), 0.0)],
                ..Selection::default()
            },
            &["lock: joint `jm` mimics joint `jf`"],
        ),
        (
            Selection {
                tip: Some("b".into()),
                lock: vec![("jf".into(), 0.01), ("jf".into(), 0.02)],
                ..Selection::default()
            },
            &["joint `jf` is locked twice"],
        ),
        (
            Selection {
                tip: Some("b".into()),
                lock: vec![("jf".into(), f64::NAN)],
                ..Selection::default()
            },
            &["joint `jf`: the value must be finite"],
        ),
    ];
    for (sel, expect) in cases {
        let e = load(&text, &sel).unwrap_err();
        assert!(e.starts_with("gripper.urdf: ") && !e.contains('\n'), "{e}");
        for x in expect {
            assert!(e.contains(x), "{x:?} not in {e:?}");
        }
    }
    let cycle = gripper(
        &JF.replace("</joint>", r#"<mimic joint="jm"/></joint>"#),
        JM,
    );
    let e = load(&cycle, &Selection::tip("b")).unwrap_err();
    assert!(e.contains("mimic masters form a cycle"), "{e}");
    // A mimic of a joint the file does not have (some generated files name joints without
    // their prefix) is an independent joint, with a warning; it can then be locked.
    let orphan = gripper(JF, &JM.replace(r#"joint="jf""#, r#"joint="ghost""#));
    let sel = Selection {
        tip: Some("b".into()),
        lock: vec![("jm".into(), 0.03)],
        ..Selection::default()
    };
    let arm = load(&orphan, &sel).unwrap();
    assert_eq!(arm.held[1], ("jm".to_string(), 0.03));
    assert_eq!(
        arm.warnings,
        ["joint `jm` mimics joint `ghost`, which does not exist; it is taken as an independent joint"]
    );
    // A lock outside the joint's limits loads, with a warning; strict refuses it.
    let sel = Selection {
        tip: Some("b".into()),
        lock: vec![("jf".into(), 0.5)],
        ..Selection::default()
    };
    let arm = load(&text, &sel).unwrap();
    assert_eq!(
        arm.warnings,
        ["joint `jf`: locked at 0.5, outside its limits [0, 0.04]"]
    );
    let e = arm.strict().unwrap_err().to_string();
    assert!(
        e.contains("outside its limits") && e.contains("strict"),
        "{e}"
    );
}

#[test]
fn inertia_rules_are_those_of_the_mature_libraries() {
    let text = gripper(JF, JM);
    // A massless moving link that keeps a rotational inertia (the classic Puma 560 link 1).
    let puma = text.replacen(&inertial(2.0, 0.02), &inertial(0.0, 0.35), 1);
    let arm = load(&puma, &Selection::tip("b")).unwrap();
    assert!(arm.links[0].mass > 0.0 && arm.warnings.is_empty());
    // A dummy frame with zero inertia fixed to a link merges into a valid body.
    let dummy = text.replace(
        "</robot>",
        r#"<joint name="tool" type="fixed"><parent link="b"/><child link="tcp"/><origin xyz="0 0 0.2"/></joint>
  <link name="tcp"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
</robot>"#,
    );
    assert!(load(&dummy, &Selection::tip("b"))
        .unwrap()
        .warnings
        .is_empty());
    // Principal moments 0.01, 0.01, 0.05: no mass distribution has them. A warning naming the
    // link; an error when strict.
    let odd = text.replacen(
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05""#,
        1,
    );
    let arm = load(&odd, &Selection::tip("b")).unwrap();
    assert_eq!(arm.warnings.len(), 1, "{:?}", arm.warnings);
    assert!(
        arm.warnings[0].starts_with("link `b`: inertia breaks the triangle inequality"),
        "{:?}",
        arm.warnings
    );
    assert!(arm.strict().is_err());
}
