//! Integration tests, one binary (faster to build than one per file).

mod controller;
mod export;
mod games;
mod planner;
mod reliability;
#[cfg(feature = "render")]
mod render;
#[cfg(feature = "render")]
mod starter;
mod verify;
