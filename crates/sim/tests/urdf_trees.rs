//! Scenarios on URDF trees: `plant.tip`, `plant.root`, `plant.lock`, the same in
//! `controller_model` (or another file there), `plant.friction = "urdf"` and `${VAR}` in paths.

use usde_sim::{Kind, Scenario};

/// A 2-joint arm with a finger (`jf`) and its mimic (`jm`) on the first link; the joints have
/// `<dynamics>`.
const GRIPPER: &str = r#"<?xml version="1.0"?>
<robot name="gripper">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="1"/>
    <dynamics damping="0.4" friction="0.3"/></joint>
  <link name="a"><inertial><origin xyz="0.15 0 0"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="1"/>
    <dynamics damping="0.2" friction="0.1"/></joint>
  <link name="b"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="jf" type="prismatic"><parent link="a"/><child link="f1"/>
    <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="5" velocity="1"/></joint>
  <link name="f1"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="jm" type="prismatic"><parent link="a"/><child link="f2"/>
    <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/><mimic joint="jf"/></joint>
  <link name="f2"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
</robot>
"#;

const SCENARIO: &str = r#"
name = "tree"
description = "a 2-joint arm with a gripper"
duration = 2.0
controllers = ["usde", "mude"]

[plant]
model = "urdf"
urdf = "gripper.urdf"
tip = "b"
lock = { jf = 0.2 }
friction = "urdf"

[reference]
kind = "sine"
amplitude = [0.5, 0.5]
omega = 2.0

[gains]
k = 0.01
eta = [5.0, 5.0]
K = [10.0, 5.0]
sigma = 50.0

[execution]
mode = "continuous"
step = 1e-4
output_every = 1e-3
"#;

/// Rotor inertia on both arm joints, as Drake (and `usde identify`) write it: 0.01 x 2^2 and
/// 0.02 x 1.
const ROTORS: &str = r#"  <transmission name="t1"><joint name="j1"/><actuator name="m1">
    <drake:rotor_inertia value="0.01"/><drake:gear_ratio value="2"/></actuator></transmission>
  <transmission name="t2"><joint name="j2"/><actuator name="m2">
    <drake:rotor_inertia value="0.02"/></actuator></transmission>
</robot>
"#;

