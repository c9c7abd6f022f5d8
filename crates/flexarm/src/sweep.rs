//! Parameter sweeps: one base scenario, some of its keys varied over lists or ranges, combined as
//! a full grid or zipped.
//!
//! ```toml
//! base = "fig06-spline-simple.toml"     # a scenario file, relative to the sweep file
//! combine = "grid"                      # "grid" | "zip"
//! [vary]
//! "arm.mass_kg" = { from = 0.3, to = 1.2, steps = 10 }   # linear; scale = "log" for log spacing
//! "feedforward.correction" = ["none", "simple", "full"] # a list (numbers or strings)
//! [plot]                                # optional: what `flexarm sweep` draws
//! metric = "residual_vibration_deg"
//! x = "arm.mass_kg"
//! series = "feedforward.correction"     # one line per value (line plot) …
//! # y = "servo.gain_per_s"              # … or a second parameter (heatmap)
//! # reduce = "max"                      # when a grid key of several values is not plotted
//! ```
//!
//! A combination's scenario is the base file's TOML table with the varied keys set, parsed and
//! validated by [`Scenario::from_toml_str`] — so any scenario key can be varied, and every value
//! gets the scenario's own validation. An invalid combination is reported at the varied key's
//! value in the sweep file. The library reads no files: the caller hands it both texts.

use crate::metrics::Metrics;
use crate::scenario::reader::{list, suggest, Ctx};
use crate::scenario::{Scenario, ScenarioError};
use crate::Error;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// How the varied keys' values are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Every combination (the product of the lists), the last key varying fastest.
    Grid,
    /// The i-th value of every key together; all lists must have the same length.
    Zip,
}

/// One value a key takes.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepValue {
    /// A number (in the scenario key's own unit).
    Number(f64),
    /// A string (e.g. a correction or profile name).
    Text(String),
}

impl SweepValue {
    /// As a CSV/JSON cell.
    pub fn to_cell(&self) -> String {
        match self {
            SweepValue::Number(x) => format!("{x}"),
            SweepValue::Text(s) => s.clone(),
        }
    }

    /// The number, if numeric.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            SweepValue::Number(x) => Some(*x),
            SweepValue::Text(_) => None,
        }
    }

    fn to_toml(&self) -> toml::Value {
        match self {
            // Integral values stay floats: the scenario schema reads numbers either way.
            SweepValue::Number(x) => toml::Value::Float(*x),
            SweepValue::Text(s) => toml::Value::String(s.clone()),
        }
    }
}

/// One varied key with its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The dotted scenario key, as written in the sweep file (e.g. `arm.mass_kg`).
    pub key: String,
    /// Its values, in order.
    pub values: Vec<SweepValue>,
    /// Whether the values were given as a log-spaced range (plots use a log axis for them).
    pub log_scale: bool,
    /// Where each value is in the sweep file (a range's values all point at the range).
    spans: Vec<Range<usize>>,
}

/// What to plot (`[plot]`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec {
    /// The metric (a `metrics.json` key, or `stable`/`critical_gain_per_s`).
    pub metric: String,
    /// The varied key on the x axis.
    pub x: String,
    /// A second varied key: a heatmap over (x, y).
    pub y: Option<String>,
    /// A varied key whose values become separate lines.
    pub series: Option<String>,
    /// How one plotted point combines the combinations that fall on it, when other keys vary
    /// too (a grid with an unplotted key of several values needs it).
    pub reduce: Option<Reduce>,
}

/// How a plotted point combines several combinations (`[plot] reduce`). Whichever it is, a
/// point has no value when any of its combinations has none (unstable, not settled): the plot
/// never hides a failure behind the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduce {
    /// The largest value (the worst case of a vibration or a lag).
    Max,
    /// The smallest value.
    Min,
    /// The arithmetic mean.
    Mean,
}

impl Reduce {
    /// The names accepted in a sweep file.
    pub const NAMES: &'static [&'static str] = &["max", "min", "mean"];

    /// The name as written in a sweep file.
    pub fn name(self) -> &'static str {
        match self {
            Reduce::Max => "max",
            Reduce::Min => "min",
            Reduce::Mean => "mean",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "max" => Some(Reduce::Max),
            "min" => Some(Reduce::Min),
            "mean" => Some(Reduce::Mean),
            _ => None,
        }
    }
}

