//! `swarmcade check`: verifies a show file with the independent verifier. Prints a short
//! summary, the first breaches (one line each) and the verdict line last; exits 0 when clean,
//! 1 on any breach (and 2, through `main`, when the file cannot be read).

use crate::verify::{VerifyOptions, verify};
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `swarmcade check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The show file (`swarmcade.show` JSON, see docs/show-format.md).
    pub file: PathBuf,
    /// Print at most this many breach lines.
    #[arg(long, default_value_t = 20)]
    pub max_lines: usize,
}

/// Runs `swarmcade check`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    // The error's own message already names the file, line and field (and its cause), so it
    // goes on without its source chain, which main would print a second time.
    let show = crate::export::read_show(&args.file).map_err(|e| anyhow::anyhow!("{e}"))?;
    let report = verify(&show, &VerifyOptions::default());
    println!("file: {}", args.file.display());
    println!("{}", report.summary());
    for b in report.breaches.iter().take(args.max_lines) {
        println!("{b}");
    }
    let total = report.counts.total();
    let shown = report.breaches.len().min(args.max_lines);
    if total > shown {
        println!("… and {} more breaches", total - shown);
    }
    println!("{}", report.verdict_line());
    Ok(if report.is_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