fn load(text: &str) -> Result<Scenario, String> {
    let read = |path: &str| match path {
        "gripper.urdf" | "/robots/gripper.urdf" => Ok(GRIPPER.to_string()),
        "rotors.urdf" => Ok(GRIPPER
            .replace(
                "<robot name=\"gripper\">",
                "<robot name=\"gripper\" xmlns:drake=\"http://drake.mit.edu\">",
            )
            .replace("</robot>", ROTORS)),
        "bare.urdf" => Ok(GRIPPER
            .replace(r#"<dynamics damping="0.4" friction="0.3"/>"#, "")
            .replace(r#"<dynamics damping="0.2" friction="0.1"/>"#, "")),
        other => Err(format!("no file {other}")),
    };
    // The file's friction is the plant's (`plant.friction = "urdf"`), so the controllers'
    // model takes it too (`usde identify` did not write the file).
    let text = if !text.contains("model = \"urdf\"") {
        text.to_string()
    } else if text.contains("[controller_model]\n") {
        text.replace(
            "[controller_model]\n",
            "[controller_model]\nfriction = \"use\"\n",
        )
    } else {
        format!("{text}\n[controller_model]\nfriction = \"use\"\n")
    };
    Scenario::from_toml_with("tree.toml", &text, &read).map_err(|e| e.to_string())
}

fn rms_est_err(s: &Scenario, kind: Kind) -> Vec<f64> {
    let r = s.run(kind, &|_| {}).unwrap();
    r.metrics.unwrap().rms_est_err.unwrap()
}

#[test]
fn a_tree_scenario_runs_with_the_files_friction_and_its_held_fingers() {
    let s = load(SCENARIO).unwrap();
    assert_eq!(s.joints(), 2);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    let run = |s: &Scenario| s.run(Kind::Mude, &|_| {}).unwrap();
    let d_rms = |r: &usde_sim::RunResult, j: usize| {
        let d = &r.trace.d[j];
        (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
    };
    // The plant has the file's friction ((28)-(30), physical sign). A controllers' model without
    // it (the same file, no <dynamics>) leaves all of it to the MUDE, which estimates it...
    let unknown = load(&format!(
        "{SCENARIO}\n[controller_model]\nurdf = \"bare.urdf\"\ntip = \"b\"\nlock = {{ jf = 0.2 }}\n"
    ))
    .unwrap();
    let (known, unknown) = (run(&s), run(&unknown));
    for r in [&known, &unknown] {
        let e = r.metrics.as_ref().unwrap().rms_est_err.as_ref().unwrap();
        assert!(e.iter().all(|e| e.is_finite() && *e < 0.05), "{e:?}");
    }
    // ...while the file's model knows it (damping q' + friction tanh(q'/0.01)): what is left is
    // the difference of the two friction laws at slow speed, a small part of it.
    for j in 0..2 {
        let (k, u) = (d_rms(&known, j), d_rms(&unknown, j));
        assert!(
            u > 0.1 && k < 0.25 * u,
            "joint {j}: d beyond the model {k}, friction {u}"
        );
    }
    // A plant without friction under a model that subtracts some: the scenario warns, and the
    // disturbance the MUDE sees is the friction the model expects and the plant does not have.
    let none = load(&SCENARIO.replace("friction = \"urdf\"\n", "")).unwrap();
    let w = none.warnings();
    assert!(
        w.len() == 1 && w[0].contains("plant has none") && w[0].contains("plant.friction"),
        "{w:?}"
    );
    let none = run(&none);
    for j in 0..2 {
        let f = d_rms(&none, j);
        assert!(
            f > 0.1 && (f - d_rms(&unknown, j)).abs() < 0.5 * f,
            "joint {j}: {f}"
        );
    }
}

#[test]
fn a_locked_finger_and_its_mimic_are_no_end_of_the_tree() {
    // With the finger locked (its mimic follows), `b` is the one end: no tip needed.
    assert!(load(&SCENARIO.replace("tip = \"b\"\n", "")).is_ok());
}

#[test]
fn the_controllers_model_can_hold_the_fingers_elsewhere() {
    // The controllers believe the fingers closed (0) while the plant holds them at 0.2 m: a model
    // mismatch the MUDE sees as a disturbance, so its estimate differs from the exact model's.
    let exact = load(SCENARIO).unwrap();
    let wrong = load(&format!(
        "{SCENARIO}\n[controller_model]\nlock = {{ jf = 0.0 }}\n"
    ))
    .unwrap();
    let (a, b) = (
        exact.run(Kind::Mude, &|_| {}).unwrap(),
        wrong.run(Kind::Mude, &|_| {}).unwrap(),
    );
    let diff = a.trace.estimate[0]
        .iter()
        .zip(&b.trace.estimate[0])
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff > 0.05, "{diff}");
}

#[test]
fn tree_fields_that_cannot_be_are_named() {
    let cases: [(String, &[&str]); 8] = [
        (
            SCENARIO
                .replace("tip = \"b\"\n", "")
                .replace("lock = { jf = 0.2 }\n", ""),
            &["`plant.urdf`", "choose the arm's tip among `b`, `f1`, `f2`"],
        ),
        (
            SCENARIO.replace("jf = 0.2", "jx = 0.2"),
            &["`plant.urdf`", "lock: joint `jx` does not exist"],
        ),
        (
            format!("{SCENARIO}\n[controller_model]\ntip = \"a\"\n"),
            &["`controller_model`", "[\"j1\"]", "must be the same"],
        ),
        (
            format!("{SCENARIO}\n[controller_model]\nurdf = \"missing.urdf\"\n"),
            &["`controller_model.urdf`", "cannot read missing.urdf"],
        ),
        (
            SCENARIO.replace("urdf = \"gripper.urdf\"", "urdf = \"bare.urdf\""),
            &["`plant.friction`", "no <dynamics"],
        ),
        (
            SCENARIO.replace("friction = \"urdf\"", "friction = \"file\""),
            &["`plant.friction`", "\"file\""],
        ),
        (
            SCENARIO.replace(
                "urdf = \"gripper.urdf\"",
                "urdf = \"${USDE_TEST_NOT_SET}/gripper.urdf\"",
            ),
            &["`plant.urdf`", "USDE_TEST_NOT_SET is not set"],
        ),
        (
            SCENARIO
                .replace("model = \"urdf\"", "model = \"scara\"")
                .replace("urdf = \"gripper.urdf\"\n", "")
                .replace("friction = \"urdf\"\n", ""),
            &["`plant.tip`: only applies"],
        ),
    ];
    for (text, expect) in cases {
        let e = load(&text).unwrap_err();
        for x in expect {
            assert!(e.contains(x), "{x:?} not in {e:?}");
        }
    }
    // ${VAR} is the user's folder.
    std::env::set_var("USDE_TEST_ROBOTS", "/robots");
    let s = SCENARIO.replace(
        "urdf = \"gripper.urdf\"",
        "urdf = \"${USDE_TEST_ROBOTS}/gripper.urdf\"",
    );
    assert!(load(&s).is_ok());
}

/// A URDF's rotor inertia reaches the plant and the controllers' model: a MUDE whose model has
/// it estimates the friction as closely as with none anywhere, one whose model lacks it sees
/// `I_a q''` as a disturbance too.
#[test]
fn rotor_inertia_in_the_file_is_in_the_plant_and_in_the_model() {
    let plant = SCENARIO.replace("urdf = \"gripper.urdf\"", "urdf = \"rotors.urdf\"");
    let known = load(&format!(
        "{plant}\n[controller_model]\nurdf = \"rotors.urdf\"\ntip = \"b\"\nlock = {{ jf = 0.2 }}\n"
    ))
    .unwrap();
    let unknown = load(&format!("{plant}\n[controller_model]\nurdf = \"gripper.urdf\"\ntip = \"b\"\nlock = {{ jf = 0.2 }}\n")).unwrap();
    let (k, u, none) = (
        rms_est_err(&known, Kind::Mude),
        rms_est_err(&unknown, Kind::Mude),
        rms_est_err(&load(SCENARIO).unwrap(), Kind::Mude),
    );
    for j in 0..2 {
        assert!(k[j] < 2.0 * none[j] + 1e-3, "joint {j}: {k:?} vs {none:?}");
        assert!(u[j] > 2.0 * k[j], "joint {j}: unknown {u:?}, known {k:?}");
    }
}

/// Issue 31 in a scenario: `controller_model.friction` chooses whether the controllers' model
/// takes the file's friction (`auto`, the default, leaves a published file's out and warns),
/// and a viscous friction beyond the scenario's K is capped at it with a warning naming the
/// joint, as a controller does.
#[test]
fn the_controllers_friction_is_chosen_and_capped_at_k() {
    let plain = |text: &str| {
        Scenario::from_toml_with("tree.toml", text, &|path: &str| match path {
            "gripper.urdf" => Ok(GRIPPER.to_string()),
            other => Err(format!("no file {other}")),
        })
        .map_err(|e| e.to_string())
    };
    // The default: left out, and said so.
    let auto = plain(SCENARIO).unwrap();
    let w = auto.warnings();
    assert!(
        w.iter()
            .any(|w| w.contains("left out of the controllers' model")),
        "{w:?}"
    );
    assert!(auto.friction_clamps().is_empty());
    // Taken, with K below j2's damping of 0.2 on j2: capped there, named.
    let capped = plain(&format!(
        "{}\n[controller_model]\nfriction = \"use\"\n",
        SCENARIO.replace("K = [10.0, 5.0]", "K = [10.0, 0.1]")
    ))
    .unwrap();
    let clamps = capped.friction_clamps();
    assert_eq!(clamps.len(), 1, "{clamps:?}");
    assert_eq!(
        (clamps[0].joint, clamps[0].slope, clamps[0].largest),
        (1, 0.2, 0.1)
    );
    let w = capped.warnings();
    assert!(
        w.iter()
            .any(|w| w.contains("friction of joint `j2`") && w.ends_with("capped at it")),
        "{w:?}"
    );
    // With the scenario's own K, nothing is beyond it.
    let uncapped = plain(&format!(
        "{SCENARIO}\n[controller_model]\nfriction = \"use\"\n"
    ))
    .unwrap();
    assert!(uncapped.friction_clamps().is_empty());
    let bad = plain(&format!(
        "{SCENARIO}\n[controller_model]\nfriction = \"maybe\"\n"
    ))
    .unwrap_err();
    assert!(
        bad.contains("`controller_model.friction`") && bad.contains("`maybe`"),
        "{bad}"
    );
}
