//! The whole command line for a set of games, as a library: an outside crate's `main` hands
//! its games to [`main`] (or an [`App`]) and gets `games`, `play`, `run`, `screenshot`,
//! `record`, `export` and `check` for them, with the flags, defaults and output of the
//! `swarmcade` binary — which is itself this module serving the demo games.
//!
//! ```no_run
//! use std::sync::Arc;
//! use swarmcade::prelude::*;
//! # struct MyGame;
//! # impl Game for MyGame {
//! #     fn name(&self) -> &'static str { "mine" }
//! #     fn title(&self) -> &'static str { "Mine" }
//! #     fn description(&self) -> &'static str { "a game" }
//! #     fn canvas_size(&self) -> (u32, u32) { (8, 8) }
//! #     fn default_drones(&self) -> usize { 20 }
//! #     fn init(&self, _world: &mut World) {}
//! #     fn decision(&self, _world: &World) -> Option<Decision> { None }
//! #     fn update(&self, _world: &mut World, _chosen: Option<&'static str>) {}
//! #     fn key_bindings(&self) -> Vec<KeyBinding> { Vec::new() }
//! # }
//! fn main() -> std::process::ExitCode {
//!     swarmcade::app::main(vec![Arc::new(MyGame)])
//! }
//! ```
//!
//! Errors: the commands are command-line code and use `anyhow` inside this module only; the
//! public functions print an error as one line (`error: …` with its causes) and return exit
//! status 2, so no `anyhow` type appears in this module's API.

mod check;
mod common;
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
#[cfg(feature = "render")]
mod view;

pub use common::{
    DEFAULT_TREE_LIMIT, DEFAULT_TRIAL_MAX, DEFAULT_WORK_BUDGET, MAX_DRONES, counts_by_key,
    percentiles, print_troubled_tick,
};
#[cfg(feature = "render")]
pub use view::{SCREENSHOT_OFFSET_S, audience_camera, view_bounds};

use crate::game::Game;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;
use std::sync::Arc;

/// Runs the command line (`std::env::args`) for these games: parses it, runs the command,
/// prints any error as one line. The whole `main` of a game crate.
pub fn main(games: Vec<Arc<dyn Game>>) -> ExitCode {
    App::new(games).main()
}