/// A parsed, validated sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// The base scenario's path as written (relative to the sweep file).
    pub base: String,
    /// Grid or zip.
    pub combine: Combine,
    /// The varied keys, in file order.
    pub axes: Vec<Axis>,
    /// The optional plot.
    pub plot: Option<PlotSpec>,
    source: String,
    file: String,
    base_span: Range<usize>,
}

/// The column names that follow the varied keys in `sweep.csv`, in order.
pub const RESULT_COLUMNS: &[&str] = &[
    "velocity_lag_deg",
    "overshoot_deg",
    "settling_time_s",
    "residual_vibration_deg",
    "peak_command_deg",
    "max_tracking_error_deg",
    "stable",
    "critical_gain_per_s",
];

pub use crate::limits::MAX_COMBINATIONS;

const TOP_KEYS: &[&str] = &["base", "combine", "vary", "plot"];
const RANGE_KEYS: &[&str] = &["from", "to", "steps", "scale"];
const PLOT_KEYS: &[&str] = &["metric", "x", "y", "series", "reduce"];

fn number_of(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .ok()
            .map(|n| n as f64),
        _ => None,
    }
}

type R<T> = std::result::Result<T, ScenarioError>;

impl SweepSpec {
    /// Parses and validates a sweep file's text. `file` is used in messages only.
    ///
    /// # Errors
    /// [`Error::Scenario`] with line and column for unknown keys, bad values, empty or
    /// mismatched lists, a range with fewer than 2 steps or a non-positive bound on a log scale,
    /// a plot naming a key that is not varied, too many combinations.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, Error> {
        Self::parse(text, file).map_err(Error::from)
    }

    fn parse(text: &str, file: &str) -> R<Self> {
        let ctx = Ctx { src: text, file };
        let doc = DeTable::parse(text).map_err(|e| {
            ctx.error(
                e.span().unwrap_or(0..0),
                "",
                format!("invalid TOML: {}", e.message().trim_end()),
                "here",
                None,
            )
        })?;
        let root = doc.get_ref();
        check_keys(&ctx, root, "", TOP_KEYS)?;
        let (base, base_span) = match root.get_key_value("base") {
            Some((_, v)) => match v.get_ref() {
                DeValue::String(s) if !s.is_empty() => (s.to_string(), v.span()),
                _ => {
                    return Err(ctx.error(
                        v.span(),
                        "base",
                        "`base` must be the path of a scenario file (a string)",
                        "expected a string",
                        None,
                    ))
                }
            },
            None => {
                return Err(ctx.error(
                    0..0,
                    "base",
                    "missing `base`: the scenario file the sweep varies",
                    "add `base = \"scenario.toml\"`",
                    None,
                ))
            }
        };
        let combine = match root.get_key_value("combine") {
            None => Combine::Grid,
            Some((_, v)) => match v.get_ref() {
                DeValue::String(s) if s == "grid" => Combine::Grid,
                DeValue::String(s) if s == "zip" => Combine::Zip,
                _ => {
                    return Err(ctx.error(
                        v.span(),
                        "combine",
                        format!("`combine` must be one of {}", list(&["grid", "zip"])),
                        "unknown",
                        None,
                    ))
                }
            },
        };
        let Some((vk, vary)) = root.get_key_value("vary") else {
            return Err(ctx.error(
                0..0,
                "vary",
                "missing `[vary]`: the keys to vary and their values",
                "add a [vary] table",
                None,
            ));
        };
        let DeValue::Table(vary_t) = vary.get_ref() else {
            return Err(ctx.error(
                vary.span(),
                "vary",
                "`vary` must be a table of key = values",
                "expected a table",
                None,
            ));
        };
        let mut entries: Vec<_> = vary_t.iter().collect();
        entries.sort_by_key(|(k, _)| k.span().start);
        if entries.is_empty() {
            return Err(ctx.error(vk.span(), "vary", "`[vary]` names no key", "empty", None));
        }
        let mut axes = Vec::new();
        for (k, v) in entries {
            axes.push(parse_axis(&ctx, k.get_ref(), k.span(), v)?);
        }
        let total = count(combine, &axes).ok_or_else(|| {
            let a = &axes[0];
            ctx.error(
                a.spans[0].clone(),
                &a.key,
                format!("too many combinations (more than {MAX_COMBINATIONS})"),
                "here",
                None,
            )
        })?;
        if combine == Combine::Zip {
            let n = axes[0].values.len();
            if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
                return Err(ctx.error(a.spans[0].clone(), &format!("vary.{}", a.key),
                    format!("with `combine = \"zip\"` every key needs the same number of values: `{}` has {}, `{}` has {n}", a.key, a.values.len(), axes[0].key),
                    "different length", None));
            }
        }
        if total > MAX_COMBINATIONS {
            let a = &axes[0];
            return Err(ctx.error(
                a.spans[0].clone(),
                &a.key,
                format!("{total} combinations is more than the {MAX_COMBINATIONS} allowed"),
                "here",
                None,
            ));
        }
        let plot = match root.get_key_value("plot") {
            None => None,
            Some((_, v)) => Some(parse_plot(&ctx, v, combine, &axes)?),
        };
        Ok(Self {
            base,
            combine,
            axes,
            plot,
            source: text.to_string(),
            file: file.to_string(),
            base_span,
        })
    }

    /// The number of combinations.
    pub fn len(&self) -> usize {
        count(self.combine, &self.axes).unwrap_or(0)
    }

    /// Whether there are no combinations (never, for a validated spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value index of each axis in combination `i` (grid: the last key fastest).
    pub fn indices(&self, mut i: usize) -> Vec<usize> {
        match self.combine {
            Combine::Zip => vec![i; self.axes.len()],
            Combine::Grid => {
                let mut idx = vec![0; self.axes.len()];
                for (a, slot) in self.axes.iter().zip(idx.iter_mut()).rev() {
                    *slot = i % a.values.len();
                    i /= a.values.len();
                }
                idx
            }
        }
    }

    /// The values of combination `i`, one per axis.
    pub fn values(&self, i: usize) -> Vec<&SweepValue> {
        self.indices(i)
            .into_iter()
            .zip(&self.axes)
            .map(|(j, a)| &a.values[j])
            .collect()
    }

    /// An error located at the sweep file's `base` value.
    pub fn base_error(&self, message: impl Into<String>) -> Error {
        let ctx = Ctx {
            src: &self.source,
            file: &self.file,
        };
        ctx.error(self.base_span.clone(), "base", message, "here", None)
            .into()
    }
}

