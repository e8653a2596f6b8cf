//! Integration tests of `pg-rl` (the crate's one test binary).

mod config;
mod critic;
mod episode;
mod learning;
mod normal;
mod persist;
mod policy;
mod schedule;
mod selection;
mod steering;
mod training;
mod update;
