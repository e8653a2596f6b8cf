//! Integration tests of `biped-dynamics` (the crate's one test binary).
//!
//! An independent check of `biped-dynamics`' physics: a reference implementation written
//! from the model specification alone (`reference`), compared with the hand-derived terms
//! (`lagrangian`), the impact maps (`impacts`), the continuous motion, the initial
//! condition and the located events (`motion`), and a closed-form 2-DOF round-foot
//! compass walker (`compass`); the option checks and small value types of the
//! simulator (`options`); the observer contract and a dip inside one integrator step
//! (`observer`); where the guards fire (`guards`), the knee modes (`knees`) and the chattering
//! checks (`chatter`).

mod chatter;
mod compass;
mod grazing;
mod guards;
mod impacts;
mod knees;
mod lagrangian;
mod motion;
mod observer;
mod options;
mod params;
mod reference;
mod strategies;
