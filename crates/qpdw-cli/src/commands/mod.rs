//! One module per command group: each runs its subcommands through the library
//! (`qpdw_experiments::commands`, `simulate`, `report`) and appends what they print.

pub(crate) mod adapt;
pub(crate) mod analysis;
pub(crate) mod animate;
pub(crate) mod energy;
pub(crate) mod paper;
pub(crate) mod report;
pub(crate) mod simulate;
pub(crate) mod train;
pub(crate) mod walks;

/// The preset named `name`, or an error listing every preset.
pub(crate) fn preset(name: &str) -> anyhow::Result<qpdw_experiments::learning::Preset> {
    use anyhow::Context as _;
    use qpdw_experiments::learning::Preset;
    Preset::from_name(name).with_context(|| {
        format!(
            "unknown preset `{name}` (one of: {})",
            Preset::ALL.map(|p| p.name()).join(", ")
        )
    })
}
