//! Animation files: record once, render in each format and write atomically.

use std::path::{Path, PathBuf};

use biped_dynamics::ModelParams;

use super::format::{Format, render};
use super::options::RenderOptions;
use super::recording::{Animation, AnimationSpec, record};
use crate::ExperimentError;
use crate::infra::io;

/// Records `spec`, renders it in the format of `path`'s extension and writes it
/// atomically. Returns the animation and the file's size in bytes.
pub fn save(
    params: &ModelParams,
    spec: &AnimationSpec,
    options: &RenderOptions,
    path: &Path,
) -> Result<(Animation, usize), ExperimentError> {
    let format = Format::from_path(path)?;
    options.validate()?;
    let anim = record(params, spec)?;
    let text = render(&anim, format, options)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        io::ensure_dir(dir)?;
    }
    io::write_text_atomic(path, &text)?;
    Ok((anim, text.len()))
}

/// As [`save`] for `out` a `.svg` or `.html` file; for a directory (a path without an
/// extension, or an existing directory; other extensions are an error),
/// writes both `out/animation.svg` and `out/animation.html` from one recording.
/// Returns the animation and every file written with its size in bytes.
pub fn save_all(
    params: &ModelParams,
    spec: &AnimationSpec,
    options: &RenderOptions,
    out: &Path,
) -> Result<(Animation, Vec<(PathBuf, usize)>), ExperimentError> {
    options.validate()?;
    let targets = match Format::from_path(out) {
        Ok(f) => vec![(out.to_path_buf(), f)],
        // A file name with another extension is a mistake, not a directory.
        Err(e) if out.extension().is_some() && !out.is_dir() => return Err(e),
        Err(_) => vec![
            (out.join("animation.svg"), Format::Svg),
            (out.join("animation.html"), Format::Html),
        ],
    };
    let anim = record(params, spec)?;
    let written = write_targets(&anim, options, targets)?;
    Ok((anim, written))
}

/// Records `spec` once and writes both `dir/name.svg` and `dir/name.html`. Returns the
/// animation and the files written with their sizes in bytes.
pub fn save_pair(
    params: &ModelParams,
    spec: &AnimationSpec,
    options: &RenderOptions,
    dir: &Path,
    name: &str,
) -> Result<(Animation, Vec<(PathBuf, usize)>), ExperimentError> {
    options.validate()?;
    let anim = record(params, spec)?;
    let targets = vec![
        (dir.join(format!("{name}.svg")), Format::Svg),
        (dir.join(format!("{name}.html")), Format::Html),
    ];
    let written = write_targets(&anim, options, targets)?;
    Ok((anim, written))
}

fn write_targets(
    anim: &Animation,
    options: &RenderOptions,
    targets: Vec<(PathBuf, Format)>,
) -> Result<Vec<(PathBuf, usize)>, ExperimentError> {
    let mut written = Vec::new();
    for (path, format) in targets {
        let text = render(anim, format, options)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            io::ensure_dir(dir)?;
        }
        io::write_text_atomic(&path, &text)?;
        written.push((path, text.len()));
    }
    Ok(written)
}
