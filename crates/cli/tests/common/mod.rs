//! What the binary's tests share: running it, the repository, and edited copies of the shipped
//! scenarios.

#![allow(dead_code)] // each test file uses some of these

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `usde` binary with `args`.
pub fn usde(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_usde"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `usde run` of the scenario `file` into `out`, with `extra` flags.
pub fn run(file: &str, out: &Path, extra: &[&str]) -> Output {
    let mut all = vec!["run", file, "--out", out.to_str().unwrap()];
    all.extend(extra);
    usde(&all)
}

/// `usde run` of the shipped scenario `name` (in `scenarios/`) with `args`.
pub fn run_shipped(name: &str, args: &[&str]) -> Output {
    let file = repo().join("scenarios").join(name);
    let mut all = vec!["run", file.to_str().unwrap()];
    all.extend(args);
    usde(&all)
}

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped scenario `name` (in `scenarios/`) with each `(from, to)` replaced, written into
/// `dir` as `file`.
pub fn scenario_copy(dir: &Path, name: &str, file: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = fs::read_to_string(repo().join("scenarios").join(name)).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no {from:?}");
        text = text.replace(from, to);
    }
    let path = dir.join(file);
    fs::write(&path, text).unwrap();
    path
}

/// Asserts that the run `o` failed with every one of `needles` in its stderr, and that it did
/// not panic; returns the stderr.
pub fn refused(o: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "it should fail: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
    err
}
