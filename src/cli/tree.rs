//! `swarmcade tree`.

use std::process::ExitCode;

/// Options of `swarmcade tree`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade tree`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade tree` is not built yet")
}
