//! `swarmcade record`.

use std::process::ExitCode;

/// Options of `swarmcade record`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade record`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade record` is not built yet")
}
