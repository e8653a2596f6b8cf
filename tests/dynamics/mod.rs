//! Integration tests: dynamics.
//!
//! An independent check of `biped-dynamics`' physics: a reference implementation written
//! from the model specification alone (`reference`), compared with the hand-derived terms
//! (`lagrangian`), the impact maps (`impacts`), the continuous motion, the initial
//! condition and the located events (`motion`), and a closed-form 2-DOF round-foot
//! compass walker (`compass`).

mod compass;
mod impacts;
mod lagrangian;
mod motion;
mod params;
mod reference;
mod revision4;
mod strategies;
