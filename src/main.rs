//! The `swarmcade` command line: plan, fly, check, render and export drone-swarm games.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            // One line: the error and its causes, never a panic trace.
            let mut message = format!("error: {e}");
            for cause in e.chain().skip(1) {
                message.push_str(&format!(": {cause}"));
            }
            eprintln!("{message}");
            std::process::ExitCode::from(2)
        }
    }
}
