//! `swarmcade screenshot`.

use std::process::ExitCode;

/// Options of `swarmcade screenshot`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade screenshot`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade screenshot` is not built yet")
}
