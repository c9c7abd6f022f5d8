//! Reading a scenario file (the library never touches the file system).

use anyhow::Context;
use flexarm::scenario::Scenario;
use std::path::Path;

/// Reads and validates the scenario at `path`; without a path, the paper's default.
///
/// # Errors
/// An unreadable file (with its path), or the scenario's diagnostic.
pub fn scenario(path: Option<&Path>) -> anyhow::Result<Scenario> {
    let Some(path) = path else {
        return Ok(Scenario::paper_default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file `{}`", path.display()))?;
    Ok(Scenario::from_toml_str(&text, &path.display().to_string())?)
}
