//! The file formats of an animation and [`render`], the pure function from an
//! [`Animation`] to a file's text in one of them ([`super::svg`], [`super::html`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::options::RenderOptions;
use super::recording::Animation;
use super::{html, svg};
use crate::ExperimentError;

/// The file format of an animation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// Animated SVG (SMIL), plays in a browser and inside Markdown.
    Svg,
    /// Single-file HTML viewer with controls and the return plot.
    Html,
}

impl Format {
    /// The format named by a file's extension (`.svg` or `.html`/`.htm`).
    pub fn from_path(path: &Path) -> Result<Format, ExperimentError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("html" | "htm") => Ok(Format::Html),
            _ => Err(ExperimentError::Config {
                field: "out",
                reason: format!("{}: expected a .svg or .html file", path.display()),
            }),
        }
    }
}

/// The animation's file text in `format`.
pub fn render(
    anim: &Animation,
    format: Format,
    options: &RenderOptions,
) -> Result<String, ExperimentError> {
    match format {
        Format::Svg => svg::to_svg(anim, options),
        Format::Html => html::to_html(anim, options),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(
            Format::from_path(Path::new("a/b.SVG")).unwrap(),
            Format::Svg
        );
        assert_eq!(
            Format::from_path(Path::new("b.html")).unwrap(),
            Format::Html
        );
        assert!(Format::from_path(Path::new("b.png")).is_err());
        assert!(Format::from_path(Path::new("b")).is_err());
    }
}
