//! `usde sweep`: the table holds one row per run, controller and joint; each row's metrics are
//! those `usde run` gives for the same field values and seed; bad `--set`s are named before
//! anything runs; Ctrl-C leaves a consistent partial table.

mod common;

use common::{repo, scenario_copy, usde};

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// paper-exp-sine, 3 s long (for speed) and with encoder noise (so that seeds matter), written
/// into `dir`.
fn short(dir: &Path) -> PathBuf {
    scenario_copy(
        dir,
        "paper-exp-sine.toml",
        "sine.toml",
        &[
            ("duration = 10.0", "duration = 3.0"),
            ("[sensor]\n", "[sensor]\nnoise_std = 1e-4\n"),
        ],
    )
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect(),
    )
}

#[test]
fn each_row_is_what_usde_run_gives_for_its_values_and_seed() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short(tmp.path());
    let out = tmp.path().join("sweep");
    let o = usde(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--set",
        "gains.k=0.02,0.1",
        "--set",
        "gains.sigma=20,50",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&out.join("sweep.csv"));
    assert_eq!(
        header,
        [
            "point",
            "seed",
            "gains.k",
            "gains.sigma",
            "controller",
            "joint",
            "status",
            "rmse_e",
            "max_abs_e_late",
            "rms_est_err",
            "rms_truth"
        ]
    );
    // 2 x 2 values x 2 seeds, 5 controllers, 2 joints.
    assert_eq!(rows.len(), 8 * 5 * 2);
    assert!(out.join("sweep-gains-k.png").exists() && out.join("sweep-gains-sigma.svg").exists());
    assert!(
        out.join("sweep.parquet").exists(),
        "tests/python/test_sweep.py reads it with pyarrow"
    );
    // The point k = 0.1, sigma = 20, seed 1, by hand.
    let text = fs::read_to_string(&scenario)
        .unwrap()
        .replace("k = 0.3", "k = 0.1")
        .replace("sigma = 50.0", "sigma = 20.0");
    let one = tmp.path().join("one.toml");
    fs::write(&one, text).unwrap();
    let run = tmp.path().join("run");
    assert!(common::run(one.to_str().unwrap(), &run, &[])
        .status
        .success());
    let metrics: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    let controllers = &metrics["scenarios"]["paper-exp-sine"]["controllers"];
    let mut checked = 0;
    for r in rows
        .iter()
        .filter(|r| r[1] == "1" && r[2] == "0.1" && r[3] == "20")
    {
        let joint: usize = r[5].parse().unwrap();
        assert_eq!(r[6], "ok");
        for (c, name) in [(7, "rmse_e"), (8, "max_abs_e_late"), (9, "rms_est_err")] {
            let want = &controllers[&r[4]][name];
            match want.as_array() {
                // (metrics.json keeps 15 significant digits.)
                Some(v) => {
                    let (ours, theirs) =
                        (r[c].parse::<f64>().unwrap(), v[joint - 1].as_f64().unwrap());
                    assert!(
                        (ours - theirs).abs() <= 1e-13 * theirs.abs(),
                        "{r:?} {name}: {theirs}"
                    );
                }
                None => assert_eq!(r[c], "", "no estimate for {}", r[4]),
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 10);
    // Seeds differ: the same values with seed 0 give other numbers (the noise is drawn anew).
    let seed = |s: &str| {
        rows.iter()
            .find(|r| r[1] == s && r[2] == "0.1" && r[3] == "20" && r[4] == "usde")
            .unwrap()[9]
            .clone()
    };
    assert_ne!(seed("0"), seed("1"));
}

#[test]
fn bad_sets_are_named_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short(tmp.path());
    let out = tmp.path().join("out");
    for (set, expect) in [
        ("gains.kk=1", "unknown field `kk`"),
        ("gains.K[4]=1", "the array has 2 entries"),
        ("gains.k=0.1,-1", "`gains.k`: must be positive, got -1"),
        ("gains.k", "expected PATH=V1"),
    ] {
        let o = usde(&[
            "sweep",
            scenario.to_str().unwrap(),
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(expect), "{set}: {err}");
        assert!(!out.exists(), "nothing written for {set}");
    }
    let o = usde(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--set",
        "gains.k=0.1",
        "--set",
        "gains.k=0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("swept twice"));
}

#[test]
fn ctrl_c_leaves_a_consistent_partial_table() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = short(tmp.path());
    let out = tmp.path().join("out");
    // 400 points: far more than runs in the second before the interrupt.
    let child = Command::new(env!("CARGO_BIN_EXE_usde"))
        .args([
            "sweep",
            scenario.to_str().unwrap(),
            "--set",
            "gains.k=lin:0.01:0.5:400",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("interrupted"), "{stdout}");
    let (_, rows) = table(&out.join("sweep.csv"));
    // Whole points only: each finished point has all its 5 x 2 rows.
    assert!(
        !rows.is_empty() && rows.len() < 4000 && rows.len() % 10 == 0,
        "{}",
        rows.len()
    );
    let mut points: Vec<&String> = rows.iter().map(|r| &r[0]).collect();
    points.dedup();
    assert_eq!(points.len() * 10, rows.len());
}

/// `--seeds` on a scenario that draws no random number would run identical copies: refused, in
/// `sweep` and `tune`, naming the field that would make the seeds matter.
#[test]
fn seeds_on_a_scenario_without_noise_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let quiet = repo().join("scenarios/paper-exp-sine.toml");
    for args in [
        vec![
            "sweep",
            quiet.to_str().unwrap(),
            "--set",
            "gains.k=0.01,0.02",
            "--seeds",
            "3",
        ],
        vec![
            "tune",
            quiet.to_str().unwrap(),
            "--param",
            "gains.k",
            "--range",
            "0.01..0.05",
            "--seeds",
            "3",
        ],
    ] {
        let out = tmp.path().join(args[0]);
        let mut args = args.clone();
        args.extend(["--out", out.to_str().unwrap()]);
        let o = usde(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{}: {err}", args[0]);
        assert!(
            err.contains("--seeds 3") && err.contains("`sensor.noise_std` is 0"),
            "{err}"
        );
        assert!(!out.exists(), "nothing written");
    }
    // With noise the seeds are taken.
    let noisy = short(tmp.path());
    let out = tmp.path().join("noisy");
    let o = usde(&[
        "sweep",
        noisy.to_str().unwrap(),
        "--set",
        "gains.k=0.02",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A grid that takes a controller past what it can hold runs on: the NDO with `K = 25` loses
/// the reference (`runaway`: its error passes the loop's pi/2 limit) and with `sigma = 150` and
/// forward Euler it diverges (`diverged`, no metrics); the others stay `ok`. The command warns,
/// naming the controller and the points, and the figures mark them instead of averaging them.
#[test]
fn runs_that_run_away_or_diverge_are_marked_warned_and_kept_out_of_the_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        tmp.path(),
        "paper-exp-sine.toml",
        "sine.toml",
        &[
            ("duration = 10.0", "duration = 3.0"),
            (
                "sigma = 50.0",
                "sigma = 50.0\nndo_scheme = \"forward-euler\"",
            ),
        ],
    );
    let out = tmp.path().join("sweep");
    let o = usde(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--set",
        "gains.K[1]=5,25",
        "--set",
        "gains.sigma=50,150",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning: NDO ran away or diverged in 3 of its 4 runs")
            && err.contains("gains.K[1]=25 gains.sigma=50 (runaway)")
            && err.contains("gains.K[1]=5 gains.sigma=150 (diverged)"),
        "{err}"
    );
    let (header, rows) = table(&out.join("sweep.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (k, sigma, ctl, status, rmse) = (
        col("gains.K[1]"),
        col("gains.sigma"),
        col("controller"),
        col("status"),
        col("rmse_e"),
    );
    for r in &rows {
        let expected = match (r[ctl].as_str(), r[k].as_str(), r[sigma].as_str()) {
            ("ndo", _, "150") => "diverged",
            ("ndo", "25", _) => "runaway",
            _ => "ok",
        };
        assert_eq!(r[status], expected, "{r:?}");
        // A diverged run has no metrics; a runaway one keeps them (past pi/2 somewhere).
        assert_eq!(r[rmse].is_empty(), expected == "diverged", "{r:?}");
    }
    let svg = fs::read_to_string(out.join("sweep-gains-K1.svg")).unwrap();
    assert!(svg.contains("NDO: ran away"), "no mark in the figure");
    assert!(
        svg.contains("RMS e [rad]"),
        "the metric's unit is not on its axis"
    );
}
