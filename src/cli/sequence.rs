//! `swarmcade sequence`.

use std::process::ExitCode;

/// Options of `swarmcade sequence`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade sequence`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade sequence` is not built yet")
}
