//! `--controllers` chooses what the figures draw; every controller still runs.

use std::fs;
use std::path::Path;
use std::process::Command;

#[test]
fn controllers_choose_what_is_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-exp-sine.toml");
    let text = fs::read_to_string(&scenario)
        .unwrap()
        .replace("duration = 10.0", "duration = 2.0");
    let file = tmp.path().join("s.toml");
    fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_usde"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--controllers",
            "pd,usde",
        ])
        .output()
        .unwrap();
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
    assert!(Command::new(env!("CARGO_BIN_EXE_usde"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            all.to_str().unwrap()
        ])
        .status()
        .unwrap()
        .success());
    assert!(
        lines(&dir) < lines(&all.join("paper-exp-sine")),
        "{} {}",
        lines(&dir),
        lines(&all.join("paper-exp-sine"))
    );
    // Every controller still ran.
    for c in ["pd", "ndo", "usde", "mude", "gmo"] {
        assert!(dir.join(format!("{c}.csv")).exists(), "{c}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_usde"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--controllers",
            "kalman",
        ])
        .output()
        .unwrap();
    assert!(
        !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("expected pd, ndo, usde, mude or gmo")
    );
}

#[test]
fn no_figures_and_no_csv_write_only_the_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-exp-sine.toml");
    let text = fs::read_to_string(&scenario)
        .unwrap()
        .replace("duration = 10.0", "duration = 2.0");
    let file = tmp.path().join("s.toml");
    fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_usde"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-figures",
            "--no-csv",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    assert_eq!(names, ["metrics.json", "metrics.md"]);
}
