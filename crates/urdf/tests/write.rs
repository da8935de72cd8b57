//! An identified model written into its URDF reads back as that model, the rest of the file
//! untouched: bodies (held links' inertials folded into the moving body), friction in
//! `<dynamics>`, rotor inertia in Drake's `<transmission>` form.

use nalgebra::{Matrix3, Vector3};
use usde_urdf::write::{with_dynamics, Dynamics};
use usde_urdf::{Selection, UrdfArm};

fn model(name: &str) -> (String, UrdfArm) {
    let path = format!("{}/../../models/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let arm = UrdfArm::load(&path, &text, &Selection::default()).unwrap();
    (text, arm)
}

#[test]
fn a_written_model_reads_back() {
    for name in ["panda-like", "puma560", "scara", "vertical-2r"] {
        let (text, arm) = model(name);
        let n = arm.dof();
        let links: Vec<_> = arm
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mut l = *l;
                l.mass *= 1.1 + 0.01 * i as f64;
                l.com += Vector3::new(0.01, -0.02, 0.003 * i as f64);
                l.inertia = l.inertia * 0.9 + Matrix3::identity() * 1e-4;
                l
            })
            .collect();
        let damping: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
        let friction: Vec<f64> = (0..n).map(|i| 0.25 * i as f64).collect();
        let rotor: Vec<f64> = (0..n)
            .map(|i| if i == 1 { 0.0 } else { 0.01 * (i + 1) as f64 })
            .collect();
        let model = Dynamics {
            links: &links,
            damping: &damping,
            friction: &friction,
            rotor_inertia: &rotor,
        };
        let written = with_dynamics(&text, &arm, &model).unwrap();
        let back = UrdfArm::load("written", &written, &Selection::default()).unwrap();
        assert_eq!(back.joint_names, arm.joint_names, "{name}");
        for (a, b) in back.links.iter().zip(&links) {
            assert!((a.mass - b.mass).abs() < 1e-12 * b.mass, "{name}: mass");
            assert!((a.com - b.com).amax() < 1e-12, "{name}: centre of mass");
            assert!((a.inertia - b.inertia).amax() < 1e-12, "{name}: inertia");
            assert_eq!((a.kind, a.origin, a.axis), (b.kind, b.origin, b.axis));
        }
        assert_eq!(back.damping, damping);
        assert_eq!(back.friction, friction);
        assert_eq!(back.rotor_inertia, rotor);
        // (The Puma's link_3 breaks the triangle inequality in the file, and still does.)
        assert_eq!(
            back.warnings.len(),
            arm.warnings.len(),
            "{name}: {:?}",
            back.warnings
        );
        // Written again from what it wrote: the same file (no second transmission, namespace).
        let again = with_dynamics(&written, &back, &model).unwrap();
        assert_eq!(again, written, "{name}");
        assert_eq!(written.matches("xmlns:drake").count(), 1);
        // Outside the arm's inertials, dynamics and transmissions, nothing changed.
        for keep in ["<visual", "<collision", "<limit", "<axis"] {
            assert_eq!(
                text.matches(keep).count(),
                written.matches(keep).count(),
                "{name}: {keep}"
            );
        }
    }
}

/// `text` (read as `arm`) written with the first joint's rotor inertia `first`, nothing else
/// changed.
fn with_rotor_inertia(text: &str, arm: &UrdfArm, first: f64) -> String {
    let model = Dynamics {
        links: &arm.links,
        damping: &[0.0, 0.0],
        friction: &[0.0, 0.0],
        rotor_inertia: &[first, 0.0],
    };
    with_dynamics(text, arm, &model).unwrap()
}

#[test]
fn an_existing_drake_transmission_keeps_its_gear_ratio() {
    let (text, arm) = model("scara");
    let joint = &arm.joint_names[0];
    let with = text.replace(
        "</robot>",
        &format!(
            "  <transmission name=\"t\">\n    <joint name=\"{joint}\"/>\n    <actuator name=\"m\">\n      <drake:rotor_inertia value=\"1e-4\"/>\n      <drake:gear_ratio value=\"10\"/>\n    </actuator>\n  </transmission>\n</robot>"
        ),
    )
    .replace("<robot ", "<robot xmlns:drake=\"http://drake.mit.edu\" ");
    let arm = UrdfArm::load("t", &with, &Selection::default()).unwrap();
    assert!((arm.rotor_inertia[0] - 1e-2).abs() < 1e-15, "1e-4 x 10^2");
    let written = with_rotor_inertia(&with, &arm, 0.05);
    assert!(
        written.contains("<drake:rotor_inertia value=\"0.0005\"/>"),
        "{written}"
    );
    assert!(written.contains("<drake:gear_ratio value=\"10\"/>"));
    let back = UrdfArm::load("t", &written, &Selection::default()).unwrap();
    assert!((back.rotor_inertia[0] - 0.05).abs() < 1e-15);
}

