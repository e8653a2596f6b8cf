//! The `qpdw` binary's tests (one test binary): its scripting interface and exit
//! statuses (`cli`), and its input contract under generated hostile input
//! (`hostile_props`).

mod cli;
mod hostile_props;
