//! `games`: the games, one per line, each with its keys.

use std::process::ExitCode;

/// Options of `games`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `games`: each game's name, a one-line description, then the keys that play it.
pub fn run(app: &super::App, _args: Args) -> anyhow::Result<ExitCode> {
    for game in app.games() {
        let keys: Vec<String> = game
            .key_bindings()
            .iter()
            .map(|b| format!("{} {}", b.key, b.option))
            .collect();
        println!(
            "{:<10} {}\n{:<10} keys: {}",
            game.name(),
            game.description(),
            "",
            if keys.is_empty() {
                "none (the game plays itself)".to_string()
            } else {
                keys.join(", ")
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}
