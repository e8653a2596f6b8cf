//! The root package's integration tests: the ones that cross crates (the controller on
//! the dynamics, learning on the walker, experiments). Each crate carries the tests of
//! its own API in its own `tests/` folder, as one binary (one binary per crate keeps
//! link time low on 2-core CI).

mod experiments;
mod module_graph;
mod revision4;