fn check_keys(ctx: &Ctx<'_>, t: &DeTable<'_>, path: &str, allowed: &[&str]) -> R<()> {
    for (k, _) in t.iter() {
        let name = k.get_ref().as_ref();
        if !allowed.contains(&name) {
            let full = if path.is_empty() {
                name.to_string()
            } else {
                format!("{path}.{name}")
            };
            let help = suggest(name, allowed).map(|s| format!("did you mean `{s}`?"));
            return Err(ctx.error(
                k.span(),
                &full,
                format!("unknown key `{full}`; allowed here: {}", list(allowed)),
                "unknown key",
                help,
            ));
        }
    }
    Ok(())
}

fn parse_axis(
    ctx: &Ctx<'_>,
    key: &str,
    key_span: Range<usize>,
    v: &toml::Spanned<DeValue<'_>>,
) -> R<Axis> {
    let path = format!("vary.\"{key}\"");
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(ctx.error(
            key_span,
            &path,
            "a varied key must be a dotted scenario key such as `arm.mass_kg`",
            "bad key",
            None,
        ));
    }
    match v.get_ref() {
        DeValue::Array(items) => {
            if items.is_empty() {
                return Err(ctx.error(
                    v.span(),
                    &path,
                    format!("`{key}` has an empty list of values"),
                    "empty",
                    None,
                ));
            }
            let mut values = Vec::new();
            let mut spans = Vec::new();
            for (i, item) in items.iter().enumerate() {
                let val = match item.get_ref() {
                    DeValue::String(s) => SweepValue::Text(s.to_string()),
                    other => match number_of(other) {
                        Some(x) if x.is_finite() => SweepValue::Number(x),
                        _ => {
                            return Err(ctx.error(
                                item.span(),
                                &format!("{path}[{i}]"),
                                format!(
                                    "each value of `{key}` must be a finite number or a string"
                                ),
                                "bad value",
                                None,
                            ))
                        }
                    },
                };
                values.push(val);
                spans.push(item.span());
            }
            Ok(Axis {
                key: key.to_string(),
                values,
                log_scale: false,
                spans,
            })
        }
        DeValue::Table(t) => {
            check_keys(ctx, t, &path, RANGE_KEYS)?;
            let get = |name: &str| -> R<f64> {
                match t.get_key_value(name) {
                    Some((_, x)) => match number_of(x.get_ref()) {
                        Some(n) if n.is_finite() => Ok(n),
                        _ => Err(ctx.error(
                            x.span(),
                            &format!("{path}.{name}"),
                            format!("`{name}` must be a finite number"),
                            "expected a number",
                            None,
                        )),
                    },
                    None => Err(ctx.error(
                        v.span(),
                        &format!("{path}.{name}"),
                        format!("the range of `{key}` needs `{name}`"),
                        "incomplete range",
                        Some("a range is { from = …, to = …, steps = … }".into()),
                    )),
                }
            };
            let (from, to, steps_f) = (get("from")?, get("to")?, get("steps")?);
            let steps_span = t
                .get_key_value("steps")
                .map(|(_, x)| x.span())
                .unwrap_or(v.span());
            if steps_f.fract() != 0.0 || steps_f < 2.0 {
                return Err(ctx.error(steps_span, &format!("{path}.steps"), "`steps` must be a whole number of at least 2 (the count of values, ends included)", "bad steps", None));
            }
            if steps_f > MAX_COMBINATIONS as f64 {
                return Err(ctx.error(
                    steps_span,
                    &format!("{path}.steps"),
                    format!("`steps` must be at most {MAX_COMBINATIONS}"),
                    "too many",
                    None,
                ));
            }
            let steps = steps_f as usize;
            let log = match t.get_key_value("scale") {
                None => false,
                Some((_, s)) => match s.get_ref() {
                    DeValue::String(x) if x == "linear" => false,
                    DeValue::String(x) if x == "log" => true,
                    _ => {
                        return Err(ctx.error(
                            s.span(),
                            &format!("{path}.scale"),
                            format!("`scale` must be one of {}", list(&["linear", "log"])),
                            "unknown",
                            None,
                        ))
                    }
                },
            };
            if log && (from <= 0.0 || to <= 0.0) {
                return Err(ctx.error(
                    v.span(),
                    &path,
                    "a log range needs positive `from` and `to`",
                    "not positive",
                    None,
                ));
            }
            let values = (0..steps)
                .map(|i| {
                    let f = i as f64 / (steps - 1) as f64;
                    let x = if log {
                        (from.ln() + f * (to.ln() - from.ln())).exp()
                    } else {
                        from + f * (to - from)
                    };
                    // The ends are exact, whatever the rounding in between.
                    SweepValue::Number(if i == 0 {
                        from
                    } else if i == steps - 1 {
                        to
                    } else {
                        x
                    })
                })
                .collect();
            Ok(Axis {
                key: key.to_string(),
                values,
                log_scale: log,
                spans: vec![v.span(); steps],
            })
        }
        _ => Err(ctx.error(
            v.span(),
            &path,
            format!("`{key}` must be a list of values or a range {{ from, to, steps }}"),
            "expected a list or a range",
            None,
        )),
    }
}

