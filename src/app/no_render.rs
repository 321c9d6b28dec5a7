//! Stand-in for the rendering commands in a build without the `render` feature.

use std::process::ExitCode;

/// Whatever was given; the command is refused.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
    rest: Vec<String>,
}

/// Refuses: this build has no renderer.
pub fn run(_app: &super::App, _args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!(
        "this build has no renderer: rebuild with the default features (cargo build --release) to play, take screenshots or record"
    )
}
