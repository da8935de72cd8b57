//! `usde tune`: the choice is at least as good as every scanned value, the chatter weight moves
//! it the way Remark 2 says (a larger k, less chatter), and bad requests are named.

mod common;

use common::{repo, scenario_copy, usde};

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

/// (value, objective, chatter, chosen) per evaluation, by the header's names.
fn evaluations(dir: &Path) -> Vec<(f64, f64, f64, bool)> {
    let text = fs::read_to_string(dir.join("tune.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (objective, chatter, chosen) = (col("objective"), col("chatter"), col("chosen"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[objective].parse().unwrap(),
                v[chatter].parse().unwrap(),
                v[chosen] == "1",
            )
        })
        .collect()
}

/// `usde tune` of `scenario`'s `param` over `range` into `out`, with `extra` flags.
fn tune(scenario: &Path, param: &str, range: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["tune", scenario.to_str().unwrap(), "--param", param];
    args.extend(["--range", range, "--out", out.to_str().unwrap()]);
    args.extend(extra);
    usde(&args)
}

/// paper-exp-sine cut to 4 s, written into `dir`.
fn four_seconds_of_sine(dir: &Path) -> PathBuf {
    let edit = [("duration = 10.0", "duration = 4.0")];
    scenario_copy(dir, "paper-exp-sine.toml", "sine.toml", &edit)
}

fn chosen(e: &[(f64, f64, f64, bool)]) -> (f64, f64, f64, bool) {
    let c: Vec<_> = e.iter().filter(|x| x.3).copied().collect();
    assert_eq!(c.len(), 1, "one choice");
    c[0]
}

#[test]
fn the_choice_beats_the_scan_and_chatter_moves_it_to_a_larger_k() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = four_seconds_of_sine(tmp.path());
    // The whole-run objective, the best value itself: the objective's own minimum.
    let tune = |out: &Path, weight: &str| {
        let o = tune(
            &scenario,
            "gains.k",
            "0.002..0.5",
            out,
            &[
                "--chatter-weight",
                weight,
                "--objective",
                "whole",
                "--flat-tolerance",
                "0",
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let plain = tmp.path().join("plain");
    let summary = tune(&plain, "0");
    assert!(
        summary.starts_with("gains.k = ") && summary.contains("for usde"),
        "{summary}"
    );
    let e = evaluations(&plain);
    assert!(e.len() >= 13, "12 scanned values and the search's");
    let c = chosen(&e);
    assert!((0.002..=0.5).contains(&c.0));
    assert!(
        e.iter().all(|x| c.1 <= x.1),
        "the choice is the best evaluation"
    );
    assert!(plain.join("tune.png").exists());
    // Chatter falls as k grows (Remark 2); weighting it moves the choice up.
    let weighted = tmp.path().join("weighted");
    tune(&weighted, "0.05");
    let w = chosen(&evaluations(&weighted));
    assert!(w.0 > 1.5 * c.0 && w.2 < c.2, "weighted {w:?} against {c:?}");
}

/// The default objective (the last half's tracking error) discriminates where the whole-run
/// one is flat, the summary says how much it spreads, and the choice is the least chatter within
/// the flat tolerance of the best.
#[test]
fn the_default_objective_discriminates_and_a_flat_one_is_declared() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = four_seconds_of_sine(tmp.path());
    let spread = |summary: &str| -> f64 {
        let at = summary.find(" spreads ").unwrap() + " spreads ".len();
        summary[at..].split(' ').next().unwrap().parse().unwrap()
    };
    let run = |objective: &str, out: &Path| {
        let o = tune(
            &scenario,
            "gains.k",
            "0.002..0.025",
            out,
            &["--objective", objective],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let (late, whole) = (tmp.path().join("late"), tmp.path().join("whole"));
    let (late_summary, whole_summary) = (run("late", &late), run("whole", &whole));
    assert!(
        late_summary.contains("late-window tracking RMSE"),
        "{late_summary}"
    );
    assert!(
        spread(&late_summary) > 5.0 * spread(&whole_summary),
        "late {late_summary} / whole {whole_summary}"
    );
    for dir in [&late, &whole] {
        let e = evaluations(dir);
        let best = e.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        let c = chosen(&e);
        assert!(c.1 <= best * 1.01, "within 1 % of the best");
        let within: Vec<_> = e.iter().filter(|x| x.1 <= best * 1.01).collect();
        assert!(
            within.iter().all(|x| c.2 <= x.2),
            "the least chatter among them"
        );
    }
}

#[test]
fn with_seeds_each_value_scores_the_mean_over_the_seeds_as_a_sweep_does() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        tmp.path(),
        "paper-exp-sine.toml",
        "noisy.toml",
        &[
            ("duration = 10.0", "duration = 2.0"),
            ("seed = 1", "seed = 1\nnoise_std = 2e-4"),
        ],
    );
    let out = tmp.path().join("tune");
    let o = tune(&scenario, "gains.k", "0.01..0.1", &out, &["--seeds", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains(" x 3 seeds"));
    let csv = fs::read_to_string(out.join("tune.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(5).unwrap().split(',').collect();
    let (value, rmse_e): (&str, f64) = (row[0], row[2].parse().unwrap());
    // The same value swept over the same seeds: the mean of its usde rows.
    let sweep = tmp.path().join("sweep");
    let set = format!("gains.k={value}");
    let o = usde(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--set",
        &set,
        "--seeds",
        "3",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = fs::read_to_string(sweep.join("sweep.csv")).unwrap();
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (controller, rmse) = (col("controller"), col("rmse_e"));
    let usde_rows: Vec<f64> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[controller] == "usde")
        .map(|r| r[rmse].parse().unwrap())
        .collect();
    assert_eq!(usde_rows.len(), 3 * 2, "3 seeds x 2 joints");
    let mean = usde_rows.iter().sum::<f64>() / 6.0;
    assert!(
        (rmse_e - mean).abs() <= 1e-12 * mean,
        "{rmse_e} against {mean}"
    );
    // Each seed is a different run: one seed alone scores otherwise.
    let spread = usde_rows
        .iter()
        .step_by(2)
        .fold(0.0f64, |m, x| m.max((x - usde_rows[0]).abs()));
    assert!(spread > 1e-9, "the seeds gave the same run");
}

#[test]
fn bad_requests_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let s = repo().join("scenarios/paper-exp-sine.toml");
    let s = s.to_str().unwrap();
    for (args, expect) in [
        (
            vec!["--param", "gains.k", "--range", "0.5..0.1"],
            "LO must be below HI",
        ),
        (
            vec!["--param", "gains.k", "--range", "0.1"],
            "expected LO..HI",
        ),
        (
            vec!["--param", "gains.kk", "--range", "0.1..0.2"],
            "unknown field `kk`",
        ),
        (
            vec!["--param", "gains.k", "--range", "-1..0.2"],
            "`gains.k`: must be positive",
        ),
    ] {
        let mut a = vec!["tune", s];
        a.extend(args);
        a.extend(["--out", out.to_str().unwrap()]);
        let o = usde(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(expect),
            "{expect}: {err}"
        );
        assert!(!out.exists());
    }
    let only = tmp.path().join("only.toml");
    fs::write(
        &only,
        fs::read_to_string(s).unwrap().replace(
            "controllers = [\"pd\", \"ndo\", \"usde\", \"mude\", \"gmo\"]",
            "controllers = [\"usde\"]",
        ),
    )
    .unwrap();
    let o = tune(
        &only,
        "gains.sigma",
        "1..100",
        &out,
        &["--controller", "ndo"],
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not list `ndo`"));
}
