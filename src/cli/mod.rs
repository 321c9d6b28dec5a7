//! Subcommands. Each lives in its own file with its clap `Args` and a `run` function; options
//! shared by several commands (drone count, seed, inputs, outputs) live in [`common`].

mod check;
mod common;
mod experiment;
mod export;
mod games;
#[cfg(feature = "render")]
mod play;
#[cfg(not(feature = "render"))]
#[path = "no_render.rs"]
#[allow(clippy::duplicate_mod)]
mod play;
#[cfg(feature = "render")]
mod record;
#[cfg(not(feature = "render"))]
#[path = "no_render.rs"]
#[allow(clippy::duplicate_mod)]
mod record;
mod run;
#[cfg(feature = "render")]
mod screenshot;
#[cfg(not(feature = "render"))]
#[path = "no_render.rs"]
#[allow(clippy::duplicate_mod)]
mod screenshot;
mod sequence;
mod tree;
#[cfg(feature = "render")]
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Interactive drone light shows: games planned with SPICOMP, flown safely.
#[derive(Parser, Debug)]
#[command(name = "swarmcade", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Play a game in a window with the keyboard.
    Play(play::Args),
    /// Play a game headless (scripted or autoplayed) and report planning figures.
    Run(run::Args),
    /// List the games.
    Games(games::Args),
    /// Render one moment of a game to a PNG, offscreen.
    Screenshot(screenshot::Args),
    /// Render a game to a video (mp4, gif) or PNG frames, offscreen.
    Record(record::Args),
    /// Verify a show file: separation, speed, rendered frames, lights; non-zero exit on a breach.
    Check(check::Args),
    /// Plan and verify a random linear show (no decisions).
    Sequence(sequence::Args),
    /// Plan and verify a random frame tree, every branch.
    Tree(tree::Args),
    /// Rerun the paper's experiments and plot them.
    Experiment(experiment::Args),
    /// Export a show file to drone-show software formats.
    Export(export::Args),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Play(a) => play::run(a),
        Command::Run(a) => run::run(a),
        Command::Games(a) => games::run(a),
        Command::Screenshot(a) => screenshot::run(a),
        Command::Record(a) => record::run(a),
        Command::Check(a) => check::run(a),
        Command::Sequence(a) => sequence::run(a),
        Command::Tree(a) => tree::run(a),
        Command::Experiment(a) => experiment::run(a),
        Command::Export(a) => export::run(a),
    }
}