/// A ROS `SimpleTransmission` (the iiwa_stack and franka_description form) is the joint's
/// transmission: the rotor inertia goes into it, not into a second one, and everything else in
/// it stays.
#[test]
fn a_ros_transmission_takes_the_rotor_inertia_instead_of_a_second_one() {
    let (text, arm) = model("scara");
    let (j0, j1) = (&arm.joint_names[0], &arm.joint_names[1]);
    let ros = |joint: &str| {
        format!(
            "  <transmission name=\"{joint}_tran\">\n    <type>transmission_interface/SimpleTransmission</type>\n    <joint name=\"{joint}\">\n      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>\n    </joint>\n    <actuator name=\"{joint}_motor\">\n      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>\n      <mechanicalReduction>100</mechanicalReduction>\n    </actuator>\n  </transmission>\n"
        )
    };
    let with = text.replace("</robot>", &format!("{}{}</robot>", ros(j0), ros(j1)));
    let arm = UrdfArm::load("t", &with, &Selection::default()).unwrap();
    assert_eq!(
        arm.rotor_inertia,
        [0.0, 0.0],
        "no Drake tag: no rotor inertia"
    );
    let written = with_rotor_inertia(&with, &arm, 0.05);
    assert_eq!(written.matches("<transmission").count(), 2, "{written}");
    assert_eq!(
        written.matches("drake:rotor_inertia").count(),
        1,
        "{written}"
    );
    // The first joint's transmission holds it (Drake reads no mechanicalReduction: ratio 1)...
    let first = &written[written.find(&format!("{j0}_tran")).unwrap()..];
    let first = &first[..first.find("</transmission>").unwrap()];
    assert!(
        first.contains("<drake:rotor_inertia value=\"0.05\"/>"),
        "{first}"
    );
    assert!(first.contains("<mechanicalReduction>100</mechanicalReduction>"));
    assert_eq!(first.matches("hardwareInterface>").count(), 4);
    // ...and the second, with none to add, is left as it was.
    assert!(written.contains(&ros(j1)), "{written}");
    let back = UrdfArm::load("t", &written, &Selection::default()).unwrap();
    assert_eq!(back.rotor_inertia, [0.05, 0.0]);
    assert_eq!(with_rotor_inertia(&written, &back, 0.05), written);
}

/// The writer finds elements as XML reads them: names with entities (`&amp;`, `&quot;`,
/// `&lt;`), single quotes and spaces around `=` are the arm's names, and text that only looks
/// like an element (in a comment, in CDATA) is left alone. The file reads back as the model,
/// and everything the writer does not own stays byte for byte.
#[test]
fn names_are_read_as_xml_reads_them_and_look_alikes_are_left_alone() {
    let (text, _) = model("vertical-2r");
    let odd = text
        .replace("name=\"upper_arm\"", "name = 'upper&amp;arm'")
        .replace("link=\"upper_arm\"", "link=\"upper&amp;arm\"")
        .replace("name=\"shoulder\"", "name=\"sh&quot;oulder &lt;1&gt;\"")
        .replace("name=\"forearm\"", "name\n      =\t\"forearm\"")
        .replace(
            "<robot name=\"vertical-2r\">",
            "<robot name=\"vertical-2r\">\n  <!-- <link name=\"forearm\"><inertial/></link> -->\n  \
             <gazebo><![CDATA[<joint name=\"elbow\"><dynamics damping=\"9\"/></joint>]]></gazebo>",
        );
    let arm = UrdfArm::load("odd", &odd, &Selection::default()).unwrap();
    assert_eq!(arm.joint_names[0], "sh\"oulder <1>");
    assert!(arm.body_links[0].contains(&"upper&arm".to_string()));
    let n = arm.dof();
    let links: Vec<_> = arm
        .links
        .iter()
        .map(|l| {
            let mut l = *l;
            l.mass *= 1.2;
            l
        })
        .collect();
    let (damping, friction, rotor) = (vec![0.3; n], vec![0.2; n], vec![0.01; n]);
    let model = Dynamics {
        links: &links,
        damping: &damping,
        friction: &friction,
        rotor_inertia: &rotor,
    };
    let written = with_dynamics(&odd, &arm, &model).unwrap();
    let back = UrdfArm::load("written", &written, &Selection::default()).unwrap();
    assert_eq!(back.joint_names, arm.joint_names);
    for (a, b) in back.links.iter().zip(&links) {
        assert!((a.mass - b.mass).abs() < 1e-12 * b.mass);
    }
    assert_eq!((&back.damping, &back.friction), (&damping, &friction));
    assert_eq!(back.rotor_inertia, rotor);
    // The look-alikes and the odd spellings are as they were.
    for keep in [
        "<!-- <link name=\"forearm\"><inertial/></link> -->",
        "<![CDATA[<joint name=\"elbow\"><dynamics damping=\"9\"/></joint>]]>",
        "name = 'upper&amp;arm'",
        "name\n      =\t\"forearm\"",
    ] {
        assert!(written.contains(keep), "{keep}: {written}");
    }
    // A new transmission names its joint escaped, and reads back as that joint's.
    assert!(
        written.contains("<joint name=\"sh&quot;oulder &lt;1&gt;\"/>"),
        "{written}"
    );
    assert_eq!(with_dynamics(&written, &back, &model).unwrap(), written);
}