fn parse_plot(
    ctx: &Ctx<'_>,
    v: &toml::Spanned<DeValue<'_>>,
    combine: Combine,
    axes: &[Axis],
) -> R<PlotSpec> {
    let DeValue::Table(t) = v.get_ref() else {
        return Err(ctx.error(
            v.span(),
            "plot",
            "`plot` must be a table",
            "expected a table",
            None,
        ));
    };
    check_keys(ctx, t, "plot", PLOT_KEYS)?;
    let keys: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
    let string = |name: &str, allowed: &[&str], what: &str| -> R<Option<String>> {
        match t.get_key_value(name) {
            None => Ok(None),
            Some((_, x)) => match x.get_ref() {
                DeValue::String(s) if allowed.contains(&s.as_ref()) => Ok(Some(s.to_string())),
                _ => {
                    let given = if let DeValue::String(s) = x.get_ref() {
                        s.to_string()
                    } else {
                        String::new()
                    };
                    let help = suggest(&given, allowed).map(|s| format!("did you mean `{s}`?"));
                    Err(ctx.error(
                        x.span(),
                        &format!("plot.{name}"),
                        format!("`plot.{name}` must be {what}: {}", list(allowed)),
                        "not one of them",
                        help,
                    ))
                }
            },
        }
    };
    let metric = string("metric", RESULT_COLUMNS, "a result column")?.ok_or_else(|| {
        ctx.error(
            v.span(),
            "plot.metric",
            "`[plot]` needs `metric`",
            "incomplete",
            None,
        )
    })?;
    let x = string("x", &keys, "a varied key")?.ok_or_else(|| {
        ctx.error(
            v.span(),
            "plot.x",
            "`[plot]` needs `x`, a varied key",
            "incomplete",
            None,
        )
    })?;
    let y = string("y", &keys, "a varied key")?;
    let series = string("series", &keys, "a varied key")?;
    if y.is_some() && series.is_some() {
        return Err(ctx.error(
            v.span(),
            "plot",
            "`[plot]` takes `y` (a heatmap) or `series` (lines), not both",
            "both given",
            None,
        ));
    }
    let numeric = |k: &str| {
        axes.iter()
            .find(|a| a.key == k)
            .is_some_and(|a| a.values.iter().all(|v| v.as_number().is_some()))
    };
    for (name, k) in [("x", Some(&x)), ("y", y.as_ref())] {
        if let Some(k) = k {
            if !numeric(k) {
                let span = t
                    .get_key_value(name)
                    .map(|(_, s)| s.span())
                    .unwrap_or(v.span());
                return Err(ctx.error(span, &format!("plot.{name}"), format!("`plot.{name}` must be a key with numeric values (`{k}` has strings); use `series` for it"), "not numeric", None));
            }
        }
    }
    let reduce = string("reduce", Reduce::NAMES, "one of")?.and_then(|r| Reduce::parse(&r));
    let plotted = [Some(&x), y.as_ref(), series.as_ref()];
    let others = unplotted(combine, axes, &plotted);
    if reduce.is_none() && !others.is_empty() {
        let list = others
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(ctx.error(
            v.span(),
            "plot.reduce",
            format!(
                "{list} also {} but {} not plotted: say how a point combines {} values with `reduce = \"max\"`, `\"min\"` or `\"mean\"`",
                if others.len() == 1 { "varies" } else { "vary" },
                if others.len() == 1 { "is" } else { "are" },
                if others.len() == 1 { "its" } else { "their" },
            ),
            "several combinations per plotted point",
            Some("or plot it with `series` / `y`, or vary it in a separate sweep".into()),
        ));
    }
    Ok(PlotSpec {
        metric,
        x,
        y,
        series,
        reduce,
    })
}

