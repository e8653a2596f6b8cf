//! # qpdw-py
//!
//! The extension module `qpdw._qpdw` of the Python package `qpdw` (see `python/` and
//! `docs/python.md`): a thin PyO3 layer over [`qpdw_control`]. The Gymnasium classes
//! are written in Python on top of:
//!
//! - `WalkerCore`: one environment ([`core::EnvCore`]): reset to (θ, ω), step under τ;
//! - `VectorCore`: `num_envs` of them, stepped on a rayon pool with the GIL released
//!   ([`core::step_batch`]);
//! - `simulate`: the `qpdw simulate` run, the experiments crate's own
//!   ([`qpdw_experiments::simulate::walk`]);
//! - `train`: the `qpdw train --json` run with learner options ([`train::train_json`]),
//!   the Rust side of `qpdw.train` and `qpdw.sweep`.
//!
//! Every error becomes a Python exception: `ValueError` for invalid input (naming the
//! field), `RuntimeError` for misuse (stepping an ended episode) and numerical
//! breakdowns outside an environment.
//!
//! The Python glue is behind the feature `python` (which `python/pyproject.toml` asks
//! maturin for), so that the workspace builds and tests without a Python installation;
//! [`core`], [`bounds`] and [`train`] are the Python-free logic that `cargo test`
//! covers.

pub mod bounds;
pub mod core;
pub mod train;

#[cfg(feature = "python")]
mod args;
#[cfg(feature = "python")]
mod py;
#[cfg(feature = "python")]
mod py_params;
