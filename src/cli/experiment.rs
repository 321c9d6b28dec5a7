//! `swarmcade experiment`.

use std::process::ExitCode;

/// Options of `swarmcade experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade experiment`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade experiment` is not built yet")
}