/// The keys of a grid with several values that no plot axis shows (in a zip every key moves
/// with x, so none).
fn unplotted<'a>(combine: Combine, axes: &'a [Axis], plotted: &[Option<&String>]) -> Vec<&'a str> {
    match combine {
        Combine::Zip => Vec::new(),
        Combine::Grid => axes
            .iter()
            .filter(|a| a.values.len() > 1 && !plotted.contains(&Some(&a.key)))
            .map(|a| a.key.as_str())
            .collect(),
    }
}

fn count(combine: Combine, axes: &[Axis]) -> Option<usize> {
    match combine {
        Combine::Zip => Some(axes[0].values.len()),
        Combine::Grid => axes
            .iter()
            .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len())),
    }
}

/// A sweep ready to run: the spec and the base scenario's TOML.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The parsed sweep file.
    pub spec: SweepSpec,
    base_table: toml::Table,
    base_file: String,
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
    fn locate(&self, e: Error, i: usize, idx: &[usize]) -> Error {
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
fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) {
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

/// A sweep's plot as data, accumulated row by row: one point per (x value, value of the second
/// key — `y` or `series` — or none), combined by the plot's [`Reduce`] when further keys vary.
/// Memory is one cell per plotted point, whatever the number of combinations.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotData {
    /// What is plotted.
    pub spec: PlotSpec,
    /// The x key's values, in the sweep file's order.
    pub x_values: Vec<f64>,
    /// Whether the x values were a log-spaced range (plot them on a log axis).
    pub x_log_scale: bool,
    /// The second key and its values (`y` or `series`), if any.
    pub second: Option<Axis>,
    /// Grid keys with several values that no plot axis shows (combined by `spec.reduce`).
    pub reduced_keys: Vec<String>,
    x_axis: usize,
    second_axis: Option<usize>,
    cells: Vec<Cell>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Cell {
    count: u32,
    acc: f64,
    missing: bool,
}

impl PlotData {
    /// An empty plot for `spec`'s `[plot]`, or `None` when the sweep has none.
    pub fn new(spec: &SweepSpec) -> Option<Self> {
        let p = spec.plot.clone()?;
        let pos = |k: &str| spec.axes.iter().position(|a| a.key == k);
        let x_axis = pos(&p.x)?;
        let second_axis = p.y.as_deref().or(p.series.as_deref()).and_then(pos);
        let x_values = spec.axes[x_axis]
            .values
            .iter()
            .map(|v| v.as_number().unwrap_or(f64::NAN))
            .collect::<Vec<_>>();
        let n2 = second_axis.map_or(1, |a| spec.axes[a].values.len());
        let plotted = [Some(&p.x), p.y.as_ref(), p.series.as_ref()];
        let reduced_keys = unplotted(spec.combine, &spec.axes, &plotted)
            .into_iter()
            .map(str::to_string)
            .collect();
        Some(Self {
            cells: vec![Cell::default(); x_values.len() * n2],
            x_values,
            x_log_scale: spec.axes[x_axis].log_scale,
            second: second_axis.map(|a| spec.axes[a].clone()),
            reduced_keys,
            spec: p,
            x_axis,
            second_axis,
        })
    }

    /// Adds one combination's result; `spec` is the sweep it came from.
    pub fn add(&mut self, spec: &SweepSpec, row: &SweepRow) {
        let idx = spec.indices(row.index);
        let (ix, i2) = (idx[self.x_axis], self.second_axis.map_or(0, |a| idx[a]));
        let reduce = self.spec.reduce.unwrap_or(Reduce::Max);
        let cell = &mut self.cells[i2 * self.x_values.len() + ix];
        match row.value(&self.spec.metric).filter(|v| !v.is_nan()) {
            None => cell.missing = true,
            Some(v) => {
                cell.acc = match (cell.count, reduce) {
                    (0, _) => v,
                    (_, Reduce::Max) => cell.acc.max(v),
                    (_, Reduce::Min) => cell.acc.min(v),
                    (_, Reduce::Mean) => cell.acc + v,
                };
                cell.count += 1;
            }
        }
    }

    /// The plotted value at x index `ix` and second-key index `i2` (0 without a second key);
    /// NaN when a combination there has no value, or none has been added.
    pub fn value(&self, ix: usize, i2: usize) -> f64 {
        let Some(c) = self.cells.get(i2 * self.x_values.len() + ix) else {
            return f64::NAN;
        };
        if c.missing || c.count == 0 {
            return f64::NAN;
        }
        match self.spec.reduce {
            Some(Reduce::Mean) => c.acc / f64::from(c.count),
            _ => c.acc,
        }
    }

    /// A title for the plot: the metric against the plotted keys, and how other keys combine.
    pub fn title(&self) -> String {
        let mut t = format!("{} against {}", self.spec.metric, self.spec.x);
        if let Some(y) = &self.spec.y {
            t.push_str(&format!(" and {y}"));
        }
        if !self.reduced_keys.is_empty() {
            let r = self.spec.reduce.unwrap_or(Reduce::Max).name();
            t.push_str(&format!(" ({r} over {})", self.reduced_keys.join(", ")));
        }
        t
    }
}

/// The result of one combination: a row of `sweep.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The combination's index.
    pub index: usize,
    /// The metrics, when the run is stable.
    pub metrics: Option<Metrics>,
    /// Whether the closed loop is stable (always, for servo-position feedback).
    pub stable: bool,
    /// The critical loop gain (1/s) for a tip-feedback loop, where one exists.
    pub critical_gain_per_s: Option<f64>,
}

