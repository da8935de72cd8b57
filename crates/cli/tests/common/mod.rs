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
