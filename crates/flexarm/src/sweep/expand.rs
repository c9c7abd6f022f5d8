//! A combination's scenario: the validated base with the varied keys set on a copy (the typed
//! path, [`super::typed`]), or — for keys without a typed setter, and for every error's
//! located message — the base file's table with the varied keys set, parsed and validated.

use super::spec::*;
use super::typed::{pin_design_model, Typed};
use crate::scenario::reader::Ctx;
use crate::scenario::Scenario;
use crate::Error;

/// A sweep ready to run: the spec, the validated base, and how a combination is made.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The parsed sweep file.
    pub spec: SweepSpec,
    /// The base scenario, validated once (its design model pinned under
    /// [`DesignModelRule::Nominal`]).
    base: Scenario,
    /// The typed path, when every varied key has a typed setter for this base.
    pub(super) typed: Option<Typed>,
    /// The base file's text path, for a sweep over a file.
    text: Option<TextBase>,
}

/// A base scenario file's TOML table and what its combinations need to parse.
#[derive(Clone, Debug)]
pub(super) struct TextBase {
    table: toml::Table,
    file: String,
    /// The base's command table, read once: the path as written, as shown, and the text.
    table_file: Option<(String, String, String)>,
}

impl Sweep {
    /// Combines a spec with its base scenario's text (`base_file` names it in messages).
    ///
    /// # Errors
    /// The base scenario's own parse errors (with its line and column).
    ///
    /// A base with a command table (`[command] profile = "table"`) is refused here (text has
    /// no directory to read it from): use [`Sweep::with_files`].
    pub fn new(spec: SweepSpec, base_text: &str, base_file: &str) -> Result<Self, Error> {
        Self::build(spec, base_text, base_file, None)
    }

    /// As [`Sweep::new`], reading the base's command table (`[command] file`) through `read`
    /// (relative to the base's directory; see [`Scenario::from_toml_str_with_files`]) once:
    /// every combination uses that table. Varying `command.file` is refused, located at the
    /// varied key (a combination reads no other file); varying the profile away from or to
    /// `"table"` gives that combination's own located error (`file` without a table, a table
    /// without `file`).
    ///
    /// # Errors
    /// As [`Sweep::new`], and the base's table errors.
    pub fn with_files(
        spec: SweepSpec,
        base_text: &str,
        base_file: &str,
        read: crate::scenario::FileReader<'_>,
    ) -> Result<Self, Error> {
        Self::build(spec, base_text, base_file, Some(read))
    }

    fn build(
        spec: SweepSpec,
        base_text: &str,
        base_file: &str,
        read: Option<crate::scenario::FileReader<'_>>,
    ) -> Result<Self, Error> {
        // A sweep file as the base (often the sweep file itself): its `base`/`[vary]` keys would
        // be reported as unknown scenario keys, with a "did you mean" that misleads.
        if let Ok(t) = toml::from_str::<toml::Table>(base_text) {
            if t.contains_key("vary") || t.contains_key("base") {
                let which = if base_text == spec.source {
                    "names this sweep file itself".to_string()
                } else {
                    format!("names `{base_file}`, which is a sweep file (it has `base`/`[vary]`)")
                };
                return Err(spec.base_error(format!(
                    "`base` {which}, not a scenario: it must name the scenario file the \
                     sweep varies, e.g. `base = \"fig06-spline-simple.toml\"` (a path relative \
                     to the sweep file)"
                )));
            }
        }
        // Validate the base on its own first: its errors point into its own file.
        let base = match read {
            Some(r) => Scenario::from_toml_str_with_files(base_text, base_file, r)?,
            None => Scenario::from_toml_str(base_text, base_file)?,
        };
        let base_table: toml::Table = toml::from_str(base_text)
            .map_err(|e| spec.base_error(format!("cannot read the base scenario: {e}")))?;
        let table_file = match (base.table(), read) {
            (Some(_), Some(r)) => {
                let written = base_table
                    .get("command")
                    .and_then(|c| c.get("file"))
                    .and_then(|f| f.as_str())
                    .unwrap_or_default()
                    .to_string();
                let (shown, text) = r(&written).map_err(|reason| {
                    spec.base_error(format!("cannot read the command table: {reason}"))
                })?;
                Some((written, shown, text))
            }
            _ => None,
        };
        let mut table = base_table;
        if spec.design_model == DesignModelRule::Nominal {
            pin_design_model(&mut table, &base, &spec.axes);
        }
        let typed = if table_file.is_some() {
            None
        } else {
            Typed::for_file(&base, &table, &spec.axes, spec.design_model)
        };
        let text = TextBase {
            table,
            file: base_file.to_string(),
            table_file,
        };
        Ok(Self::from_parts(spec, base, typed, Some(text)))
    }

