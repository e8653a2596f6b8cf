//! `qpdw animate`: one recorded walk as an animated SVG or HTML viewer.

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::{commands, io};

use crate::args::{AnimateArgs, tau_of};
use crate::output::note_learned;

/// `qpdw animate`: one recorded walk as an animated SVG or HTML viewer (or both),
/// staged in `staged` for the directory of `layout`.
pub(crate) fn animate(
    params: &ModelParams,
    a: &AnimateArgs,
    seed: u64,
    out: &std::path::Path,
    layout: &commands::AnimateLayout,
    staged: &io::StagedDir,
    o: &mut String,
) -> Result<()> {
    let request = commands::AnimateRequest {
        variant: a.variant.variant(),
        theta: a.theta,
        omega: a.omega,
        tau: a.tau.as_deref().map(tau_of).transpose()?,
        seed,
        disturb_steps: a.disturb_steps.clone(),
        max_steps: a.max_steps,
        speed: a.speed,
        fps: a.fps,
        title: a.title.clone(),
    };
    let r = commands::animate(params, &request, &layout.staged(staged.path()))?;
    note_learned(&r.tau);
    let anim = &r.animation;
    writeln!(
        o,
        "{} steps ({}), {:.3} m in {:.2} s",
        anim.steps_walked, anim.outcome, anim.distance, anim.end_time
    )?;
    for (path, bytes) in &r.files {
        // The path as the user named it.
        let shown = match layout.file {
            Some(_) => out.to_path_buf(),
            None => staged.final_path(path),
        };
        writeln!(
            o,
            "wrote {} ({:.0} kB)",
            shown.display(),
            *bytes as f64 / 1000.0
        )?;
    }
    Ok(())
}
