//! Show files: the versioned JSON format other tools read (`docs/show-format.md`), and exports
//! to real drone-show software. This module converts between files and the in-memory
//! [`crate::model::Show`]; it decides nothing about how a show is planned.

mod show_file;

pub use show_file::{
    FORMAT_NAME, FORMAT_VERSION, ShowFileError, read_show, show_from_json, show_to_json, write_show,
};

mod csv;
mod error;
mod flight;
mod lights;
mod skyc;

pub use csv::{CsvOptions, csv_zip_bytes, write_csv_zip};
pub use error::{ExportError, SKYBRUSH_MAX_DRONES};
pub use flight::{
    FlightOptions, SKYBRUSH_VERTICAL_SPEED, Segments, complete_flight, with_takeoff_and_landing,
    without_takeoff_and_landing,
};
pub use lights::{
    FRAMES_PER_SECOND, LightProgram, LightSegment, decode_lights, encode_lights, frame_at,
    read_leb128, write_leb128,
};
pub use skyc::{
    ExportSummary, SkycOptions, skybrush_to_world, skyc_bytes, world_to_skybrush, write_skyc,
};
