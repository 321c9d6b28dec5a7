//! `swarmcade play`.

use std::process::ExitCode;

/// Options of `swarmcade play`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade play`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`swarmcade play` is not built yet")
}
