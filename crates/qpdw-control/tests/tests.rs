//! Integration tests of `qpdw-control` (the crate's one test binary).
//!
//! 1. `switches`: every phase switch happens exactly at its defining condition (foot
//!    pass, swing down, hip pulse end, disturbance window, Flex ending at once after a
//!    stumble, `begin_step` on crafted observations).
//! 2. `energy`: energy balance over whole controlled steps, for random τ.
//! 3. `passive`: τ = 0 in the knee-locked variant equals `Passive` bit for bit.
//! 4. `determinism`: the same inputs give bit-identical records.
//! 5. `control_vector`: named errors, serde round trip, `check()` after deserializing.
//! 6. `env`: the pg-rl environment (reset, termination, truncation, reward eq. 8).
//! 7. `trajectory`: samples at t_k = k·dt; recording changes nothing.
//! 8. `phase_machine`: the phase machine on crafted observations (switch specs, pulse
//!    start, disturbance window, inactive switches ignored).
//! 9. `work_accuracy`: W_act and W_dist to 1e-8 (an independent reference, rtol 1e-13).

mod common;
mod control_vector;
mod determinism;
mod energy;
mod env;
mod passive;
mod phase_machine;
mod switches;
mod trajectory;
mod work_accuracy;
