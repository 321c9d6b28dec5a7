//! Options several commands share, spelled the same everywhere.
