//! The `qpdw` binary's tests (one test binary): its scripting interface and exit
//! statuses (`cli`), its input contract under generated hostile input
//! (`hostile_props`), output failures and concurrent runs (`outputs`), and forged or
//! symlinked checkpoints (`forged`).

mod cli;
mod forged;
mod hostile_props;
mod outputs;
