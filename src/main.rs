//! The `swarmcade` command line: the demo games served by [`swarmcade::app`] exactly as an
//! outside crate's games are, plus the research commands (`sequence`, `tree`, `experiment`).

mod cli;
#[path = "../games/mod.rs"]
mod games;

use clap::Parser;

fn main() -> std::process::ExitCode {
    swarmcade::app::quiet_gpu_probe();
    cli::run(cli::Cli::parse(), games::all())
}
