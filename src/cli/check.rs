//! `swarmcade check`.

use std::process::ExitCode;

/// Options of `swarmcade check`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade check`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade check` is not built yet")
}
