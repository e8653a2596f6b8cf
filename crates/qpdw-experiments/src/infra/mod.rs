//! Infrastructure: files (atomic writes, staged directories, the output lock, bounded
//! reads, the duplicate-key JSON reader, CSV), input limits, messages, progress bars and
//! statistics. Every layer above uses them; they name no experiment.

pub mod io;
pub mod limits;
pub mod message;
pub mod progress;
pub mod stats;
