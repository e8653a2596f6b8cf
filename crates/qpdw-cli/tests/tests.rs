//! The `qpdw` binary's tests (one test binary): its scripting interface and exit
//! statuses (`cli`), its input contract under generated hostile input
//! (`hostile_props`), output failures and concurrent runs (`outputs`), and forged or
//! symlinked checkpoints (`forged`), and one gait finder behind `limit-cycle`, `basin`
//! and the stability study (`gaits`).

mod cli;
mod forged;
mod gaits;
mod hostile_props;
mod outputs;
