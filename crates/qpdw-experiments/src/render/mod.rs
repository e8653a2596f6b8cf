//! Render: figures (SVG) and data files drawn from result values, and the animations
//! (their recording is compute: it names no renderer). They run no experiment.

pub mod animate;
pub mod figures;