    pub(super) fn from_parts(
        spec: SweepSpec,
        base: Scenario,
        typed: Option<Typed>,
        text: Option<TextBase>,
    ) -> Self {
        Self {
            spec,
            base,
            typed,
            text,
        }
    }

    /// The base scenario, validated (under [`DesignModelRule::Nominal`] its design model is
    /// every combination's, unless a `design_model.*` key is varied).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// Whether combinations are made on a typed copy of the base (no TOML text per
    /// combination); otherwise each is parsed from the base file's text with its keys set.
    pub fn is_typed(&self) -> bool {
        self.typed.is_some()
    }

    /// Whether the sweep varies a key of the simulated plant (`servo.*`, `arm.*`): then
    /// [`SweepSpec::design_model`] decides what the correction is designed for.
    pub fn varies_plant(&self) -> bool {
        self.spec
            .axes
            .iter()
            .any(|a| a.key.starts_with("servo.") || a.key.starts_with("arm."))
    }

    /// The scenario of combination `i`.
    ///
    /// # Errors
    /// [`Error::Scenario`] located at the varied key's value in the sweep file when the
    /// combination is invalid (e.g. a negative mass, or a spline too slow for a varied duration).
    pub fn scenario(&self, i: usize) -> Result<Scenario, Error> {
        let idx = self.spec.indices(i);
        let setting: Vec<(usize, usize)> = idx.iter().copied().enumerate().collect();
        self.scenario_with(&setting, &format!("sweep combination {}", i + 1))
            .map_err(|e| self.locate(e, i, &idx))
    }

    /// The base scenario with axis `a` set to its value `j` for each `(a, j)` of `setting`:
    /// typed when it can be; the text path for the rest and for every error (its messages are
    /// the parser's, located in the base file and re-located in the sweep file).
    fn scenario_with(&self, setting: &[(usize, usize)], what: &str) -> Result<Scenario, Error> {
        if let Some(t) = &self.typed {
            match t.scenario(setting) {
                Ok(s) => return Ok(s),
                Err(e) if self.text.is_none() => return Err(e),
                Err(_) => {}
            }
        }
        self.text_scenario_with(setting, what)
    }

    /// Combination `i` through the base file's text only (what every combination cost before
    /// typed sweeps): for benchmarks and comparisons.
    ///
    /// # Errors
    /// As [`Sweep::scenario`], unlocated; a sweep made in code has no text path.
    #[doc(hidden)]
    pub fn text_scenario(&self, i: usize) -> Result<Scenario, Error> {
        let setting: Vec<(usize, usize)> = self.spec.indices(i).into_iter().enumerate().collect();
        self.text_scenario_with(&setting, "sweep combination")
    }

    /// [`Sweep::scenario_with`] through the base file's text only.
    pub(super) fn text_scenario_with(
        &self,
        setting: &[(usize, usize)],
        what: &str,
    ) -> Result<Scenario, Error> {
        let Some(tb) = &self.text else {
            return Err(Error::invalid("sweep", "a sweep in code has no text path"));
        };
        let mut table = tb.table.clone();
        for &(a, j) in setting {
            let axis = &self.spec.axes[a];
            set_path(&mut table, &axis.key, axis.values[j].to_toml());
        }
        let text = toml::to_string(&table)
            .map_err(|e| self.spec.base_error(format!("cannot write {what}: {e}")))?;
        let label = format!("{} ({what})", tb.file);
        match &tb.table_file {
            None => Scenario::from_toml_str(&text, &label),
            Some((written, shown, table)) => {
                let read = |p: &str| -> Result<(String, String), String> {
                    if p == written {
                        Ok((shown.clone(), table.clone()))
                    } else {
                        Err(format!(
                            "a sweep reads only its base's command table `{written}`: \
                             `command.file` cannot be varied"
                        ))
                    }
                };
                Scenario::from_toml_str_with_files(&text, &label, &read)
            }
        }
    }

