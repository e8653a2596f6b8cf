//! Compute: every experiment as a function from settings to a serializable result. They
//! write and draw nothing, and name no module of `render`, `commands` or `report`
//! (tests/module_graph.rs holds them to it).

pub mod adapt;
pub mod analysis;
pub mod baselines;
pub mod cost;
pub mod energy_front;
pub mod evaluation;
pub mod learning;
pub mod learning_summary;
pub mod reward_landscape;
pub mod simulate;
pub mod stability;
pub mod stage1;
pub mod walks;
