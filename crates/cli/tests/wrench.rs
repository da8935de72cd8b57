//! `usde estimate --wrench-at LINK`: the wrench at a link (and a tool centre point) from the
//! estimator's external torque, six columns and the worst direction's singular value in
//! estimate.csv. A Panda-like arm held still while a known wrench pushes at its flange: the
//! drive's torque is `G(q) - J(q)^T F` (it holds against the push; the GMO recovers a constant
//! external torque exactly), so the columns must give `F` back, the wrench the environment
//! applies to the arm; and bad requests are named.

mod common;

use common::{refused, repo, usde};

use std::fs;

use usde_urdf::{Selection, UrdfArm};

/// A log of the Panda-like arm held still while `PUSH` acts at the flange's tool point `TCP`
/// from 1 s to 2.5 s (3 s at 1 kHz), written into `dir`; the URDF's path and the log's.
fn push_log(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let path = repo().join("models/panda-like.urdf");
    let urdf = UrdfArm::from_file_with(&path, &Selection::default()).unwrap();
    let arm = urdf
        .dyn_arm(nalgebra::Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    let n = arm.dof();
    let q = [0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7];
    let z = vec![0.0; n];
    let (mut m, mut c, mut g, mut tau) = (
        vec![0.0; n * n],
        vec![0.0; n * n],
        vec![0.0; n],
        vec![0.0; n],
    );
    arm.dynamics(&q, &z, &z, &mut m, &mut c, &mut g, &mut tau)
        .unwrap();
    let tcp = TCP;
    let mut j = vec![0.0; 6 * n];
    arm.point_jacobian(&q, &urdf.point_at(Some("flange"), tcp).unwrap(), &mut j)
        .unwrap();
    let push = PUSH;
    let external: Vec<f64> = (0..n)
        .map(|c| (0..6).map(|r| j[r * n + c] * push[r]).sum())
        .collect();
    let mut text = String::from("t");
    for k in 1..=n {
        text += &format!(",q{k}");
    }
    for k in 1..=n {
        text += &format!(",dq{k}");
    }
    for k in 1..=n {
        text += &format!(",tau{k}");
    }
    text.push('\n');
    for i in 0..3000 {
        let t = i as f64 * 1e-3;
        let on = (1.0..2.5).contains(&t);
        text += &format!("{t}");
        for v in q {
            text += &format!(",{v}");
        }
        text += &",0".repeat(n);
        for k in 0..n {
            // The drive holds the arm still against the push: G - J^T F.
            text += &format!(",{}", g[k] - if on { external[k] } else { 0.0 });
        }
        text.push('\n');
    }
    let log = dir.join("push.csv");
    fs::write(&log, text).unwrap();
    (path, log)
}

const TCP: [f64; 3] = [0.0, 0.0, 0.05];
const PUSH: [f64; 6] = [8.0, -5.0, 12.0, 0.3, 0.2, -0.4];

#[test]
fn a_known_push_at_the_flange_is_read_back_from_the_log() {
    let tmp = tempfile::tempdir().unwrap();
    let (path, log) = push_log(tmp.path());
    let push = PUSH;
    let out = tmp.path().join("out");
    let o = usde(&[
        "estimate",
        "--arm",
        path.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--estimator",
        "gmo",
        "--k",
        "0.02",
        "--wrench-at",
        "flange",
        "--tool-offset",
        "0,0,0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = fs::read_to_string(out.join("estimate.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let value = |row: usize, name: &str| rows[row][col(name)].parse::<f64>().unwrap();
    for (k, name) in ["fx", "fy", "fz", "tx", "ty", "tz"].iter().enumerate() {
        // During the push (1.5 s after it began: e^(-t/k) is gone) and after it.
        assert!(
            (value(2400, name) - push[k]).abs() < 1e-6,
            "{name}: {}",
            value(2400, name)
        );
        assert!(
            value(800, name).abs() < 1e-6 && value(2999, name).abs() < 1e-6,
            "{name}"
        );
    }
    assert!(
        value(2400, "sigma_min") > 0.01,
        "{}",
        value(2400, "sigma_min")
    );
}

#[test]
fn a_detected_contact_carries_its_wrench() {
    let tmp = tempfile::tempdir().unwrap();
    let (path, log) = push_log(tmp.path());
    let out = tmp.path().join("out");
    let o = usde(&[
        "detect",
        "--arm",
        path.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--threshold",
        "0.5",
        "--wrench-at",
        "flange",
        "--tool-offset",
        "0,0,0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("1 contacts") && stdout.contains("at `flange`: force 8.000 -5.000 12.00 N"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("detect.json")).unwrap()).unwrap();
    let contact = &json["contacts"][0];
    let wrench = &contact["wrench"];
    assert_eq!(wrench["link"], "flange");
    assert_eq!(wrench["frame"], "world");
    let at = contact["external_at"].as_f64().unwrap();
    assert!((1.0..2.5).contains(&at), "{at}");
    for k in 0..3 {
        let f = wrench["force"][k].as_f64().unwrap();
        let m = wrench["torque"][k].as_f64().unwrap();
        assert!(
            (f - PUSH[k]).abs() < 1e-6 && (m - PUSH[3 + k]).abs() < 1e-6,
            "{wrench}"
        );
    }
    let csv = fs::read_to_string(out.join("events.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let fz = row[header.iter().position(|h| *h == "fz").unwrap()]
        .parse::<f64>()
        .unwrap();
    assert!((fz - PUSH[2]).abs() < 1e-6, "{fz}");
    let md = fs::read_to_string(out.join("detect.md")).unwrap();
    assert!(md.contains("force at `flange` [N]"), "{md}");
    // Without --wrench-at, no wrench and no columns for it.
    let plain = tmp.path().join("plain");
    let o = usde(&[
        "detect",
        "--arm",
        path.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--threshold",
        "0.5",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let csv = fs::read_to_string(plain.join("events.csv")).unwrap();
    assert!(!csv.contains("fx") && csv.lines().next().unwrap().ends_with("external_at"));
    let json = fs::read_to_string(plain.join("detect.json")).unwrap();
    assert!(!json.contains("\"wrench\""));
}

#[test]
fn bad_wrench_requests_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("log.csv");
    let mut text = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..100 {
        text += &format!("{},0.1,0.2,0,0,1,1\n", i as f64 * 1e-3);
    }
    fs::write(&log, text).unwrap();
    let out = tmp.path().join("out");
    let urdf = repo().join("models/vertical-2r.urdf");
    let run = |arm: &str, extra: &[&str]| {
        let mut args = vec![
            "estimate",
            "--arm",
            arm,
            "--log",
            log.to_str().unwrap(),
            "--estimator",
            "gmo",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        usde(&args)
    };
    let u = urdf.to_str().unwrap();
    refused(
        &run(u, &["--wrench-at", "hand"]),
        &["--wrench-at: `hand` is no link of the arm", "`forearm`"],
    );
    refused(
        &run("scara", &["--wrench-at", "link_2"]),
        &["needs a URDF arm"],
    );
    refused(
        &run(u, &["--wrench-at", "forearm", "--tool-offset", "0,1"]),
        &["--tool-offset: three finite numbers"],
    );
    refused(&run(u, &["--tool-offset", "0,0,1"]), &["--wrench-at"]);
    assert!(!out.exists());
}
