//! Integration tests: games.
