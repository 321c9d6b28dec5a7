//! `swarmcade games`.

use std::process::ExitCode;

/// Options of `swarmcade games`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade games`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade games` is not built yet")
}
