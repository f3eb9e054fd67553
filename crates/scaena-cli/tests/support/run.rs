//! Running the real binary, for the integration tests (not in
//! `mod.rs`: the unit tests of the output staging include that one, and
//! only integration tests know where the binary is).

use std::path::Path;
use std::process::{Command, Output};

/// `scaena ARGS` run in `dir`.
pub fn scaena(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scaena"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run scaena")
}
