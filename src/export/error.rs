//! The error type of the exporters.

use super::ShowFileError;
use std::path::PathBuf;
use thiserror::Error;

/// The most drones Skybrush's Viewer accepts in one `.skyc` file.
pub const SKYBRUSH_MAX_DRONES: usize = 5_000;

/// Why a show could not be exported. Every variant carries the numbers that explain it.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExportError {
    /// The show has more drones than Skybrush's Viewer loads from one file.
    #[error("Skybrush's Viewer accepts at most 5,000 drones per file; this show has {drones}")]
    TooManyDrones {
        /// Drones in the show.
        drones: usize,
        /// The limit, [`SKYBRUSH_MAX_DRONES`].
        max: usize,
    },
    /// A show without drones has nothing to fly.
    #[error("the show has no drones")]
    NoDrones,
    /// A drone of the first or last formation is below the ground, so no take-off or landing
    /// can reach it.
    #[error("drone d{drone} is at z = {z} m at t = {t} s, below the ground (z = 0)")]
    BelowGround {
        /// Index of the drone.
        drone: usize,
        /// Its altitude.
        z: f32,
        /// The show time.
        t: f64,
    },
    /// An option is out of its range.
    #[error("{name} = {value}: {message}")]
    BadOption {
        /// The option's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        message: &'static str,
    },
    /// Light bytecode that does not decode.
    #[error("light program, byte {offset}: {message}")]
    BadLightProgram {
        /// Byte offset of the problem.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// The output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The ZIP container could not be written.
    #[error("writing {entry} into the ZIP archive: {source}")]
    Zip {
        /// The archive entry being written.
        entry: String,
        /// The ZIP library's error.
        source: zip::result::ZipError,
    },
    /// The show file could not be read or written.
    #[error(transparent)]
    ShowFile(#[from] ShowFileError),
}
