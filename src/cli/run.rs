//! `swarmcade run`.

use std::process::ExitCode;

/// Options of `swarmcade run`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade run`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade run` is not built yet")
}
