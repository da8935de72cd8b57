//! `usde identify` as a command: the logs `usde run` writes (the loop's own measured encoder
//! `q`, velocity and applied torque) are read in a layout, the outputs agree with each other,
//! the identified URDF is an arm `usde dynamics` reads, and bad input is a one-line error that
//! writes nothing. (The identification's accuracy: crates/sim/tests/identify.rs against our
//! plant, tests/python/test_identify.py against MuJoCo.)

mod common;

use common::{repo, usde};

use std::fs;
use std::path::Path;

const MEASURED: &str = "q=q_meas*, dq=qd_meas*, tau=tau_applied*";

/// Runs `usde run` on the vertical 2R arm with every sample logged, into `dir`: the shipped
/// scenario with the physical sign of friction (the paper's printed sign pushes with the motion,
/// which no physical model, so no consistent identification, has) and without its disturbance.
fn logs(dir: &Path) -> std::path::PathBuf {
    let shipped = fs::read_to_string(repo().join("scenarios/gravity-2r.toml")).unwrap();
    let urdf = repo().join("models/vertical-2r.urdf");
    let start = shipped.find("[[plant.disturbance]]").unwrap();
    let end = shipped.find("[reference]").unwrap();
    let text = format!("{}{}", &shipped[..start], &shipped[end..])
        .replace("sign = \"paper\"", "sign = \"physical\"")
        .replace(
            "\"../models/vertical-2r.urdf\"",
            &format!("{:?}", urdf.display().to_string()),
        );
    fs::create_dir_all(dir).unwrap();
    let scenario = dir.join("gravity-2r.toml");
    fs::write(&scenario, text).unwrap();
    let o = usde(&[
        "run",
        scenario.to_str().unwrap(),
        "--full-csv",
        "--no-figures",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("gravity-2r")
}

#[test]
fn a_run_log_is_identified_and_every_output_agrees() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = logs(&tmp.path().join("runs"));
    let urdf = repo().join("models/vertical-2r.urdf");
    let out = tmp.path().join("id");
    let (train, held) = (runs.join("mude.csv"), runs.join("usde.csv"));
    let o = usde(&[
        "identify",
        "--arm",
        urdf.to_str().unwrap(),
        "--log",
        train.to_str().unwrap(),
        "--validate",
        held.to_str().unwrap(),
        "--columns",
        MEASURED,
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("held out"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    // The log's samples are counted as samples, the regression's rows as rows (two per sample).
    let samples = fs::read_to_string(&train).unwrap().lines().count() - 1;
    let rows = json["rows"].as_u64().unwrap() as usize;
    assert!(
        rows == 2 * samples || rows == 2 * (samples - 1),
        "{rows} rows, {samples} samples"
    );
    assert!(
        stdout.contains(&format!(
            "{} samples from 1 log ({rows} regression rows, one per sample and joint)",
            rows / 2
        )),
        "{stdout}"
    );
    let params = json["parameters"].as_array().unwrap();
    assert_eq!(params.len(), 26, "13 per joint");
    assert_eq!(json["joints"].as_array().unwrap().len(), 2);
    let rank = json["rank"].as_u64().unwrap();
    assert!((4..=26).contains(&rank), "{rank}");
    assert_eq!(json["base"].as_array().unwrap().len() as u64, rank);
    let v = &json["validation"][0];
    assert_eq!(v["held_out"], true);
    // The URDF has no friction, the plant has: identified, the model explains the held-out
    // log (another controller's run) better on every joint.
    for j in 0..2 {
        let (nom, id) = (
            v["rms_nominal"][j].as_f64().unwrap(),
            v["rms_identified"][j].as_f64().unwrap(),
        );
        assert!(
            id < 0.5 * nom,
            "joint {j}: identified {id} vs nominal {nom}"
        );
    }
    // The identified URDF is an arm, with the identified masses.
    let identified = out.join("identified.urdf");
    let d = usde(&[
        "dynamics",
        "--urdf",
        identified.to_str().unwrap(),
        "--q",
        "0.1,0.2",
    ]);
    assert!(d.status.success(), "{}", String::from_utf8_lossy(&d.stderr));
    let terms: serde_json::Value = serde_json::from_slice(&d.stdout).unwrap();
    for (b, m) in json["masses"].as_array().unwrap().iter().enumerate() {
        let written = terms["parameters"][10 * b].as_f64().unwrap();
        let reported = m["identified"].as_f64().unwrap();
        assert!(
            (written - reported).abs() <= 1e-12 * reported,
            "{written} vs {reported}"
        );
    }
    let md = fs::read_to_string(out.join("identify.md")).unwrap();
    assert!(md.contains("## Base parameters") && md.contains("held out"));
    for f in ["validation.png", "validation.svg"] {
        assert!(fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    // One loop's signals in two files, joined with `+`: the same identification.
    let text = fs::read_to_string(&train).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let pick = |names: &[&str]| -> String {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| header.iter().position(|h| h == n).unwrap())
            .collect();
        text.lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                idx.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let (a, b) = (tmp.path().join("q.csv"), tmp.path().join("tau.csv"));
    fs::write(
        &a,
        pick(&["t", "q_meas1", "q_meas2", "qd_meas1", "qd_meas2"]),
    )
    .unwrap();
    fs::write(&b, pick(&["t", "tau_applied1", "tau_applied2"])).unwrap();
    let joined = tmp.path().join("joined");
    let o = usde(&[
        "identify",
        "--arm",
        urdf.to_str().unwrap(),
        "--log",
        &format!("{}+{}", a.display(), b.display()),
        "--columns",
        MEASURED,
        "--out",
        joined.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("not held out"));
    // And on its own log.
    let own: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(joined.join("identify.json")).unwrap()).unwrap();
    let v = &own["validation"][0];
    assert_eq!(v["held_out"], false);
    for j in 0..2 {
        let (nom, id) = (
            v["rms_nominal"][j].as_f64().unwrap(),
            v["rms_identified"][j].as_f64().unwrap(),
        );
        assert!(id < nom, "joint {j}: identified {id} vs nominal {nom}");
    }
    assert_eq!(
        fs::read_to_string(joined.join("identified.urdf")).unwrap(),
        fs::read_to_string(&identified).unwrap()
    );
}

#[test]
fn bad_input_is_a_one_line_error_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = repo().join("models/vertical-2r.urdf");
    let short = tmp.path().join("short.csv");
    fs::write(
        &short,
        "t,q1,q2,dq1,dq2,tau1,tau2\n0,0,0,1,1,1,1\n0.001,0.001,0.001,1,1,1,1\n",
    )
    .unwrap();
    let still = tmp.path().join("still.csv");
    let mut rows = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..2000 {
        rows.push_str(&format!("{},0.1,0.2,0,0,1,1\n", i as f64 * 1e-3));
    }
    fs::write(&still, rows).unwrap();
    let moving = tmp.path().join("moving.csv");
    let mut rows = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..2000 {
        let t = i as f64 * 1e-3;
        let (q, dq) = (t.sin(), t.cos());
        rows.push_str(&format!("{t},{q},{q},{dq},{dq},{},{}\n", 5.0 + q, 1.0 - q));
    }
    fs::write(&moving, rows).unwrap();
    let out = tmp.path().join("out");
    let (u, s) = (urdf.to_str().unwrap(), short.to_str().unwrap());
    let with_k = |k| vec!["--arm", u, "--log", s, "--k", k];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--arm", "scara", "--log", short.to_str().unwrap()],
            "needs a URDF file",
        ),
        (
            vec!["--arm", urdf.to_str().unwrap(), "--log", "/no/such.csv"],
            "cannot read the log /no/such.csv",
        ),
        (
            vec![
                "--arm",
                urdf.to_str().unwrap(),
                "--log",
                short.to_str().unwrap(),
            ],
            "too short",
        ),
        (with_k("-1"), "k = -1"),
        (
            with_k("1e300"),
            "k = 1e300 s: the filter constant is at most 60 s",
        ),
        (
            vec![
                "--arm",
                urdf.to_str().unwrap(),
                "--log",
                still.to_str().unwrap(),
                "--columns",
                "tau=effort*",
            ],
            "effort",
        ),
        // At rest, a torque bias would be fitted as mass: refused, with a bias or without.
        (
            vec!["--arm", u, "--log", still.to_str().unwrap()],
            "the arm does not move in the logs",
        ),
        (
            vec![
                "--arm",
                u,
                "--log",
                still.to_str().unwrap(),
                "--columns",
                "tau_offset=3",
            ],
            "the arm does not move in the logs",
        ),
        // A torque scaled past what can be squared: refused naming the scale, not fitted to
        // infinities.
        (
            vec![
                "--arm",
                u,
                "--log",
                moving.to_str().unwrap(),
                "--columns",
                "tau_scale=1e300",
            ],
            "sums of squares overflow: the torque reaches 6.000e300 N m",
        ),
        (
            vec![
                "--arm",
                u,
                "--log",
                moving.to_str().unwrap(),
                "--columns",
                "tau_scale=1e160",
            ],
            "a wrong `tau_scale`?",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["identify"];
        all.extend(&args);
        all.extend(["--out", out.to_str().unwrap()]);
        let o = usde(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// identified.urdf is written into --out, away from the file it came from: a mesh given
/// relative to the old folder, or as a `package://` found by walking up from it, becomes the
/// `file://` URI of the same file, so the 3-D view and MuJoCo still find it.
#[test]
fn the_identified_urdf_keeps_its_meshes_resolvable_from_where_it_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = logs(&tmp.path().join("runs"));
    let pkg = tmp.path().join("ws").join("arm_description");
    fs::create_dir_all(pkg.join("urdf")).unwrap();
    fs::create_dir_all(pkg.join("meshes")).unwrap();
    fs::write(pkg.join("meshes/a.stl"), "solid a\nendsolid a\n").unwrap();
    fs::write(pkg.join("urdf/b.stl"), "solid b\nendsolid b\n").unwrap();
    let text = fs::read_to_string(repo().join("models/vertical-2r.urdf"))
        .unwrap()
        .replacen(
            "</link>",
            "<collision><geometry><mesh filename=\"package://arm_description/meshes/a.stl\"/></geometry></collision><visual><geometry><mesh filename=\"b.stl\"/></geometry></visual></link>",
            1,
        );
    let urdf = pkg.join("urdf/arm.urdf");
    fs::write(&urdf, text).unwrap();
    let out = tmp.path().join("elsewhere/id");
    let o = usde(&[
        "identify",
        "--arm",
        urdf.to_str().unwrap(),
        "--log",
        runs.join("mude.csv").to_str().unwrap(),
        "--columns",
        MEASURED,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = fs::read_to_string(out.join("identified.urdf")).unwrap();
    for file in [pkg.join("meshes/a.stl"), pkg.join("urdf/b.stl")] {
        let uri = format!("file://{}", file.display());
        assert!(
            written.contains(&format!("filename=\"{uri}\"")),
            "{written}"
        );
        assert_eq!(
            usde_urdf::view::resolve_mesh(&out.join("identified.urdf"), &uri),
            Some(file)
        );
    }
}
