//! `swarmcade export`: a show file to Skybrush (`.skyc`) or a CSV zip, with take-off and landing.

use crate::export::{
    CsvOptions, ExportSummary, FlightOptions, SkycOptions, read_show, write_csv_zip, write_skyc,
};
use anyhow::Context as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// The file formats `swarmcade export` writes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Skybrush show file (a ZIP holding `show.json`), read by Skybrush Viewer and flown by Live.
    Skyc,
    /// A ZIP of one CSV per drone: time (ms), x, y, z (m), red, green, blue.
    Csv,
}

/// Options of `swarmcade export`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The show file to export (`swarmcade.show` JSON).
    pub show: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Output file (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Export the show alone, without take-off from and landing on the ground grid.
    #[arg(long)]
    pub no_takeoff: bool,
    /// CSV samples per second (besides a row at every waypoint and light change).
    #[arg(long, default_value_t = 10.0, value_name = "HZ")]
    pub sample_rate: f64,
    /// Show title (`.skyc` `meta.title`); defaults to the show file's name.
    #[arg(long)]
    pub title: Option<String>,
}

/// Runs `swarmcade export`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let show = read_show(&args.show)?;
    let flight = (!args.no_takeoff).then(FlightOptions::default);
    let started = std::time::Instant::now();
    let summary = match args.format {
        Format::Skyc => {
            let title = args.title.clone().or_else(|| {
                args.show
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
            });
            write_skyc(&show, &args.out, &SkycOptions { title, flight })
        }
        Format::Csv => write_csv_zip(
            &show,
            &args.out,
            &CsvOptions {
                sample_rate: args.sample_rate,
                flight,
            },
        ),
    }
    .with_context(|| format!("exporting {}", args.show.display()))?;
    print_summary(&args, &summary, started.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

fn print_summary(args: &Args, s: &ExportSummary, seconds: f64) {
    let g = &s.segments;
    let what = match args.format {
        Format::Skyc => format!(
            "{} trajectory points, {} light program bytes",
            s.points, s.light_bytes
        ),
        Format::Csv => format!("{} rows at {} Hz", s.points, args.sample_rate),
    };
    println!(
        "wrote {}: {} drones, {:.1} s ({:.1} kB, {what}) in {:.2} s",
        args.out.display(),
        s.drones,
        s.duration,
        s.bytes as f64 / 1e3,
        seconds
    );
    if args.no_takeoff {
        println!(
            "  show {:.2}–{:.2} s (no take-off or landing: the file starts in the air)",
            g.show[0], g.show[1]
        );
    } else {
        println!(
            "  take-off {:.2}–{:.2} s, show {:.2}–{:.2} s, landing {:.2}–{:.2} s; show time t is file time t + {:.2} s",
            g.takeoff[0],
            g.takeoff[1],
            g.show[0],
            g.show[1],
            g.landing[0],
            g.landing[1],
            g.clock_offset
        );
    }
    println!(
        "  highest {:.1} m, fastest {:.2} m/s horizontally, {:.2} m/s vertically",
        s.max_altitude, s.max_speed_xy, s.max_speed_z
    );
}
