//! Watching a walk: an animated SVG ([`svg::to_svg`]) and a single-file HTML viewer
//! ([`html::to_html`]) of any run, drawn from an [`Animation`] recorded from the
//! integrator's dense output ([`record`]).
//!
//! One concept per file, in layers: `recording` simulates and records (compute: the
//! [`AnimationSpec`], the [`Animation`] and its frames, [`record`]); rendering turns a
//! recording into a file's text: `options` ([`RenderOptions`]), the formats [`svg`] and
//! [`html`], and `format` ([`Format`], [`render`], which picks one); `output` writes the
//! files ([`save`], [`save_all`], [`save_pair`]), the only part that touches the file
//! system. The recording names no renderer.

mod format;
pub mod html;
mod options;
mod output;
mod recording;
pub mod svg;

pub use self::format::{Format, render};
pub use self::options::RenderOptions;
pub use self::output::{save, save_all, save_pair};
pub use self::recording::{
    Animation, AnimationSpec, Frame, Geometry, LegPoints, PushWindow, StepMark, record,
};
