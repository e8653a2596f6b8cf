//! Integration tests of `gait-analysis` (the crate's one test binary): the Poincaré section and
//! map, fixed points and multipliers, continuation, basins, the model walker's gaits, and
//! the validation ladder against the published walkers.

mod attractor;
mod basin;
mod card;
mod continuation;
mod map;
mod references;
