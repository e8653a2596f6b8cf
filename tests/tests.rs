//! The workspace's one integration-test binary (one binary keeps link time low on 2-core CI).
//! Each module belongs to one crate's concern.

mod control;
mod dynamics;
mod experiments;
mod gait;
mod rl;
