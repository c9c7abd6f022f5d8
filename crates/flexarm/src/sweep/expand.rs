//! A combination's scenario: the base file's table with the varied keys set, validated.

use super::spec::*;
use crate::scenario::reader::Ctx;
use crate::scenario::Scenario;
use crate::Error;

/// A sweep ready to run: the spec and the base scenario's TOML.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The parsed sweep file.
    pub spec: SweepSpec,
    pub(super) base_table: toml::Table,
    pub(super) base_file: String,
}

impl Sweep {
    /// Combines a spec with its base scenario's text (`base_file` names it in messages).
    ///
    /// # Errors
    /// The base scenario's own parse errors (with its line and column).
    pub fn new(spec: SweepSpec, base_text: &str, base_file: &str) -> Result<Self, Error> {
        // Validate the base on its own first: its errors point into its own file.
        Scenario::from_toml_str(base_text, base_file)?;
        let base_table: toml::Table = toml::from_str(base_text)
            .map_err(|e| spec.base_error(format!("cannot read the base scenario: {e}")))?;
        Ok(Self {
            spec,
            base_table,
            base_file: base_file.to_string(),
        })
    }

    /// The scenario of combination `i`.
    ///
    /// # Errors
    /// [`Error::Scenario`] located at the varied key's value in the sweep file when the
    /// combination is invalid (e.g. a negative mass, or a spline too slow for a varied duration).
    pub fn scenario(&self, i: usize) -> Result<Scenario, Error> {
        let idx = self.spec.indices(i);
        let mut table = self.base_table.clone();
        for (a, &j) in self.spec.axes.iter().zip(&idx) {
            set_path(&mut table, &a.key, a.values[j].to_toml());
        }
        let text = toml::to_string(&table).map_err(|e| {
            self.spec
                .base_error(format!("cannot write combination {i}: {e}"))
        })?;
        let label = format!("{} (sweep combination {})", self.base_file, i + 1);
        Scenario::from_toml_str(&text, &label).map_err(|e| self.locate(e, i, &idx))
    }

    /// Re-locates a combination's scenario error at the sweep file's value that caused it.
    pub(super) fn locate(&self, e: Error, i: usize, idx: &[usize]) -> Error {
        let Error::Scenario(se) = &e else { return e };
        let ctx = Ctx {
            src: &self.spec.source,
            file: &self.spec.file,
        };
        let setting: Vec<String> = self
            .spec
            .axes
            .iter()
            .zip(idx)
            .map(|(a, &j)| format!("{} = {}", a.key, a.values[j].to_cell()))
            .collect();
        let message = format!(
            "combination {} of {} ({}) is not a valid scenario: {}",
            i + 1,
            self.spec.len(),
            setting.join(", "),
            se.message()
        );
        // The axis whose key the scenario error names (or the first axis sharing its section).
        let culprit = self
            .spec
            .axes
            .iter()
            .zip(idx)
            .find(|(a, _)| a.key == se.key())
            .or_else(|| {
                let section = se.key().split('.').next().unwrap_or("");
                self.spec
                    .axes
                    .iter()
                    .zip(idx)
                    .find(|(a, _)| a.key.split('.').next() == Some(section))
            });
        match culprit {
            Some((a, &j)) => ctx
                .error(
                    a.spans[j].clone(),
                    &format!("vary.{}", a.key),
                    message,
                    "this value",
                    se.help().map(str::to_string),
                )
                .into(),
            None => ctx
                .error(
                    self.spec.base_span.clone(),
                    "base",
                    message,
                    "with this base",
                    se.help().map(str::to_string),
                )
                .into(),
        }
    }
}

/// Sets `a.b.c = value` in a TOML table, creating tables on the way.
pub(super) fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap_or(path);
    let mut t = table;
    for p in parts {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        t = entry.as_table_mut().expect("made a table just above");
    }
    t.insert(last.to_string(), value);
}
