//! `swarmcade export`.

use std::process::ExitCode;

/// Options of `swarmcade export`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade export`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade export` is not built yet")
}