impl SweepRow {
    /// The result cells in [`RESULT_COLUMNS`] order (empty cells for missing values).
    pub fn cells(&self) -> Vec<String> {
        let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        let m = self.metrics.as_ref();
        vec![
            f(m.and_then(|m| m.velocity_lag_deg)),
            f(m.map(|m| m.overshoot_deg)),
            f(m.and_then(|m| m.settling_time_s)),
            f(m.map(|m| m.residual_vibration_deg)),
            f(m.map(|m| m.peak_command_deg)),
            f(m.map(|m| m.max_tracking_error_deg)),
            self.stable.to_string(),
            f(self.critical_gain_per_s),
        ]
    }

    /// The value of result column `name` as a number (`stable` as 0/1), if present.
    pub fn value(&self, name: &str) -> Option<f64> {
        let m = self.metrics.as_ref();
        match name {
            "velocity_lag_deg" => m.and_then(|m| m.velocity_lag_deg),
            "overshoot_deg" => m.map(|m| m.overshoot_deg),
            "settling_time_s" => m.and_then(|m| m.settling_time_s),
            "residual_vibration_deg" => m.map(|m| m.residual_vibration_deg),
            "peak_command_deg" => m.map(|m| m.peak_command_deg),
            "max_tracking_error_deg" => m.map(|m| m.max_tracking_error_deg),
            "stable" => Some(if self.stable { 1.0 } else { 0.0 }),
            "critical_gain_per_s" => self.critical_gain_per_s,
            _ => None,
        }
    }
}

