//! The arguments of `usde dynamics`, parsed exactly as the binary parses them (clap and usde's
//! value parsers, from `usde_cli::args`) and, when they parse, run on a shipped URDF held in
//! memory: an error or the JSON, never a panic. The input is the argument list, one argument per
//! line (the `--urdf` file is fixed: the URDF loader has its own target).
#![no_main]
use clap::Parser;
use libfuzzer_sys::fuzz_target;
use usde_cli::args::{Cli, Command};
use usde_cli::dynamics;

/// A shipped 7-joint arm, so that `--tip`, `--root` and `--lock` (on the path) have links and
/// joints to name.
const URDF: &str = include_str!("../../models/panda-like.urdf");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut args = vec!["usde", "dynamics", "--urdf", "arm.urdf"];
    args.extend(text.lines().take(64));
    let Ok(cli) = Cli::try_parse_from(&args) else {
        return;
    };
    if let Command::Dynamics {
        chain,
        q,
        qd,
        qdd,
        gravity,
        ..
    } = cli.command
    {
        let state = dynamics::State {
            q: q.0,
            qd: qd.map(|v| v.0),
            qdd: qdd.map(|v| v.0),
            gravity: gravity.0,
        };
        if let Ok((json, _)) = dynamics::run_text("arm.urdf", URDF, &chain.selection(), chain.strict, &state) {
            // What is printed is JSON without NaN (serde_json writes null for it).
            assert!(!json.contains("null"), "{json}");
        }
    }
});
