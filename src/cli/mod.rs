//! The binary's own research commands (`sequence`, `tree`, `experiment`); the game commands
//! are [`swarmcade::app`]'s, serving the demo games as they serve any crate's.

mod experiment;
mod sequence;
mod tree;

use clap::{Parser, Subcommand};
use std::process::ExitCode;
use std::sync::Arc;
use swarmcade::game::Game;

/// Interactive drone light shows: games planned with SPICOMP, flown safely.
#[derive(Parser, Debug)]
#[command(name = "swarmcade", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    #[command(flatten)]
    Game(swarmcade::app::Command),
    /// Plan and verify a random linear show (no decisions).
    Sequence(sequence::Args),
    /// Plan and verify a random frame tree, every branch.
    Tree(tree::Args),
    /// Rerun the paper's experiments and plot them.
    Experiment(experiment::Args),
}

/// Runs the parsed command line: the game commands through [`swarmcade::app::App`].
pub fn run(cli: Cli, games: Vec<Arc<dyn Game>>) -> ExitCode {
    let result = match cli.command {
        Command::Game(command) => return swarmcade::app::App::new(games).execute(command),
        Command::Sequence(a) => sequence::run(a),
        Command::Tree(a) => tree::run(a),
        Command::Experiment(a) => experiment::run(a),
    };
    result.unwrap_or_else(|e| swarmcade::app::report_error(&*e))
}