/// Runs combination `index` of a sweep through the run layer ([`crate::run::evaluate`]):
/// stability first (an unstable loop gets no metrics, and reports its critical gain), then the
/// simulation its sections call for — the sampled-data run when the base has `[hardware]` — and
/// its metrics.
///
/// # Errors
/// Errors of the simulation or the analysis other than instability.
pub fn evaluate(index: usize, scenario: &Scenario) -> Result<SweepRow, Error> {
    // One result buffer per thread, reused from combination to combination: no allocation
    // (and no page faults) per run once it has grown to the run's length.
    thread_local! {
        static BUFFER: std::cell::RefCell<crate::response::SimResult> = std::cell::RefCell::default();
    }
    let e = BUFFER.with(|b| crate::run::evaluate(scenario, &mut b.borrow_mut()))?;
    Ok(SweepRow {
        index,
        metrics: e.metrics,
        stable: e.stable,
        critical_gain_per_s: e.critical_gain_per_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "base"
[command]
profile = "quadratic_spline"
distance_deg = 45.0
duration_s = 1.75
acceleration_deg_s2 = 120.0
[simulation]
duration_s = 3.0
step_s = 0.01
"#;

    fn spec(text: &str) -> Result<SweepSpec, Error> {
        SweepSpec::from_toml_str(text, "sweep.toml")
    }

    fn scenario_error(e: Error) -> ScenarioError {
        match e {
            Error::Scenario(se) => se,
            other => panic!("expected a scenario error, got {other}"),
        }
    }

    #[test]
    fn grid_order_and_ranges() {
        let s = spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = { from = 0.3, to = 1.2, steps = 10 }\n\"feedforward.correction\" = [\"none\", \"simple\"]\n").unwrap();
        assert_eq!(s.len(), 20);
        assert_eq!(s.axes[0].key, "arm.mass_kg");
        assert_eq!(s.axes[0].values[0], SweepValue::Number(0.3));
        assert_eq!(s.axes[0].values[9], SweepValue::Number(1.2));
        // 0.3 + 4·0.1 = 0.7 (linear spacing).
        assert!((s.axes[0].values[4].as_number().unwrap() - 0.7).abs() < 1e-12);
        // The last key varies fastest.
        assert_eq!(s.indices(0), vec![0, 0]);
        assert_eq!(s.indices(1), vec![0, 1]);
        assert_eq!(s.indices(2), vec![1, 0]);
        assert_eq!(s.indices(19), vec![9, 1]);
    }

    #[test]
    fn log_range_is_geometric() {
        let s = spec("base = \"b.toml\"\n[vary]\n\"servo.gain_per_s\" = { from = 0.1, to = 10.0, steps = 3, scale = \"log\" }\n").unwrap();
        assert!((s.axes[0].values[1].as_number().unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn zip_needs_equal_lengths() {
        let e = scenario_error(spec("base = \"b.toml\"\ncombine = \"zip\"\n[vary]\n\"arm.mass_kg\" = [0.3, 0.6]\n\"arm.damping_ratio\" = [0.01]\n").unwrap_err());
        assert_eq!((e.line(), e.column()), (5, 24)); // the first value of the shorter list
        assert!(
            e.message().contains("same number of values"),
            "{}",
            e.message()
        );
    }

    #[test]
    fn unknown_keys_and_bad_ranges_are_located() {
        let e = scenario_error(
            spec("base = \"b.toml\"\ncombin = \"zip\"\n[vary]\n\"arm.mass_kg\" = [1.0]\n")
                .unwrap_err(),
        );
        assert_eq!((e.line(), e.column()), (2, 1));
        assert!(e.help().unwrap_or("").contains("combine"));
        let e = scenario_error(spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = { from = 0.3, to = 1.2, steps = 1 }\n").unwrap_err());
        assert_eq!(e.line(), 3);
        assert!(e.message().contains("steps"));
        let e = scenario_error(
            spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, true]\n").unwrap_err(),
        );
        assert_eq!((e.line(), e.column()), (3, 23));
        let e = scenario_error(spec("[vary]\n\"arm.mass_kg\" = [0.3]\n").unwrap_err());
        assert!(e.message().contains("base"));
    }

    #[test]
    fn plot_must_name_varied_keys() {
        let e = scenario_error(spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3]\n[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mas_kg\"\n").unwrap_err());
        assert_eq!(e.line(), 6);
        assert!(e.help().unwrap_or("").contains("arm.mass_kg"));
        let e = scenario_error(spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3]\n[plot]\nmetric = \"overshot_deg\"\nx = \"arm.mass_kg\"\n").unwrap_err());
        assert!(e.help().unwrap_or("").contains("overshoot_deg"));
    }

    #[test]
    fn an_unplotted_varied_key_needs_a_reduction() {
        let head = "base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, 0.6]\n\"arm.damping_ratio\" = [0.01, 0.02]\n";
        let e = scenario_error(
            spec(&format!(
                "{head}[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\n"
            ))
            .unwrap_err(),
        );
        assert_eq!(e.key(), "plot.reduce");
        assert!(
            e.message().contains("`arm.damping_ratio` also varies"),
            "{}",
            e.message()
        );
        // With a reduction, with the key plotted, with one value only, or zipped: accepted.
        for tail in [
            "[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\nreduce = \"max\"\n",
            "[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\nseries = \"arm.damping_ratio\"\n",
        ] {
            spec(&format!("{head}{tail}")).unwrap();
        }
        spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, 0.6]\n\"design_model.arm.mass_kg\" = [0.6]\n[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\n").unwrap();
        spec(&format!(
            "combine = \"zip\"\n{head}[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\n"
        ))
        .unwrap();
        let e = scenario_error(
            spec(&format!("{head}[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\nreduce = \"maxx\"\n"))
                .unwrap_err(),
        );
        assert_eq!((e.key(), e.line()), ("plot.reduce", 8));
        assert!(e.help().unwrap_or("").contains("`max`"), "{:?}", e.help());
    }

    #[test]
    fn plot_points_combine_by_the_reduction() {
        // x = G (2 values) × lead (3 values), reduced over the lead; the metric is the
        // critical gain, set by hand.
        let text = |r: &str| {
            format!("base = \"b.toml\"\n[vary]\n\"servo.gain_per_s\" = [1.0, 2.0]\n\"feedback.lead_s\" = [0.1, 0.2, 0.3]\n[plot]\nmetric = \"critical_gain_per_s\"\nx = \"servo.gain_per_s\"\nreduce = \"{r}\"\n")
        };
        for (r, expect) in [
            ("max", [3.0, 30.0]),
            ("min", [1.0, 10.0]),
            ("mean", [2.0, 20.0]),
        ] {
            let s = spec(&text(r)).unwrap();
            let mut p = PlotData::new(&s).unwrap();
            assert_eq!(p.reduced_keys, ["feedback.lead_s"]);
            assert!(
                p.title().ends_with(&format!("({r} over feedback.lead_s)")),
                "{}",
                p.title()
            );
            for i in 0..s.len() {
                let idx = s.indices(i);
                let g = [1.0, 10.0][idx[0]] * (idx[1] + 1) as f64;
                let row = SweepRow {
                    index: i,
                    metrics: None,
                    stable: true,
                    critical_gain_per_s: Some(g),
                };
                p.add(&s, &row);
            }
            for ix in 0..2 {
                assert!(
                    (p.value(ix, 0) - expect[ix]).abs() < 1e-12,
                    "{r}: {}",
                    p.value(ix, 0)
                );
            }
            // One combination without a value makes its point have none.
            let missing = SweepRow {
                index: 1,
                metrics: None,
                stable: false,
                critical_gain_per_s: None,
            };
            p.add(&s, &missing);
            assert!(p.value(0, 0).is_nan() && !p.value(1, 0).is_nan());
        }
    }

    #[test]
    fn combinations_become_validated_scenarios() {
        let s = spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, -0.6]\n\"design_model.arm.mass_kg\" = [0.6]\n").unwrap();
        let sweep = Sweep::new(s, BASE, "b.toml").unwrap();
        let ok = sweep.scenario(0).unwrap();
        assert_eq!(ok.plant.arm.mass_kg(), 0.3);
        assert_eq!(ok.design_model.arm.mass_kg(), 0.6);
        // The invalid mass is reported at its place in the sweep file, not in generated text.
        let e = scenario_error(sweep.scenario(1).unwrap_err());
        assert_eq!(e.file(), "sweep.toml");
        assert_eq!((e.line(), e.column()), (3, 23));
        assert!(
            e.message().contains("arm.mass_kg = -0.6"),
            "{}",
            e.message()
        );
    }

    #[test]
    fn a_base_that_is_invalid_reports_in_its_own_file() {
        let s = spec("base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3]\n").unwrap();
        let e = scenario_error(Sweep::new(s, "[arm]\nmass_kg = -1.0\n", "b.toml").unwrap_err());
        assert_eq!(e.file(), "b.toml");
        assert_eq!(e.line(), 2);
    }
}
