//! `usde estimate`: a log written by `usde run` gives back that closed loop's own estimate;
//! thresholds mark intervals; bad logs are one-line errors that name the line or column.

mod common;

use common::{repo, run_shipped, scenario_copy, usde};

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

/// Column `name` of a CSV file.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

/// The largest |a - b|, infinite on NaN or a length mismatch (`f64::max` skips NaN).
fn worst(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter().zip(b).fold(0.0, |m, (x, y)| {
        let d = (x - y).abs();
        if d.is_nan() || d > m {
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        } else {
            m
        }
    })
}

/// `usde estimate` of the SCARA's `log` by `estimator` into `out`, with `extra` flags.
fn estimate(log: &Path, estimator: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "estimate",
        "--arm",
        "scara",
        "--log",
        log.to_str().unwrap(),
        "--estimator",
        estimator,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    usde(&args)
}

/// paper-exp-sine as shipped, quantized encoders included: the log holds what the loop
/// measured (`q_meas`, the velocity it used) and the torque applied, so the estimate of the
/// log is the loop's own.
fn run_log(dir: &Path) -> PathBuf {
    let scenario = scenario_copy(
        dir,
        "paper-exp-sine.toml",
        "sine.toml",
        &[(
            "controllers = [\"pd\", \"ndo\", \"usde\", \"mude\", \"gmo\"]",
            "controllers = [\"usde\", \"mude\", \"ndo\"]",
        )],
    );
    let out = dir.join("run");
    // Every sample: the estimators need the log at the loop's own period.
    let o = usde(&[
        "run",
        scenario.to_str().unwrap(),
        "--full-csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join("paper-exp-sine")
}

#[test]
fn a_logged_run_gives_back_the_loops_own_estimate() {
    let tmp = tempfile::tempdir().unwrap();
    let logs = run_log(tmp.path());
    for (name, quantity, extra) in [
        ("usde", "eps_hat", vec!["--k", "0.3"]),
        ("mude", "d_hat", vec!["--k", "0.3"]),
        ("ndo", "d_hat", vec!["--sigma", "50"]),
    ] {
        let log = logs.join(format!("{name}.csv"));
        let out = tmp.path().join(format!("est-{name}"));
        let mut args = vec!["--velocity-filter", "0.002"];
        args.extend(extra);
        let o = estimate(&log, name, &out, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for j in 1..=2 {
            let ours = column(&out.join("estimate.csv"), &format!("{quantity}{j}"));
            let loops = column(&log, &format!("estimate{j}"));
            let scale = loops.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(scale > 0.1, "{name}: a real estimate to compare");
            let e = worst(&ours, &loops);
            assert!(e < 1e-9 * scale, "{name} joint {j}: off by {e}");
        }
        assert!(out.join("estimate.png").exists() && out.join("estimate.svg").exists());
    }
    // A wrong k gives another estimate: the comparison can fail.
    let log = logs.join("usde.csv");
    let out = tmp.path().join("wrong-k");
    let o = estimate(
        &log,
        "usde",
        &out,
        &["--k", "0.05", "--velocity-filter", "0.002"],
    );
    assert!(o.status.success());
    let e = worst(
        &column(&out.join("estimate.csv"), "eps_hat1"),
        &column(&log, "estimate1"),
    );
    assert!(e > 1e-3, "{e}");
}

#[test]
fn a_threshold_marks_the_intervals_above_it() {
    let tmp = tempfile::tempdir().unwrap();
    let log = run_log(tmp.path()).join("mude.csv");
    let out = tmp.path().join("est");
    let o = estimate(
        &log,
        "mude",
        &out,
        &[
            "--k",
            "0.3",
            "--velocity-filter",
            "0.002",
            "--threshold",
            "0.9",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = fs::read_to_string(out.join("intervals.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(
        !rows.is_empty(),
        "d_hat of joint 2 (friction and the sine) passes 0.9"
    );
    let t = column(&out.join("estimate.csv"), "t");
    for j in 1..=2 {
        let d = column(&out.join("estimate.csv"), &format!("d_hat{j}"));
        // Every sample above the threshold lies in one of this joint's intervals, and every
        // interval's peak is its largest |d_hat|.
        let mine: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == j as f64).collect();
        for (i, x) in d.iter().enumerate() {
            let inside = mine.iter().any(|r| r[1] <= t[i] && t[i] <= r[2]);
            assert_eq!(x.abs() > 0.9, inside, "joint {j} at t = {}", t[i]);
        }
        for r in &mine {
            let peak = t
                .iter()
                .zip(&d)
                .filter(|(ti, _)| r[1] <= **ti && **ti <= r[2])
                .fold(0.0f64, |m, (_, x)| m.max(x.abs()));
            assert_eq!(peak, r[3]);
        }
    }
}

#[test]
fn bad_logs_are_one_line_errors_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let bad = |text: &str, extra: &[&str], expect: &str| {
        let log = tmp.path().join("log.csv");
        fs::write(&log, text).unwrap();
        let o = estimate(&log, "usde", &out, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.lines().count() == 1 && !err.contains("panicked"),
            "{err}"
        );
        assert!(err.contains(expect), "{expect:?} not in {err}");
        assert!(!out.exists(), "nothing written");
    };
    bad(
        "t,q1,q2,tau1\n0,0,0,0\n",
        &["--velocity-filter", "0.002"],
        "no column `tau2`",
    );
    bad(
        "t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.001,0,0,0,0\n",
        &[],
        "no velocity columns",
    );
    bad(
        "t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.001,0,x,0,0\n",
        &["--velocity-filter", "0.002"],
        "line 3, column `q2`: `x` is not a number",
    );
    bad(
        "t,q1,q2,tau1,tau2\n0,0,0,0,0\n",
        &["--velocity-filter", "0.002"],
        "at least two rows",
    );
    bad(
        "t,q1,q2,tau1,tau2\n0,0,0,0,0\n0,0,0,0,0\n",
        &["--velocity-filter", "0.002"],
        "time never increases",
    );
    bad(
        "t,q1,q2,dq1,dq2,tau1,tau2\n0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n",
        &["--k=-1"],
        "k",
    );
    bad(
        "t,q1,q2,dq1,dq2,tau1,tau2\n0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n",
        &["--threshold", "0"],
        "--threshold",
    );
}

#[test]
fn metrics_record_the_parameters_actually_run() {
    // A copy of paper-exp-sine with k = 0.05 keeps its description's "k = 0.3": the recorded
    // parameters say 0.05.
    let tmp = tempfile::tempdir().unwrap();
    let file = scenario_copy(
        tmp.path(),
        "paper-exp-sine.toml",
        "copy.toml",
        &[
            ("k = 0.3", "k = 0.05"),
            ("duration = 10.0", "duration = 2.0"),
        ],
    );
    let out = tmp.path().join("out");
    assert!(usde(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap()
    ])
    .status
    .success());
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["format_version"], 3);
    let p = &json["scenarios"]["paper-exp-sine"]["parameters"];
    assert_eq!(p["filter_constant_s"], 0.05);
    assert!(p.get("k_s").is_none() && p.get("gains_k").is_none());
    assert_eq!(p["feedback_gain"], serde_json::json!([5.0, 5.0]));
    assert_eq!(p["eta_per_s"], serde_json::json!([1.0, 1.0]));
    assert_eq!(p["sigma_per_s"], 50.0);
    assert_eq!(p["period_s"], 1.25e-3);
    assert_eq!(p["joints"], serde_json::json!(["joint_1", "joint_2"]));
    let md = fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(md.contains("Run with: scara (Table I); k = 0.05 s"), "{md}");
}

/// A sample the loop skips is spelled once: a code, the signal and the 0-based joint for
/// machines, and for people the message with the joint named (as Python and C spell it).
#[test]
fn a_skipped_sample_names_its_joint_in_the_status_columns() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let mut text = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..50 {
        let t = i as f64 * 1e-3;
        let q2 = if i == 20 {
            "nan".to_string()
        } else {
            format!("{}", 0.1 * t)
        };
        // Rows 30 and 40 have no time: not written, and the rows after them are.
        let time = match i {
            30 => "NaN".to_string(),
            40 => "-inf".to_string(),
            _ => format!("{t}"),
        };
        text += &format!("{time},{},{q2},0.2,0.1,1.0,0.5\n", 0.2 * t);
    }
    fs::write(&log, text).unwrap();
    let out = dir.path().join("out");
    let o = estimate(&log, "mude", &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = fs::read_to_string(out.join("estimate.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.ends_with(",status,status_signal,status_joint,status_message"),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    assert!(rows[19].ends_with(",ok,,,ok"), "{}", rows[19]);
    assert!(
        rows[20].ends_with(",not-finite,q,1,q of joint `joint_2` is not finite"),
        "{}",
        rows[20]
    );
    assert_eq!(rows.len(), 48, "{csv}");
    assert!(
        !csv.to_lowercase().contains("nan,") && !csv.contains("inf,"),
        "{csv}"
    );
    for (row, t) in [(29, "0.029"), (30, "0.031"), (38, "0.039"), (39, "0.041")] {
        assert!(
            rows[row].starts_with(&format!("{t},")) && rows[row].ends_with(",ok,,,ok"),
            "{}",
            rows[row]
        );
    }
}

/// A log decimated from the loop (usde run's default 20 ms rows) is estimated with a warning
/// that says why it is off; a log at the loop's period gets none.
#[test]
fn a_coarse_log_is_estimated_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let coarse = dir.path().join("coarse");
    let o = run_shipped(
        "paper-exp-sine.toml",
        &["--no-figures", "--out", coarse.to_str().unwrap()],
    );
    assert!(o.status.success());
    let fine = run_log(dir.path());
    for (log, warned) in [
        (coarse.join("paper-exp-sine/mude.csv"), true),
        (fine.join("mude.csv"), false),
    ] {
        let out = dir.path().join(format!("est-{warned}"));
        let o = estimate(
            &log,
            "mude",
            &out,
            &["--k", "0.3", "--velocity-filter", "0.002"],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert_eq!(
            err.contains("warning:") && err.contains("2.000e-2 s apart"),
            warned,
            "{err}"
        );
    }
}

/// The loop behind an estimate is not closed (zero reference, torque unused): a log that moves
/// far from zero, fast, at a coarse period, is estimated in full, every sample used.
#[test]
fn a_log_far_from_zero_and_coarse_is_estimated_in_full() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let mut text = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..200 {
        let t = i as f64 * 0.05; // 20 Hz
        text += &format!(
            "{t},{},{},20.0,-15.0,1.0,0.5\n",
            3.0 + 20.0 * t,
            -2.5 - 15.0 * t
        );
    }
    fs::write(&log, text).unwrap();
    let out = dir.path().join("out");
    let o = estimate(&log, "usde", &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("0 skipped"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// A log in a robot's own layout (semicolons, its own names with 0-based numbers, a time stamp
/// in ns from the epoch, a motor current for the torque) read with `--columns` gives the same
/// estimate as the log `usde run` wrote; the same layout as a TOML file too; a repeated row is
/// reported with its line.
#[test]
fn a_robots_own_layout_is_read_by_columns_or_a_layout_file() {
    let tmp = tempfile::tempdir().unwrap();
    let logs = run_log(tmp.path());
    let log = logs.join("usde.csv");
    let get = |name: &str| column(&log, name);
    let (t, q1, q2, v1, v2, a1, a2) = (
        get("t"),
        get("q_meas1"),
        get("q_meas2"),
        get("qd_meas1"),
        get("qd_meas2"),
        get("tau_applied1"),
        get("tau_applied2"),
    );
    let mut robot = String::from("stamp_ns;pos_0;pos_1;vel_0;vel_1;cur_0;cur_1;temp_0\n");
    for i in 0..t.len() {
        let stamp = 1_734_000_000_000_000_000_i64 + (t[i] * 1e9).round() as i64;
        robot.push_str(&format!(
            "{stamp};{:e};{:e};{:e};{:e};{:e};{:e};40\n",
            q1[i],
            q2[i],
            v1[i],
            v2[i],
            a1[i] / 0.5,
            a2[i] / 0.5
        ));
    }
    let robot_log = tmp.path().join("robot.csv");
    fs::write(&robot_log, &robot).unwrap();
    let estimated = |log: &Path, extra: &[&str], out: &str| {
        let out = tmp.path().join(out);
        let mut args = vec!["--k", "0.3"];
        args.extend(extra);
        let o = estimate(log, "usde", &out, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            out.join("estimate.csv"),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (ours, _) = estimated(&log, &[], "default");
    let spec = "t=stamp_ns, t_unit=ns, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.5";
    let (theirs, _) = estimated(&robot_log, &["--columns", spec], "columns");
    let layout = tmp.path().join("layout.toml");
    fs::write(
        &layout,
        "t = \"stamp_ns\"\nt_unit = \"ns\"\nq = \"pos_*\"\ndq = [\"vel_0\", \"vel_1\"]\n\
         tau = { columns = [6, 7], scale = [0.5, 0.5] }\n",
    )
    .unwrap();
    let (file, _) = estimated(
        &robot_log,
        &["--layout", layout.to_str().unwrap()],
        "layout",
    );
    for j in 1..=2 {
        let a = column(&ours, &format!("eps_hat{j}"));
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.1);
        for b in [&theirs, &file] {
            let e = worst(&a, &column(b, &format!("eps_hat{j}")));
            assert!(e < 1e-9 * scale, "joint {j}: off by {e}");
        }
    }
    // One file per signal, joined on time: positions and velocities in one, torques in another.
    let mut qs = String::from("t,pos_0,pos_1,vel_0,vel_1\n");
    let mut taus = String::from("t;cur_0;cur_1\n");
    for i in 0..t.len() {
        qs.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e}\n",
            t[i], q1[i], q2[i], v1[i], v2[i]
        ));
        taus.push_str(&format!("{:e};{:e};{:e}\n", t[i], a1[i] / 0.5, a2[i] / 0.5));
    }
    let (q_file, tau_file) = (tmp.path().join("q.csv"), tmp.path().join("tau.csv"));
    fs::write(&q_file, qs).unwrap();
    fs::write(&tau_file, taus).unwrap();
    let split = "q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.5";
    let (joined, _) = estimated(
        &q_file,
        &["--log", tau_file.to_str().unwrap(), "--columns", split],
        "joined",
    );
    for j in 1..=2 {
        let a = column(&ours, &format!("eps_hat{j}"));
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let e = worst(&a, &column(&joined, &format!("eps_hat{j}")));
        assert!(e < 1e-9 * scale, "joined files, joint {j}: off by {e}");
    }
    // A wrong scale gives another estimate: the comparison can fail.
    let (wrong, _) = estimated(
        &robot_log,
        &["--columns", &spec.replace("0.5", "0.4")],
        "wrong",
    );
    assert!(worst(&column(&ours, "eps_hat1"), &column(&wrong, "eps_hat1")) > 1e-3);
    // A repeated row is skipped by the loop, and said with its line.
    let mut lines: Vec<&str> = robot.lines().collect();
    lines.insert(101, lines[100]);
    let repeated = tmp.path().join("repeated.csv");
    fs::write(&repeated, lines.join("\n")).unwrap();
    let (_, err) = estimated(&repeated, &["--columns", spec], "repeated");
    assert!(
        err.contains("line 102: t = 0.12375 s repeats the previous row's 0.12375 s"),
        "{err}"
    );
}

/// A URDF's `<dynamics damping friction>` is known friction of the model with `--urdf-friction
/// use`: on a log of the shoulder turning at 1 rad/s (no gravity, the elbow still, so the torque
/// is the friction alone), the MUDE and the GMO of that file estimate no disturbance; by default
/// (the file was not written by `usde identify`, so its friction is left out, and said so) and
/// with `--ignore-urdf-friction` they estimate the friction, `-(0.5 q' + 0.8 tanh(q'/0.01))`.
#[test]
fn the_files_friction_is_known_to_the_model_unless_set_aside() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = tmp.path().join("rubbing.urdf");
    let text = fs::read_to_string(repo().join("models/vertical-2r.urdf")).unwrap();
    let text = text.replacen(
        "<limit lower=\"-3.14\" upper=\"3.14\" effort=\"50\" velocity=\"5\"/>",
        "<limit lower=\"-3.14\" upper=\"3.14\" effort=\"50\" velocity=\"5\"/>\n    <dynamics damping=\"0.5\" friction=\"0.8\"/>",
        1,
    );
    assert!(text.contains("<dynamics"));
    fs::write(&urdf, text).unwrap();
    let friction = 0.5 + 0.8 * (1.0f64 / 0.01).tanh();
    let mut log = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..=1000 {
        let t = i as f64 * 1e-3;
        log += &format!("{t},{t},0,1,0,{friction},0\n");
    }
    let log_path = tmp.path().join("turn.csv");
    fs::write(&log_path, log).unwrap();
    for estimator in ["mude", "gmo"] {
        for (i, (flag, want)) in [
            (Some("--urdf-friction=use"), 0.0),
            (None, -friction),
            (Some("--ignore-urdf-friction"), -friction),
        ]
        .into_iter()
        .enumerate()
        {
            let out = tmp.path().join(format!("{estimator}-{i}"));
            let mut args = vec![
                "estimate",
                "--arm",
                urdf.to_str().unwrap(),
                "--gravity",
                "0,0,0",
                "--log",
                log_path.to_str().unwrap(),
                "--estimator",
                estimator,
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend(flag);
            let o = usde(&args);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{stderr}");
            assert_eq!(
                stderr.contains("left out of the controllers' model"),
                flag.is_none(),
                "{flag:?}: {stderr}"
            );
            let d = column(&out.join("estimate.csv"), "d_hat1");
            let late = &d[d.len() - 100..];
            let e = worst(late, &vec![want; late.len()]);
            assert!(e < 1e-6, "{estimator} {flag:?}: d_hat1 off by {e:e}");
        }
    }
}

/// What an error echoes from a file is shown, not obeyed: terminal escapes and NUL bytes in a
/// header come out spelled, a line break does not start a second line, and a header of 100 KB
/// gives an error cut to a screen.
#[test]
fn errors_echo_a_files_text_escaped_and_cut_to_a_screen() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (header, shown) in [
        (
            "t,q1,\u{1b}[2J\u{1b}[31mq2,tau1,tau2",
            "\\u{1b}[2J\\u{1b}[31mq2",
        ),
        ("t,q1,q\u{0}2,tau1,tau2", "q\\u{0}2"),
        ("t,q1,q\u{7}2,tau1,tau2", "q\\u{7}2"),
    ] {
        let log = tmp.path().join("log.csv");
        fs::write(&log, format!("{header}\n0,0,0,0,0\n0.001,0,0,0,0\n")).unwrap();
        let o = estimate(&log, "usde", &out, &["--velocity-filter", "0.002"]);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(
            !o.status.success() && err.contains(shown),
            "{shown}: {err:?}"
        );
        assert!(
            !err.contains('\u{1b}') && !err.contains('\0') && !err.contains('\r'),
            "{err:?}"
        );
        assert_eq!(err.lines().count(), 1, "{err:?}");
    }
    let long = format!("t,q1,{},tau1,tau2", "x".repeat(100_000));
    let log = tmp.path().join("long.csv");
    fs::write(&log, format!("{long}\n0,0,0,0,0\n0.001,0,0,0,0\n")).unwrap();
    let o = estimate(&log, "usde", &out, &["--velocity-filter", "0.002"]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{err}");
    assert!(
        err.len() < 3200 && err.trim_end().ends_with("more characters)"),
        "{} bytes: {}",
        err.len(),
        &err[..200.min(err.len())]
    );
}
