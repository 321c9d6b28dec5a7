//! The `swarmcade` command line: plan, fly, check, render and export drone-swarm games.

mod cli;
#[path = "../games/mod.rs"]
mod games;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            // One line: the error and its causes, never a panic trace.
            let mut message = format!("error: {e}");
            for cause in e.chain().skip(1) {
                let cause = cause.to_string();
                // Some errors already quote their source; say each thing once.
                if !message.contains(&cause) {
                    message.push_str(&format!(": {cause}"));
                }
            }
            eprintln!("{message}");
            std::process::ExitCode::from(2)
        }
    }
}
