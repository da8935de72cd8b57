//! `usde detect`: contacts found, isolated and timed on a log, thresholds static or calibrated
//! on a contact-free log, the outputs written, bad requests named.

mod common;

use common::{repo, usde};

use std::fs;
use std::path::{Path, PathBuf};

/// The vertical 2R with friction in its URDF, the shoulder turning at 1 rad/s with no gravity:
/// the torque is the friction, plus `push` (an external torque the drive holds against, the
/// motion unchanged: a contact) where given.
fn logs(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let text = fs::read_to_string(repo().join("models/vertical-2r.urdf")).unwrap();
    let text = text.replacen(
        "<limit lower=\"-3.14\" upper=\"3.14\" effort=\"50\" velocity=\"5\"/>",
        "<limit lower=\"-3.14\" upper=\"3.14\" effort=\"50\" velocity=\"5\"/>\n    <dynamics damping=\"0.5\" friction=\"0.8\"/>",
        1,
    );
    let urdf = dir.join("arm.urdf");
    fs::write(&urdf, text).unwrap();
    let friction = 0.5 + 0.8 * (1.0f64 / 0.01).tanh();
    let write = |name: &str, push: &dyn Fn(f64) -> (f64, f64)| {
        let mut log = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
        for i in 0..=4000 {
            let t = i as f64 * 1e-3;
            let (a, b) = push(t);
            log += &format!("{t},{t},0,1,0,{},{b}\n", friction + a);
        }
        let path = dir.join(name);
        fs::write(&path, log).unwrap();
        path
    };
    let free = write("free.csv", &|_| (0.0, 0.0));
    let hit = write("hit.csv", &|t| {
        (
            if (1.5..1.7).contains(&t) { 2.0 } else { 0.0 },
            if (2.5..2.6).contains(&t) { -1.5 } else { 0.0 },
        )
    });
    (urdf, free, hit)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn contacts_are_found_timed_and_isolated_with_static_or_calibrated_thresholds() {
    let tmp = tempfile::tempdir().unwrap();
    let (urdf, free, hit) = logs(tmp.path());
    let base = [
        "detect",
        "--arm",
        urdf.to_str().unwrap(),
        "--gravity",
        "0,0,0",
        "--urdf-friction",
        "use",
    ];
    for (name, extra) in [
        ("static", vec!["--threshold", "0.5"]),
        ("calibrated", vec!["--calibrate", free.to_str().unwrap()]),
        (
            "scheduled",
            vec![
                "--calibrate",
                free.to_str().unwrap(),
                "--scheduled",
                "--margin",
                "2",
            ],
        ),
    ] {
        let out = tmp.path().join(name);
        let mut args: Vec<&str> = base.to_vec();
        args.extend([
            "--log",
            hit.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        args.extend(extra.iter().copied());
        let o = usde(&args);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let report = json(&out.join("detect.json"));
        let contacts = report["contacts"].as_array().unwrap();
        assert_eq!(contacts.len(), 2, "{name}: {contacts:?}");
        // The GMO's residual rises as 1 - e^(-t/k) (k = 0.02 s): past 0.5 N m of 2 N m after
        // 5.75 ms at most, confirmed 3 ms later.
        let (first, second) = (&contacts[0], &contacts[1]);
        let onset = first["onset"].as_f64().unwrap();
        let detected = first["detected"].as_f64().unwrap();
        assert!((1.5..1.5065).contains(&onset), "{name}: {first}");
        assert!((detected - onset - 0.003).abs() < 1e-9, "{name}: {first}");
        // It ends once the residual decays below half the band: soon for 0.5 N m; for a band
        // calibrated on a noise-free log (as small as the floor), much later but before the next.
        let end = first["end"].as_f64().unwrap();
        let until = if name == "static" { 1.75 } else { 2.5 };
        assert!((1.7..until).contains(&end), "{name}: {first}");
        assert_eq!(first["link_joint"], "shoulder", "{name}");
        assert_eq!(second["link_joint"], "elbow", "{name}");
        assert!(
            (2.5..2.51).contains(&second["onset"].as_f64().unwrap()),
            "{name}: {second}"
        );
        // The external torque: what the drive pushes against, -2 N m (the residual's sign).
        let ext = first["external"][0].as_f64().unwrap();
        assert!((ext + 2.0).abs() < 0.05, "{name}: {first}");
        for file in ["events.csv", "detect.md", "detect.svg", "detect.png"] {
            assert!(
                fs::metadata(out.join(file)).unwrap().len() > 100,
                "{name}: {file}"
            );
        }
        let rows = fs::read_to_string(out.join("events.csv")).unwrap();
        assert_eq!(rows.lines().count(), 3, "{rows}");
        assert!(rows.lines().nth(1).unwrap().split(',').nth(3) == Some("1"));
    }
    // The contact-free log with its own calibration (and `extra` flags).
    let on_free = |extra: &[&str], dir: &str| {
        let out = tmp.path().join(dir);
        let mut args = base.to_vec();
        args.extend([
            "--log",
            free.to_str().unwrap(),
            "--calibrate",
            free.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        args.extend(extra);
        let o = usde(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (out, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    // No contact there.
    let (out, _) = on_free(&[], "free");
    assert_eq!(
        json(&out.join("detect.json"))["contacts"]
            .as_array()
            .unwrap()
            .len(),
        0
    );
    // A release level contact-free motion reaches (at most 1/margin of the band) is warned about.
    let err = |release: &str| on_free(&["--release", release], "warned").1;
    assert!(
        err("0.5").contains("warning: release 0.5 is at most 1/margin = 0.667"),
        "{}",
        err("0.5")
    );
    assert!(!err("0.8").contains("warning: release"));
}

#[test]
fn bad_requests_are_named_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let (urdf, free, hit) = logs(tmp.path());
    let out = tmp.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "detect",
            "--arm",
            urdf.to_str().unwrap(),
            "--log",
            hit.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        usde(&args)
    };
    for (extra, message) in [
        (
            vec!["--threshold", "1,2,3"],
            "--threshold: 3 values for 2 joints",
        ),
        (
            vec!["--threshold", "0"],
            "`band.base` must be finite and positive",
        ),
        (
            vec!["--threshold", "1", "--estimator", "pd"],
            "--estimator: pd estimates nothing",
        ),
        (
            vec!["--threshold", "1", "--release", "2"],
            "`release` must be in (0, 1]",
        ),
        (
            vec!["--threshold", "1", "--min-duration", "-1"],
            "`min_duration` must be finite and not negative",
        ),
        (
            vec!["--threshold", "1", "--min-duration", "1e300"],
            "--min-duration: 1e300 s is longer than",
        ),
        (
            vec!["--threshold", "1", "--min-duration", "100"],
            "no contact could last it",
        ),
        (vec!["--threshold", "1", "--scheduled"], "--calibrate"),
        (
            vec!["--calibrate", free.to_str().unwrap(), "--margin", "0"],
            "margin = 0",
        ),
        (
            vec!["--calibrate", free.to_str().unwrap(), "--settle", "100"],
            "too few to calibrate",
        ),
        (vec![], "--threshold"),
    ] {
        let o = run(&extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(message),
            "{extra:?}: {err}"
        );
        assert!(!out.exists(), "{extra:?} wrote {out:?}");
    }
}

/// Several contact-free experiments calibrate one band that covers them all, each log in its
/// own layout if it says so (`@LAYOUT.toml`): a second contact-free log with 1 N m more model
/// error on the shoulder is a false alarm against the first log's band, and none against the
/// band of both.
#[test]
fn several_contact_free_experiments_calibrate_one_band_each_in_its_own_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let (urdf, free, _) = logs(tmp.path());
    // The second experiment: other column names, milliseconds, its own layout file.
    let friction = 0.5 + 0.8 * (1.0f64 / 0.01).tanh();
    let mut other = String::from("time_ms;pos_a;pos_b;vel_a;vel_b;eff_a;eff_b\n");
    for i in 0..=4000 {
        let t = i as f64 * 1e-3;
        other += &format!("{};{t};0;1;0;{};0\n", i, friction + 1.0);
    }
    let free2 = tmp.path().join("free-2.csv");
    fs::write(&free2, other).unwrap();
    let layout = tmp.path().join("other.toml");
    fs::write(
        &layout,
        "delimiter = \"semicolon\"\nt = \"time_ms\"\nt_unit = \"ms\"\nq = \"pos_*\"\ndq = \"vel_*\"\ntau = \"eff_*\"\n",
    )
    .unwrap();
    let detect = |calibrate: &[String], log: &str, out: &str| {
        let mut args = vec![
            "detect".to_string(),
            "--arm".into(),
            urdf.display().to_string(),
            "--gravity".into(),
            "0,0,0".into(),
            "--urdf-friction".into(),
            "ignore".into(),
            "--log".into(),
            log.into(),
            "--out".into(),
            tmp.path().join(out).display().to_string(),
        ];
        for c in calibrate {
            args.extend(["--calibrate".to_string(), c.clone()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = usde(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        json(&tmp.path().join(out).join("detect.json"))
    };
    let own = format!("{}@{}", free2.display(), layout.display());
    let one = detect(&[free.display().to_string()], &own, "one");
    assert!(
        !one["contacts"].as_array().unwrap().is_empty(),
        "the first log's band is too narrow for the second: {}",
        one["band"]
    );
    let both = detect(&[free.display().to_string(), own.clone()], &own, "both");
    assert_eq!(both["contacts"], serde_json::json!([]), "{}", both["band"]);
    let (b1, b2) = (&one["band"]["base"][0], &both["band"]["base"][0]);
    assert!(b2.as_f64().unwrap() > b1.as_f64().unwrap(), "{b1} {b2}");
    assert!(
        both["calibrated_on"]
            .as_str()
            .unwrap()
            .contains("free-2.csv"),
        "{}",
        both["calibrated_on"]
    );
    // The first log alone, against the band of both: no alarm either.
    let first = detect(
        &[free.display().to_string(), own],
        &free.display().to_string(),
        "first",
    );
    assert_eq!(first["contacts"], serde_json::json!([]));
}

/// A torque scaled up to 1e308 (a wrong `tau_scale`): detect, estimate and identify answer at
/// once (the figures' tick search never ended on a range reaching 1e308), their figures are
/// written, and the summary's numbers are a few characters long, not 309 digits.
#[test]
fn a_torque_near_the_largest_float_is_drawn_and_told_in_short_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let (urdf, _, hit) = logs(tmp.path());
    let (arm, log) = (urdf.to_str().unwrap(), hit.to_str().unwrap());
    for scale in ["1e308", "1.7e308", "1e300"] {
        let columns = format!("tau_scale={scale}");
        for (command, extra, figure) in [
            ("detect", vec!["--threshold", "0.5"], "detect.svg"),
            ("estimate", vec!["--estimator", "gmo"], "estimate.svg"),
            ("identify", vec![], "validation.svg"),
        ] {
            let out = tmp.path().join(format!("{command}-{scale}"));
            let mut args = vec![
                command,
                "--arm",
                arm,
                "--log",
                log,
                "--columns",
                &columns,
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend(extra);
            let o = usde(&args);
            let said = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            let longest = said.split_whitespace().map(str::len).max().unwrap_or(0);
            assert!(longest < 60, "{command} {scale}: {said}");
            eprintln!("{command} {scale}: {}", o.status.success());
            if !o.status.success() {
                // 1.7e308 times a torque overflows on every row, and identify finds nothing
                // to fit to such a torque: refused, nothing written.
                assert!(
                    said.contains("every row would be skipped") || command == "identify",
                    "{command} {scale}: {said}"
                );
                assert!(!out.exists(), "{command} {scale}: {said}");
                continue;
            }
            assert!(out.join(figure).exists(), "{command} {scale}: {said}");
        }
    }
}
