//! `--controllers` chooses what the figures draw; every controller still runs. `--no-figures`
//! and `--no-csv` leave only the metrics.

mod common;

use common::{refused, run, scenario_copy};

use std::fs;
use std::path::Path;

/// paper-exp-sine, 2 s long, in `dir`.
fn short(dir: &Path) -> String {
    let file = scenario_copy(
        dir,
        "paper-exp-sine.toml",
        "s.toml",
        &[("duration = 10.0", "duration = 2.0")],
    );
    file.to_str().unwrap().to_string()
}

#[test]
fn controllers_choose_what_is_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let file = short(tmp.path());
    let out = tmp.path().join("out");
    let o = run(&file, &out, &["--controllers", "pd,usde"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.join("paper-exp-sine");
    // The USDE's figure is there, the observers' is not (none of them is drawn) ...
    assert!(dir.join("fig5-lumped-estimate.png").exists());
    assert!(!dir.join("fig6-disturbance-estimate.png").exists());
    // ... and the tracking figures draw two lines per panel, not five (text is drawn as glyph
    // outlines, so the SVG's polylines are counted: fewer than with every controller).
    let lines = |dir: &Path| {
        fs::read_to_string(dir.join("fig8-tracking-error.svg"))
            .unwrap()
            .matches("<polyline")
            .count()
    };
    let all = tmp.path().join("all");
    assert!(run(&file, &all, &[]).status.success());
    let (some, every) = (lines(&dir), lines(&all.join("paper-exp-sine")));
    assert!(some < every, "{some} {every}");
    // Every controller still ran.
    for c in ["pd", "ndo", "usde", "mude", "gmo"] {
        assert!(dir.join(format!("{c}.csv")).exists(), "{c}");
    }
    let o = run(&file, &out, &["--controllers", "kalman"]);
    refused(&o, &["[possible values: pd, ndo, usde, mude, gmo]"]);
}

#[test]
fn no_figures_and_no_csv_write_only_the_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let file = short(tmp.path());
    let out = tmp.path().join("out");
    let o = run(&file, &out, &["--no-figures", "--no-csv"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    assert_eq!(names, ["metrics.json", "metrics.md"]);
}
