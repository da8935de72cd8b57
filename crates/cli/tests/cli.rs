//! The `usde` binary end to end: outputs, their schema, and clear one-line errors on bad input
//! with nothing half-written.

mod common;

use common::{refused, repo, run, run_shipped, scenario_copy, usde};

use std::fs;
use std::path::{Path, PathBuf};

fn scenario_text(name: &str) -> String {
    fs::read_to_string(repo().join("scenarios").join(name)).unwrap()
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn reproduce_writes_every_output_with_the_stable_schema() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = usde(&["reproduce", "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The first command anyone runs warns about nothing it ships (issue 18, point 9).
    assert!(!err.contains("warning"), "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for (scenario, joints) in [
        ("paper-sim", 2),
        ("paper-exp-sine", 2),
        ("paper-exp-step", 2),
        ("gravity-2r", 2),
        ("gravity-puma560", 6),
        ("gravity-panda", 7),
        ("gravity-panda-payload", 7),
        ("saturation-step", 2),
    ] {
        let controllers = &json["scenarios"][scenario]["controllers"];
        for c in ["pd", "ndo", "usde", "mude", "gmo"] {
            let m = &controllers[c];
            assert_eq!(
                m["rmse_e"].as_array().unwrap().len(),
                joints,
                "{scenario}/{c}"
            );
            assert_eq!(m["max_abs_e_late"].as_array().unwrap().len(), joints);
            if c == "pd" {
                assert!(m["rms_est_err"].is_null());
            } else {
                assert_eq!(m["rms_est_err"].as_array().unwrap().len(), joints);
            }
            let csv = fs::read_to_string(out.join(scenario).join(format!("{c}.csv"))).unwrap();
            assert!(csv.starts_with("t,q1,q2,"), "{scenario}/{c}.csv");
            let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
            let mut expected = vec!["t".to_string()];
            for group in [
                "q",
                "dq",
                "q_d",
                "tau",
                "estimate",
                "eps",
                "d",
                "h",
                "dq_d",
                "ddq_d",
                "q_meas",
                "qd_meas",
                "tau_applied",
            ] {
                expected.extend((1..=joints).map(|j| format!("{group}{j}")));
            }
            assert_eq!(header, expected, "{scenario}/{c}.csv");
        }
        for fig in [
            "fig4-disturbance",
            "fig5-lumped-estimate",
            "fig6-disturbance-estimate",
            "fig7-tracking",
            "fig8-tracking-error",
        ] {
            let png = fs::read(out.join(scenario).join(format!("{fig}.png"))).unwrap();
            assert_eq!(&png[1..4], b"PNG", "{scenario}/{fig}.png");
            let svg = fs::read_to_string(out.join(scenario).join(format!("{fig}.svg"))).unwrap();
            assert!(
                svg.contains("<text") && svg.contains("t [s]"),
                "{fig}.svg has no labels"
            );
        }
    }
    let md = fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(md.contains("## paper-sim") && md.contains("| USDE |"));
    // The default CSVs have a row every 20 ms (10 s of paper-exp-sine: 501 rows), so that the
    // whole reproduction stays under 55 MB (about 40 MB with the measured-signal columns, and
    // the HTML pages, at most 10 MB of it: about 9.0 MB).
    let rows = fs::read_to_string(out.join("paper-exp-sine/usde.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 501);
    let bytes: u64 = files(&out)
        .iter()
        .map(|p| fs::metadata(p).unwrap().len())
        .sum();
    assert!(bytes <= 55_000_000, "reproduce wrote {bytes} bytes");
    let pages: u64 = files(&out)
        .iter()
        .filter(|p| p.ends_with("index.html"))
        .map(|p| fs::metadata(p).unwrap().len())
        .sum();
    assert!(
        (100_000..=10_000_000).contains(&pages),
        "the pages are {pages} bytes"
    );
    // No staging folder is left behind.
    assert!(files(&out)
        .iter()
        .all(|p| !p.to_string_lossy().contains(".usde-staging")));
}

#[test]
fn csv_every_keeps_rows_of_the_full_csv_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("short.toml");
    fs::write(
        &file,
        scenario_text("paper-exp-sine.toml").replace("duration = 10.0", "duration = 1.5"),
    )
    .unwrap();
    let csv = |flags: &[&str]| -> Vec<String> {
        let out = tmp.path().join(flags.join("_"));
        let mut args = vec![
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(flags);
        let o = usde(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        fs::read_to_string(out.join("paper-exp-sine/mude.csv"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    // 1.25 ms samples: 1201 rows in full, every 8th at 10 ms, every 16th by default (20 ms).
    let full = csv(&["--full-csv"]);
    let every = csv(&["--csv-every", "0.01"]);
    let default = csv(&[]);
    assert_eq!((full.len(), every.len(), default.len()), (1202, 152, 77));
    for (rows, step) in [(&every, 8), (&default, 16)] {
        assert_eq!(rows[0], full[0]);
        for (k, row) in rows[1..].iter().enumerate() {
            assert_eq!(row, &full[1 + k * step], "row {k}");
        }
    }
    // A period that is not a positive time is refused by name.
    for bad in ["0", "-1", "nan", "x"] {
        let o = usde(&[
            "run",
            file.to_str().unwrap(),
            "--csv-every",
            bad,
            "--out",
            tmp.path().join("bad").to_str().unwrap(),
        ]);
        refused(&o, &["--csv-every"]);
    }
    assert!(!tmp.path().join("bad").exists());
}

#[test]
fn the_same_scenario_gives_identical_files_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("short.toml");
    let text = scenario_text("paper-exp-sine.toml")
        .replace("duration = 10.0", "duration = 1.5")
        .replace("seed = 1", "seed = 5\nnoise_std = 1e-4");
    fs::write(&file, text).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for out in [&a, &b] {
        let o = run(file.to_str().unwrap(), out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for name in [
        "paper-exp-sine/usde.csv",
        "paper-exp-sine/ndo.csv",
        "metrics.json",
    ] {
        assert_eq!(
            fs::read(a.join(name)).unwrap(),
            fs::read(b.join(name)).unwrap(),
            "{name}"
        );
    }
}

/// Runs `usde run` on a scenario edited by `edit`, expects a one-line error containing every
/// string in `expect`, and no file written.
fn refuse(edit: impl Fn(String) -> String, expect: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.toml");
    fs::write(&file, edit(scenario_text("paper-exp-step.toml"))).unwrap();
    let out = tmp.path().join("out");
    let o = run(file.to_str().unwrap(), &out, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    for e in expect {
        assert!(lines[0].contains(e), "{e:?} not in {stderr}");
    }
    assert!(files(&out).is_empty(), "files left: {:?}", files(&out));
}

#[test]
fn a_missing_field_is_named() {
    refuse(
        |s| s.replace("duration = 10.0\n", ""),
        &["bad.toml", "missing field `duration`"],
    );
}

/// A reference whose acceleration overflows names the field that made it (it was "the estimate
/// or the torque is not finite" at the first tick).
#[test]
fn a_reference_too_fast_to_be_a_number_names_its_field() {
    refuse(
        |s| {
            s.replace(
                "kind = \"step\"\ntarget = [1.0, 1.0]\nstart = 0.5\nsmoothing = 0.1",
                "kind = \"sine\"\namplitude = [1.0, 1.0]\nomega = 1e200",
            )
        },
        &["`reference.omega`", "1e200 is too large", "acceleration"],
    );
    refuse(
        |s| s.replace("smoothing = 0.1", "smoothing = 1e-200"),
        &[
            "`reference.smoothing`",
            "1e-200 is too small",
            "acceleration",
        ],
    );
}

/// Every gain has its default (issue 31): a scenario without `[gains]` runs with k = 0.02 s,
/// eta = 1, sigma = 50 and K the default bandwidth times each M_ii(0), and records them.
#[test]
fn a_scenario_without_gains_takes_the_defaults() {
    let tmp = tempfile::tempdir().unwrap();
    let text = scenario_text("paper-exp-step.toml");
    let start = text.find("[gains]").unwrap();
    let end = start + text[start..].find("\n[").unwrap() + 1;
    let edited =
        format!("{}{}", &text[..start], &text[end..]).replace("duration = 10.0", "duration = 2.0");
    let file = tmp.path().join("defaults.toml");
    fs::write(&file, edited).unwrap();
    let out = tmp.path().join("out");
    let o = run(file.to_str().unwrap(), &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let metrics: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("metrics.json")).unwrap()).unwrap();
    let p = &metrics["scenarios"]["paper-exp-step"]["parameters"];
    assert_eq!(p["filter_constant_s"], 0.02, "{p}");
    assert_eq!(p["sigma_per_s"], 50.0, "{p}");
    assert_eq!(p["eta_per_s"], serde_json::json!([1.0, 1.0]), "{p}");
    // The SCARA's M at the zero pose (Table I), times the 40 rad/s bandwidth.
    use usde_core::model::RobotModel;
    let m = usde_core::model::Scara::<f64>::paper().mass_matrix(&usde_core::Vector::<2>::zeros());
    let want = [40.0 * m[(0, 0)], 40.0 * m[(1, 1)]];
    let k = p["feedback_gain"].as_array().unwrap();
    for (got, want) in k.iter().zip(want) {
        assert_eq!(got.as_f64().unwrap(), want, "{p}");
    }
}

#[test]
fn a_non_positive_filter_constant_is_named() {
    refuse(
        |s| s.replace("k = 0.3", "k = 0.0"),
        &["`gains.k`", "must be positive, got 0"],
    );
    refuse(|s| s.replace("k = 0.3", "k = -1"), &["`gains.k`", "got -1"]);
}

#[test]
fn nan_is_named() {
    refuse(
        |s| s.replace("k = 0.3", "k = nan"),
        &["`gains.k`", "finite"],
    );
    refuse(
        |s| s.replace("psi = [0.0676, 0.088]", "psi = [0.0676, nan]"),
        &["plant.friction.psi[1]"],
    );
}

#[test]
fn an_unknown_controller_is_named() {
    refuse(
        |s| s.replace("\"gmo\"]", "\"lqr\"]"),
        &["controllers", "unknown variant `lqr`"],
    );
}

#[test]
fn wrong_lengths_unknown_fields_and_bad_syntax_are_named() {
    refuse(
        |s| s.replace("zeta = [0.541, 0.876]", "zeta = [0.541]"),
        &["plant.friction.zeta", "needs 2"],
    );
    refuse(
        |s| s.replace("sigma = 50.0", "sigma = 50.0\nsigma2 = 1.0"),
        &["gains", "unknown field `sigma2`"],
    );
    refuse(|s| s.replace("[gains]", "[gains"), &["bad.toml", "line"]);
    refuse(
        |s| s.replace("period = 1.25e-3", "period = 0"),
        &["execution.period"],
    );
}

#[test]
fn an_unwritable_out_and_a_missing_file_are_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("a-file");
    fs::write(&blocker, "x").unwrap();
    let out = blocker.join("out");
    let o = usde(&["reproduce", "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.starts_with("error: --out") && stderr.lines().count() == 1,
        "{stderr}"
    );
    let o = usde(&[
        "run",
        "/nonexistent/x.toml",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    refused(&o, &["/nonexistent/x.toml"]);
    // A bad flag: clap's usage error, non-zero.
    assert!(!usde(&["reproduce", "--out"]).status.success());
    assert!(!usde(&["fly"]).status.success());
}

#[test]
fn every_shipped_scenario_loads_and_the_extra_ones_run_together() {
    let dir = repo().join("scenarios");
    let mut extra = Vec::new();
    for entry in fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        // The paper and gravity scenarios run in the reproduce test.
        let in_reproduce = name.starts_with("paper-exp")
            || name.starts_with("gravity-")
            || name == "paper-sim.toml";
        if name.ends_with(".toml") && !in_reproduce {
            extra.push(path.to_string_lossy().to_string());
        }
    }
    assert!(extra.len() >= 4, "{extra:?}");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["run"];
    args.extend(extra.iter().map(|s| s.as_str()));
    args.extend(["--out", out.to_str().unwrap()]);
    let o = usde(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["scenarios"].as_object().unwrap().len(), extra.len());
    // The same file twice: the names collide, and that is an error naming both.
    let p = &extra[0];
    let o = usde(&["run", p, p, "--out", out.to_str().unwrap()]);
    refused(&o, &["names must differ"]);
}

#[test]
fn dynamics_prints_the_terms_and_refuses_bad_input_in_one_line() {
    let urdf = repo().join("models/puma560.urdf");
    let u = urdf.to_str().unwrap();
    let o = usde(&[
        "dynamics",
        "--urdf",
        u,
        "--q",
        "0,0.5,-0.3,0,0.2,0",
        "--qd",
        "0.1,-1,0,0,0,0.3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["M", "C", "Mdot"] {
        let rows = json[key].as_array().unwrap();
        assert_eq!(rows.len(), 6);
        assert!(rows.iter().all(|r| r.as_array().unwrap().len() == 6));
    }
    assert_eq!(json["g"].as_array().unwrap().len(), 6);
    // tau at zero acceleration is C q' + g.
    let tau: Vec<f64> = serde_json::from_value(json["tau"].clone()).unwrap();
    let g: Vec<f64> = serde_json::from_value(json["g"].clone()).unwrap();
    let c: Vec<Vec<f64>> = serde_json::from_value(json["C"].clone()).unwrap();
    let qd = [0.1, -1.0, 0.0, 0.0, 0.0, 0.3];
    for i in 0..6 {
        let cq: f64 = (0..6).map(|j| c[i][j] * qd[j]).sum();
        assert!((tau[i] - cq - g[i]).abs() < 1e-12, "row {i}");
    }
    let bad = |args: &[&str], expect: &str| {
        let o = usde(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "accepted {args:?}");
        assert!(
            !stderr.contains("panicked") && stderr.lines().count() == 1,
            "{stderr}"
        );
        assert!(stderr.contains(expect), "{expect:?} not in {stderr}");
    };
    bad(
        &["dynamics", "--urdf", u, "--q", "0,0", "--qd", "0,0,0,0,0,0"],
        "--q: needs 6 values",
    );
    bad(
        &[
            "dynamics",
            "--urdf",
            u,
            "--q",
            "0,0,0,0,0,0",
            "--qd",
            "0,0,0,0,0,nan",
        ],
        "--qd: value 6 (joint_6) is not finite",
    );
    bad(
        &[
            "dynamics",
            "--urdf",
            "/nonexistent.urdf",
            "--q",
            "0",
            "--qd",
            "0",
        ],
        "/nonexistent.urdf",
    );
    let tmp = tempfile::tempdir().unwrap();
    let broken = tmp.path().join("broken.urdf");
    fs::write(&broken, "<robot name=\"x\"><link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>").unwrap();
    bad(
        &[
            "dynamics",
            "--urdf",
            broken.to_str().unwrap(),
            "--q",
            "0",
            "--qd",
            "0",
        ],
        "broken.urdf",
    );
}

/// A robot with a gripper: `j1`, `j2` to `b`, and on `a` a finger joint `jf` with its mimic `jm`.
const GRIPPER: &str = r#"<?xml version="1.0"?>
<robot name="gripper">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="1"/></joint>
  <link name="a"><inertial><origin xyz="0.1 0 0"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="1"/></joint>
  <link name="b"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"/></inertial></link>
  <joint name="jf" type="prismatic"><parent link="a"/><child link="f1"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.04" effort="5" velocity="1"/></joint>
  <link name="f1"><inertial><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="jm" type="prismatic"><parent link="a"/><child link="f2"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><mimic joint="jf" multiplier="-1"/></joint>
  <link name="f2"><inertial><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
</robot>
"#;

#[test]
fn dynamics_chooses_a_chain_in_a_tree_and_names_its_joints() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("gripper.urdf");
    fs::write(&path, GRIPPER).unwrap();
    let u = path.to_str().unwrap();
    // Several ends and no tip: the error lists them.
    let o = usde(&["dynamics", "--urdf", u, "--q", "0 0"]);
    refused(&o, &["choose the arm's tip among `b`, `f1`, `f2`"]);
    // With a tip, spaces in --q, no --qd: the JSON names the joints and the chain.
    let o = usde(&[
        "dynamics",
        "--urdf",
        u,
        "--tip",
        "b",
        "--lock",
        "jf=0.02",
        "--q",
        "0.1, -0.2",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // Link b's moments (0.01, 0.01, 0.05) break the triangle inequality: a warning.
    assert!(
        err.contains("warning: link `b`: inertia breaks the triangle inequality"),
        "{err}"
    );
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["joints"], serde_json::json!(["j1", "j2"]));
    assert_eq!(json["chain"]["tip"], "b");
    assert_eq!(json["chain"]["root"], "base");
    assert_eq!(
        json["chain"]["held"],
        serde_json::json!({"jf": 0.02, "jm": -0.02})
    );
    // At rest, C and Mdot vanish and tau is g.
    assert_eq!(json["C"], serde_json::json!([[0.0, 0.0], [0.0, 0.0]]));
    assert_eq!(json["tau"], json["g"]);
    // --strict refuses the implausible inertia.
    let o = usde(&[
        "dynamics", "--urdf", u, "--tip", "b", "--strict", "--q", "0,0",
    ]);
    refused(&o, &["triangle inequality", "strict"]);
    // A bad lock is named.
    let o = usde(&[
        "dynamics", "--urdf", u, "--tip", "b", "--lock", "jf", "--q", "0,0",
    ]);
    refused(&o, &["expected JOINT=VALUE"]);
}

#[test]
fn unbounded_inputs_and_runs_beyond_the_budget_are_refused_and_leave_out_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // Reading /dev/zero as a scenario stops at the size limit.
    let o = run("/dev/zero", &out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("larger than 16 MiB"), "{err}");
    // A run beyond the budget is refused before it starts, naming the field and the flag.
    let text = scenario_text("paper-exp-sine.toml").replace("duration = 10.0", "duration = 1e12");
    let file = tmp.path().join("long.toml");
    fs::write(&file, text).unwrap();
    let o = run(file.to_str().unwrap(), &out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`duration`") && err.contains("--max-steps") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!out.exists(), "--out was created for a refused run");
    // The flag lowers (or raises) the budget.
    let o = run_shipped(
        "paper-exp-sine.toml",
        &["--out", out.to_str().unwrap(), "--max-steps", "1000"],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("the budget is 1e3"));
}

#[test]
fn a_diverging_run_says_when_and_where_and_a_clash_in_out_moves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    // A period of 0.5 s cannot hold the arm: every run diverges, so there is nothing to write.
    let text = scenario_text("paper-exp-sine.toml")
        .replace("period = 1.25e-3", "period = 0.5")
        .replace("duration = 10.0", "duration = 20.0");
    let file = tmp.path().join("diverging.toml");
    fs::write(&file, text).unwrap();
    let out = tmp.path().join("new-out");
    let o = run(file.to_str().unwrap(), &out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("diverged at t = ")
            && err.contains("on joint ")
            && err.contains("no run went to the end, so nothing was written"),
        "{err}"
    );
    assert!(
        !out.exists(),
        "a failed run left the --out folder it created"
    );
    // A folder where metrics.json goes: refused before anything is moved.
    let out = tmp.path().join("clash");
    fs::create_dir_all(out.join("metrics.json")).unwrap();
    let step = repo().join("scenarios/paper-exp-step.toml");
    let o = run(step.to_str().unwrap(), &out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a folder; nothing was written"));
    let left: Vec<_> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("metrics.json")]);
}

#[test]
fn dynamics_refuses_to_print_non_finite_values() {
    let urdf = repo().join("models/vertical-2r.urdf");
    let o = usde(&[
        "dynamics",
        "--urdf",
        urdf.to_str().unwrap(),
        "--q",
        "0,0",
        "--qd",
        "1e200,1e200",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("is not finite") && !String::from_utf8_lossy(&o.stdout).contains("null"),
        "{err}"
    );
}

/// The console table stays aligned for any joint count (it lost alignment at 6 and 7 joints).
#[test]
fn the_console_table_is_aligned_for_seven_joints() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run_shipped(
        "gravity-panda.toml",
        &["--no-figures", "--no-csv", "--out", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let rows: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(rows.len(), 6, "{text}");
    let width = rows[0].len();
    assert!(rows.iter().all(|r| r.len() == width), "{text}");
}

/// A run into a folder that holds other scenarios' results (reproduce's) is refused before it
/// runs, naming them: its metrics.json and metrics.md would list this run's only.
#[test]
fn a_run_into_a_folder_of_other_results_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let scenario = |name: &str| repo().join(format!("scenarios/{name}.toml"));
    let run = |name: &str| {
        usde(&[
            "run",
            scenario(name).to_str().unwrap(),
            "--no-figures",
            "--no-csv",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    assert!(run("paper-sim").status.success());
    let before = fs::read_to_string(out.join("metrics.json")).unwrap();
    let o = run("paper-exp-step");
    refused(&o, &["other scenarios (`paper-sim`)"]);
    assert_eq!(
        fs::read_to_string(out.join("metrics.json")).unwrap(),
        before,
        "left as it was"
    );
    // The same scenario again replaces its own results.
    assert!(run("paper-sim").status.success());
}

/// A controller that diverges (the NDO's forward Euler at `sigma = 150`) or loses the
/// reference (the NDO at `K = 25`) no longer costs the other runs: every run is written, the
/// bad one is marked in metrics.json (status, time, joint; no metrics if it stopped), in
/// metrics.md and on the terminal, and its CSV holds what it recorded until it stopped.
#[test]
fn a_run_that_diverges_or_runs_away_is_marked_and_the_others_are_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let sine = scenario_text("paper-exp-sine.toml").replace("duration = 10.0", "duration = 3.0");
    let diverging = sine
        .replace("name = \"paper-exp-sine\"", "name = \"sine-euler\"")
        .replace(
            "sigma = 50.0",
            "sigma = 150.0\nndo_scheme = \"forward-euler\"",
        );
    let stiff = sine
        .replace("name = \"paper-exp-sine\"", "name = \"sine-k25\"")
        .replace("K = [5.0, 5.0]", "K = [5.0, 25.0]");
    let (a, b) = (tmp.path().join("a.toml"), tmp.path().join("b.toml"));
    fs::write(&a, diverging).unwrap();
    fs::write(&b, stiff).unwrap();
    let out = tmp.path().join("out");
    let o = usde(&[
        "run",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning: scenario sine-euler with ndo: the run diverged at t = "),
        "{err}"
    );
    assert!(
        err.contains("warning: scenario sine-k25 with ndo: ran away at t = "),
        "{err}"
    );
    assert!(stdout.contains("the run diverged"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for (scenario, bad) in [("sine-euler", "diverged"), ("sine-k25", "runaway")] {
        let controllers = &json["scenarios"][scenario]["controllers"];
        for c in ["pd", "ndo", "usde", "mude", "gmo"] {
            let m = &controllers[c];
            let expected = if c == "ndo" { bad } else { "ok" };
            assert_eq!(m["status"], expected, "{scenario}/{c}: {m}");
            assert_eq!(
                m["rmse_e"].is_null(),
                expected == "diverged",
                "{scenario}/{c}: {m}"
            );
            if expected == "ok" {
                assert!(m["status_t_s"].is_null() && m["status_joint"].is_null());
                assert_eq!(m["status_message"], "ok");
            } else {
                let t = m["status_t_s"].as_f64().unwrap();
                assert!(t > 0.0 && t <= 3.0, "{m}");
                assert!(m["status_joint"].as_u64().is_some(), "{m}");
            }
            // Every run has its CSV, the diverged one up to where it stopped.
            let csv = fs::read_to_string(out.join(scenario).join(format!("{c}.csv"))).unwrap();
            let last = csv.lines().last().unwrap();
            let t_last: f64 = last.split(',').next().unwrap().parse().unwrap();
            if expected == "diverged" {
                assert!(t_last < m["status_t_s"].as_f64().unwrap(), "{last}");
            } else {
                assert!((t_last - 3.0).abs() < 1e-9, "{last}");
            }
        }
    }
    let md = fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(
        md.contains("| NDO | - | - | - | - | the run diverged at t = "),
        "{md}"
    );
    assert!(
        md.contains("or \\|q\\| > 1e3) |"),
        "a | in a cell is escaped: {md}"
    );
    assert!(md.contains("past the runaway limit"), "{md}");
}

/// `usde dynamics ... | head -c 0`: the reader has gone before the command writes, and the
/// command ends quietly instead of panicking on the broken pipe.
#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    use std::process::{Command, Stdio};
    let urdf = repo().join("models/panda-like.urdf");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader); // every write to the pipe now fails with EPIPE
    let o = Command::new(env!("CARGO_BIN_EXE_usde"))
        .args(["dynamics", "--urdf", urdf.to_str().unwrap(), "--q"])
        .arg("0,0,0,0,0,0,0")
        .stdout(Stdio::from(writer))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked") && !err.contains("error"), "{err}");
    assert!(o.status.success(), "{:?}: {err}", o.status);
}

/// The spec the project was built from does not ship: no help text, shipped doc or shipped
/// scenario sends a user to one of its sections.
#[test]
fn nothing_shipped_points_at_a_spec_that_does_not_ship() {
    let mut texts = Vec::new();
    for command in [
        "reproduce",
        "run",
        "dynamics",
        "sweep",
        "tune",
        "estimate",
        "detect",
        "identify",
        "rt-bench",
    ] {
        let o = usde(&[command, "--help"]);
        assert!(o.status.success(), "{command}");
        texts.push((
            command.to_string(),
            String::from_utf8_lossy(&o.stdout).to_string(),
        ));
    }
    let mut shipped = vec![repo().join("README.md")];
    for dir in ["docs", "scenarios"] {
        for e in fs::read_dir(repo().join(dir)).unwrap().flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "md" || x == "toml") {
                shipped.push(p);
            }
        }
    }
    for p in shipped {
        texts.push((p.display().to_string(), fs::read_to_string(&p).unwrap()));
    }
    for (name, text) in texts {
        for word in ["SPEC section", "SPEC pitfall", "SPEC.md", "(SPEC"] {
            assert!(!text.contains(word), "{name} mentions {word:?}");
        }
    }
}

/// A run stopped by SIGTERM or SIGINT while it writes leaves no staging folder (and no `--out`
/// it created); a staging folder a killed run left is removed by the next run into that folder,
/// and the files under their final names are untouched.
#[test]
fn a_signal_leaves_no_staging_folder_and_a_stale_one_is_cleaned() {
    use std::process::{Command, Stdio};
    let tmp = tempfile::tempdir().unwrap();
    let long = scenario_copy(
        tmp.path(),
        "paper-exp-sine.toml",
        "long.toml",
        &[("duration = 10.0", "duration = 400.0")],
    );
    let staging = |out: &Path| -> Vec<String> {
        fs::read_dir(out)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.starts_with(".usde-staging-"))
                    .collect()
            })
            .unwrap_or_default()
    };
    for signal in ["-TERM", "-INT"] {
        let out = tmp.path().join(format!("out{signal}"));
        let child = Command::new(env!("CARGO_BIN_EXE_usde"))
            .args(["run", long.to_str().unwrap(), "--max-steps", "100000000"])
            .arg("--out")
            .arg(&out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for its staging folder, then signal it.
        let start = std::time::Instant::now();
        while staging(&out).is_empty() {
            assert!(start.elapsed().as_secs() < 60, "no staging folder appeared");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let pid = child.id().to_string();
        assert!(Command::new("kill")
            .args([signal, &pid])
            .status()
            .unwrap()
            .success());
        let o = child.wait_with_output().unwrap();
        assert!(!o.status.success(), "{signal}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("stopped by a signal"),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            !out.exists(),
            "{signal}: the --out it created is gone: {:?}",
            staging(&out)
        );
    }
    // A killed run's staging folder (its process gone) is cleaned by the next run.
    let out = tmp.path().join("kept");
    fs::create_dir_all(out.join(".usde-staging-4294967")).unwrap();
    fs::write(out.join(".usde-staging-4294967/half.csv"), "t,q1\n0,").unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let short = scenario_copy(
        tmp.path(),
        "paper-exp-sine.toml",
        "short.toml",
        &[("duration = 10.0", "duration = 2.0")],
    );
    let o = run(short.to_str().unwrap(), &out, &["--no-figures"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(staging(&out).is_empty(), "{:?}", staging(&out));
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
}
