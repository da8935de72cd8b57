//! The `usde` command as a library: its argument parsing ([`args`]) and the `dynamics`
//! subcommand ([`dynamics`]), which the fuzz target drives; `rt-bench`'s engine ([`rt`]);
//! the binary (`main.rs`) adds the scenario runs, outputs and figures.

pub mod args;
pub mod dynamics;
pub mod rt;