/// Keeps GPU start-up quiet on machines without a Wayland session (ssh, containers, CI).
///
/// Mesa's Vulkan device-select layer asks Wayland for the default GPU whenever an instance is
/// created, and where `XDG_RUNTIME_DIR` is unset libwayland prints "error: XDG_RUNTIME_DIR is
/// invalid or not set in the environment" though nothing failed. Without that directory there
/// is no Wayland display to ask, so the layer is switched off (`NODEVICE_SELECT=1`); wgpu
/// still chooses the adapter. Left alone where the user steers the layer (`NODEVICE_SELECT`,
/// `DRI_PRIME`, `MESA_VK_DEVICE_SELECT`). [`App::main`] calls it; a `main` of its own calls it
/// first, before any thread starts (it sets an environment variable).
#[allow(unsafe_code)]
pub fn quiet_gpu_probe() {
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR");
    let wayland_possible = runtime_dir.is_some_and(|dir| std::path::Path::new(&dir).is_dir());
    let user_steers = ["NODEVICE_SELECT", "DRI_PRIME", "MESA_VK_DEVICE_SELECT"]
        .iter()
        .any(|name| std::env::var_os(name).is_some());
    if cfg!(all(feature = "render", target_os = "linux")) && !wayland_possible && !user_steers {
        // SAFETY: called at the start of `main`, before any other thread exists, so nothing
        // reads the environment while it changes.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

/// A set of games and the command line that serves them.
#[derive(Clone)]
pub struct App {
    games: Vec<Arc<dyn Game>>,
}

/// Interactive drone light shows: games planned with SPICOMP, flown safely.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The game commands. A binary with commands of its own can flatten this enum into its own
/// `clap` subcommands and hand the parsed value to [`App::execute`].
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Play a game in a window with the keyboard.
    Play(play::Args),
    /// Play a game headless (scripted or autoplayed) and report planning figures.
    Run(run::Args),
    /// List the games, each with its keys.
    Games(games::Args),
    /// Render one moment of a game to a PNG, offscreen.
    Screenshot(screenshot::Args),
    /// Render a game to a video (mp4, gif) or PNG frames, offscreen.
    Record(record::Args),
    /// Verify a show file: separation, speed, rendered frames, lights; non-zero exit on a breach.
    Check(check::Args),
    /// Export a show file to drone-show software formats.
    Export(export::Args),
}

impl App {
    /// The command line for these games, listed by `games` in this order.
    pub fn new(games: Vec<Arc<dyn Game>>) -> App {
        App { games }
    }

    /// The games served.
    pub fn games(&self) -> &[Arc<dyn Game>] {
        &self.games
    }

    /// Parses `std::env::args` and runs the command; see [`main`]. Call it at the start of the
    /// process, before any thread starts (see [`quiet_gpu_probe`]).
    pub fn main(&self) -> ExitCode {
        quiet_gpu_probe();
        self.main_from(std::env::args_os())
    }

    /// Parses the given arguments (the first is the program name) and runs the command. Help,
    /// version and usage errors print as `clap` prints them.
    pub fn main_from<I, T>(&self, args: I) -> ExitCode
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
        // Usage lines name the program that runs, not the library.
        let program = args
            .first()
            .and_then(|a| std::path::Path::new(a).file_stem())
            .map_or("swarmcade".to_string(), |s| {
                s.to_string_lossy().into_owned()
            });
        let program: &'static str = Box::leak(program.into_boxed_str());
        let parsed = Cli::command()
            .name(program)
            .bin_name(program)
            .try_get_matches_from(args)
            .and_then(|m| Cli::from_arg_matches(&m));
        match parsed {
            Ok(cli) => self.execute(cli.command),
            Err(e) => {
                let _ = e.print();
                ExitCode::from(e.exit_code().clamp(0, 255) as u8)
            }
        }
    }

    /// Runs a parsed command: its exit status (0 done, 1 a verifier breach, 2 an error, printed
    /// as one line on stderr).
    pub fn execute(&self, command: Command) -> ExitCode {
        let result = match command {
            Command::Play(a) => play::run(self, a),
            Command::Run(a) => run::run(self, a),
            Command::Games(a) => games::run(self, a),
            Command::Screenshot(a) => screenshot::run(self, a),
            Command::Record(a) => record::run(self, a),
            Command::Check(a) => check::run(a),
            Command::Export(a) => export::run(a),
        };
        match result {
            Ok(code) => code,
            Err(e) => report_error(&*e),
        }
    }

    /// The game called `name`; with `drones`, sized for that swarm where the game's scene
    /// scales ([`Game::resized`]). The error lists the names there are.
    fn find_game(&self, name: &str, drones: Option<usize>) -> anyhow::Result<Arc<dyn Game>> {
        let Some(game) = self.games.iter().find(|g| g.name() == name) else {
            let names: Vec<&str> = self.games.iter().map(|g| g.name()).collect();
            anyhow::bail!("no game called `{name}` (games: {})", names.join(", "))
        };
        Ok(drones
            .and_then(|n| game.resized(n))
            .unwrap_or_else(|| game.clone()))
    }
}

/// Prints an error and its causes as one line on stderr (`error: …`), each thing once, and
/// returns exit status 2: how every swarmcade command reports a failure.
pub fn report_error(error: &(dyn std::error::Error + 'static)) -> ExitCode {
    let mut message = format!("error: {error}");
    let mut cause = error.source();
    while let Some(c) = cause {
        let text = c.to_string();
        // Some errors already quote their source; say each thing once.
        if !message.contains(&text) {
            message.push_str(&format!(": {text}"));
        }
        cause = c.source();
    }
    eprintln!("{message}");
    ExitCode::from(2)
}
