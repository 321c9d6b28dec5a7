//! `swarmcade games`: the games, one per line.

use std::process::ExitCode;

/// Options of `swarmcade games`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `swarmcade games`: each game's name, then a one-line description.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    for game in crate::games::all() {
        println!("{:<10} {}", game.name(), game.description());
    }
    Ok(ExitCode::SUCCESS)
}
