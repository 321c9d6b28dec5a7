//! Show files: the versioned JSON format other tools read (`docs/show-format.md`), and exports
//! to real drone-show software. This module converts between files and the in-memory
//! [`crate::model::Show`]; it decides nothing about how a show is planned.

mod show_file;

pub use show_file::{
    FORMAT_NAME, FORMAT_VERSION, ShowFileError, read_show, show_from_json, show_to_json,
    write_show,
};
