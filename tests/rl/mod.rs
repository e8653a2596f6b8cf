//! Integration tests: rl (the `pg-rl` crate).

mod config;
mod critic;
mod episode;
mod learning;
mod normal;
mod persist;
mod policy;
mod schedule;
mod selection;
mod update;
