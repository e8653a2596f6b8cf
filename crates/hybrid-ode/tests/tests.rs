//! The crate's one integration-test binary (one binary keeps link time low).

mod grazing_resolution;
mod hybrid_systems;
mod integrator;
mod kinked_quadrature;