    /// Combination `i`, validated ([`Sweep::scenario`]) and evaluated through the run layer
    /// ([`super::evaluate`]). An unstable loop is a verdict (a row with `stable = false`); a
    /// failure to evaluate is an error, located at the value in the sweep file that causes it.
    ///
    /// # Errors
    /// [`Error::Scenario`]: the combination's invalid value, or — when it is valid but fails to
    /// evaluate (a result that overflows, a loop that cannot be realised) — the value whose
    /// change from the base alone makes the base fail (each varied key's value is tried on its
    /// own; the base itself when it fails unchanged; the combination's first value, "together
    /// with the others", when only the combination fails).
    pub fn evaluate(&self, i: usize) -> Result<super::SweepRow, Error> {
        let s = self.scenario(i)?;
        super::evaluate(i, &s).map_err(|e| self.locate_failure(e, i))
    }

    /// Locates an evaluation failure of combination `i` (see [`Sweep::evaluate`]).
    fn locate_failure(&self, e: Error, i: usize) -> Error {
        let idx = self.spec.indices(i);
        let fails = |setting: &[(usize, usize)]| match self.scenario_with(setting, "probe") {
            Ok(s) => super::evaluate(i, &s).is_err(),
            Err(_) => true,
        };
        let ctx = Ctx {
            src: &self.spec.source,
            file: &self.spec.file,
        };
        let setting: Vec<String> = self
            .spec
            .axes
            .iter()
            .zip(&idx)
            .map(|(a, &j)| match &a.values[j] {
                // Shortest round-trip form (`1e308`, not 309 digits).
                SweepValue::Number(x) => format!("{} = {x:?}", a.key),
                v => format!("{} = {}", a.key, v.to_cell()),
            })
            .collect();
        let message = format!(
            "combination {} of {} ({}) failed to evaluate: {e}",
            i + 1,
            self.spec.len(),
            setting.join(", ")
        );
        if fails(&[]) {
            return ctx
                .error(
                    self.spec.base_span.clone(),
                    "base",
                    message,
                    "the base scenario fails on its own",
                    None,
                )
                .into();
        }
        let alone = (0..self.spec.axes.len()).find(|&a| fails(&[(a, idx[a])]));
        let (a, label) = match alone {
            Some(a) => (a, "this value"),
            None => (0, "this value, together with the others"),
        };
        let axis = &self.spec.axes[a];
        ctx.error(
            axis.spans[idx[a]].clone(),
            &format!("vary.{}", axis.key),
            message,
            label,
            Some(
                "this combination cannot be computed, so the sweep stops and writes nothing \
                 (an unstable loop, by contrast, is a row with stable = false)"
                    .into(),
            ),
        )
        .into()
    }

    /// Re-locates a combination's scenario error at the sweep file's value that caused it.
    pub(super) fn locate(&self, e: Error, i: usize, idx: &[usize]) -> Error {
        let Error::Scenario(se) = &e else {
            return self.locate_typed(e, i, idx);
        };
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

impl Sweep {
    /// Locates a typed combination's error (a sweep in code) at the value of the axis whose
    /// key it names (or shares a section with; else the first axis).
    fn locate_typed(&self, e: Error, i: usize, idx: &[usize]) -> Error {
        let named = match &e {
            Error::InvalidParameter { name, .. } => name.clone(),
            Error::InvalidScenario { key, .. } => key.clone(),
            _ => String::new(),
        };
        let axes = &self.spec.axes;
        let a = axes
            .iter()
            .position(|a| !named.is_empty() && a.key.ends_with(named.as_str()))
            .or_else(|| {
                let section = named.split('.').next().unwrap_or("");
                axes.iter()
                    .position(|a| a.key.split('.').next() == Some(section))
            })
            .unwrap_or(0);
        let setting: Vec<String> = axes
            .iter()
            .zip(idx)
            .map(|(a, &j)| format!("{} = {}", a.key, a.values[j].to_cell()))
            .collect();
        let ctx = Ctx {
            src: &self.spec.source,
            file: &self.spec.file,
        };
        let axis = &axes[a];
        ctx.error(
            axis.spans[idx[a]].clone(),
            &format!("vary.{}", axis.key),
            format!(
                "combination {} of {} ({}) is not a valid scenario: {e}",
                i + 1,
                self.spec.len(),
                setting.join(", ")
            ),
            "this value",
            None,
        )
        .into()
    }
}

/// Sets `a.b.c = value` in a TOML table, creating tables on the way.
pub(crate) fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) {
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
