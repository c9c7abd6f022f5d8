//! Typed sweeps: a combination is the validated base scenario with its varied keys set on a
//! copy ([`crate::scenario::keys`]), validated again by the scenario builder — no TOML text per
//! combination. [`Sweep::over`] makes a sweep in code; a sweep file parses into the same path
//! wherever its keys have typed setters (the rest, and every error's located message, go
//! through the base file's text as before).

use super::spec::*;
use super::Sweep;
use crate::scenario::keys::{self, CommandAsWritten, Draft, Field, KeyDef, KeyValue};
use crate::scenario::{Scenario, ScenarioBuilder};
use crate::{Error, RAD_PER_DEG};

/// The typed path of a sweep: a draft of the base and each axis's setter and values.
#[derive(Clone, Debug)]
pub(super) struct Typed {
    draft: Draft,
    defs: Vec<&'static KeyDef>,
    values: Vec<Vec<KeyValue>>,
}

fn key_value(v: &SweepValue) -> KeyValue {
    match v {
        SweepValue::Number(x) => KeyValue::Number(*x),
        SweepValue::Text(s) => KeyValue::Text(s.clone()),
    }
}

/// The design-model keys (τ, G, m, k, ζ) under `[design_model]`.
const DM_KEYS: [(&str, &str); 5] = [
    ("servo", "time_constant_s"),
    ("servo", "gain_per_s"),
    ("arm", "mass_kg"),
    ("arm", "stiffness_n_per_m"),
    ("arm", "damping_ratio"),
];

fn sub<'t>(t: &'t toml::Table, path: &[&str]) -> Option<&'t toml::Table> {
    path.iter()
        .try_fold(t, |t, p| t.get(*p).and_then(toml::Value::as_table))
}

/// Whether table `path` of `t` has a key outside `simple`.
fn has_other(t: &toml::Table, path: &[&str], simple: &[&str]) -> bool {
    sub(t, path).is_some_and(|s| s.keys().any(|k| !simple.contains(&k.as_str())))
}

fn written(t: &toml::Table, section: &str, key: &str) -> Option<f64> {
    match sub(t, &[section])?.get(key)? {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

const SIMPLE_SERVO: &[&str] = &["time_constant_s", "gain_per_s"];
const SIMPLE_ARM: &[&str] = &["mass_kg", "stiffness_n_per_m", "damping_ratio"];

impl Typed {
    /// The typed path for a base read from a file (`table`, its TOML): `None` when a varied key
    /// has no typed setter for this base (a servo given by its internal parameters, an arm by
    /// its natural frequency or a beam, a profile or scheme name, a key outside the table).
    pub(super) fn for_file(
        base: &Scenario,
        table: &toml::Table,
        axes: &[Axis],
        rule: DesignModelRule,
    ) -> Option<Self> {
        let plant_servo = !has_other(table, &["servo"], SIMPLE_SERVO);
        let plant_arm = !has_other(table, &["arm"], SIMPLE_ARM);
        let dm_servo = !has_other(table, &["design_model", "servo"], SIMPLE_SERVO);
        let dm_arm = !has_other(table, &["design_model", "arm"], SIMPLE_ARM);
        let arm_has_beam = sub(table, &["arm", "beam"]).is_some();
        let follow = rule == DesignModelRule::FollowsPlant;
        let mut defs = Vec::new();
        for a in axes {
            let d = keys::lookup(&a.key)?;
            let ok = match d.field {
                Field::ServoTau | Field::ServoGain => plant_servo && (!follow || dm_servo),
                Field::ArmMass | Field::ArmStiffness => plant_arm && (!follow || dm_arm),
                // The beam gives the mass and stiffness; the damping ratio is the arm's.
                Field::ArmDamping => {
                    (plant_arm
                        || (arm_has_beam
                            && !has_other(table, &["arm"], &["damping_ratio", "beam"])))
                        && (!follow || dm_arm)
                }
                Field::DmServoTau | Field::DmServoGain => dm_servo,
                Field::DmArmMass | Field::DmArmStiffness | Field::DmArmDamping => dm_arm,
                Field::Profile | Field::Scheme => false,
                _ => true,
            };
            if !ok {
                return None;
            }
            defs.push(d);
        }
        let dm = sub(table, &["design_model"]);
        let follows = std::array::from_fn(|i| {
            let (section, key) = DM_KEYS[i];
            follow
                && dm
                    .and_then(|t| sub(t, &[section]))
                    .is_none_or(|s| !s.contains_key(key))
        });
        let command = base.table().is_none().then(|| {
            let c = base.command();
            let mut w = CommandAsWritten::new(c.kind());
            if let Some(d) = written(table, "command", "distance_deg") {
                w.distance_rad = d * RAD_PER_DEG;
            }
            if let Some(t) = written(table, "command", "duration_s") {
                w.duration_s = t;
            }
            if let Some(a) = written(table, "command", "acceleration_deg_s2") {
                w.acceleration_rad_s2 = a * RAD_PER_DEG;
            }
            w
        });
        Some(Self::with(base, command, follows, defs, axes))
    }

    /// The typed path for a base in code. Under [`DesignModelRule::FollowsPlant`] a design
    /// field follows the plant where the base's equals the plant's.
    ///
    /// # Errors
    /// The index of the first axis whose key has no typed setter.
    pub(super) fn for_scenario(
        base: &Scenario,
        axes: &[Axis],
        rule: DesignModelRule,
    ) -> Result<Self, usize> {
        let mut defs = Vec::new();
        for (i, a) in axes.iter().enumerate() {
            match keys::lookup(&a.key) {
                Some(d) if !matches!(d.field, Field::Profile | Field::Scheme) => defs.push(d),
                _ => return Err(i),
            }
        }
        let (p, d) = (base.plant(), base.design_model());
        let plant = [
            p.servo.time_constant_s(),
            p.servo.gain_per_s(),
            p.arm.mass_kg(),
            p.arm.stiffness_n_per_m(),
            p.arm.damping_ratio(),
        ];
        let dm = [
            d.servo.time_constant_s(),
            d.servo.gain_per_s(),
            d.arm.mass_kg(),
            d.arm.stiffness_n_per_m(),
            d.arm.damping_ratio(),
        ];
        let follows =
            std::array::from_fn(|i| rule == DesignModelRule::FollowsPlant && plant[i] == dm[i]);
        let command = base.table().is_none().then(|| {
            let c = base.command();
            CommandAsWritten {
                kind: c.kind(),
                distance_rad: c.distance_rad(),
                duration_s: c.duration_s(),
                acceleration_rad_s2: c.acceleration_rad_s2(),
            }
        });
        Ok(Self::with(base, command, follows, defs, axes))
    }

    fn with(
        base: &Scenario,
        command: Option<CommandAsWritten>,
        follows: [bool; 5],
        defs: Vec<&'static KeyDef>,
        axes: &[Axis],
    ) -> Self {
        Self {
            draft: Draft::new(base, command, follows),
            values: axes
                .iter()
                .map(|a| a.values.iter().map(key_value).collect())
                .collect(),
            defs,
        }
    }

    /// The base with axis `a` set to its value `j` for each `(a, j)` of `setting`.
    pub(super) fn scenario(&self, setting: &[(usize, usize)]) -> Result<Scenario, Error> {
        let mut d = self.draft.clone();
        for &(a, j) in setting {
            d.set(self.defs[a], &self.values[a][j])?;
        }
        d.finish()
    }
}

/// Pins the base's design model in its TOML table (`[design_model]` keys the base leaves to
/// the plant get the base's values), so that the text path of a [`DesignModelRule::Nominal`]
/// sweep designs every combination for the nominal plant. A design model given by internals,
/// a natural frequency or a beam keeps the keys it has.
pub(super) fn pin_design_model(table: &mut toml::Table, base: &Scenario, axes: &[Axis]) {
    let d = base.design_model();
    let values = [
        d.servo.time_constant_s(),
        d.servo.gain_per_s(),
        d.arm.mass_kg(),
        d.arm.stiffness_n_per_m(),
        d.arm.damping_ratio(),
    ];
    let servo_simple = !has_other(table, &["design_model", "servo"], SIMPLE_SERVO)
        && !axes.iter().any(|a| {
            a.key.starts_with("design_model.servo.")
                && !SIMPLE_SERVO.iter().any(|k| a.key.ends_with(k))
        });
    let arm_simple = !has_other(table, &["design_model", "arm"], SIMPLE_ARM)
        && !axes.iter().any(|a| {
            a.key.starts_with("design_model.arm.") && !SIMPLE_ARM.iter().any(|k| a.key.ends_with(k))
        });
    for (i, (section, key)) in DM_KEYS.iter().enumerate() {
        let simple = if *section == "servo" {
            servo_simple
        } else {
            arm_simple
        };
        if !simple {
            continue;
        }
        let dm = table
            .entry("design_model")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(dm) = dm.as_table_mut() else { return };
        let sec = dm
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(sec) = sec.as_table_mut() {
            sec.entry(key.to_string())
                .or_insert(toml::Value::Float(values[i]));
        }
    }
}

/// A sweep's base in code: a validated scenario, or a builder validated when the sweep is.
pub trait SweepBase {
    /// The validated base.
    ///
    /// # Errors
    /// The builder's validation errors.
    fn into_base(self) -> Result<Scenario, Error>;
}

impl SweepBase for Scenario {
    fn into_base(self) -> Result<Scenario, Error> {
        Ok(self)
    }
}

impl SweepBase for &Scenario {
    fn into_base(self) -> Result<Scenario, Error> {
        Ok(self.clone())
    }
}

impl SweepBase for ScenarioBuilder {
    fn into_base(self) -> Result<Scenario, Error> {
        self.build()
    }
}

/// A sweep being put together in code ([`Sweep::over`]); [`SweepBuilder::build`] validates it
/// as a sweep file would be.
#[derive(Debug)]
#[must_use = "a sweep builder does nothing until `build` is called"]
pub struct SweepBuilder {
    base: Result<Scenario, Error>,
    lines: Vec<String>,
    combine: Combine,
    rule: DesignModelRule,
}

fn toml_value(v: &SweepValue) -> String {
    match v {
        SweepValue::Number(x) => toml::Value::Float(*x).to_string(),
        SweepValue::Text(s) => toml::Value::String(s.clone()).to_string(),
    }
}

impl Sweep {
    /// A sweep over `base` (a [`Scenario`] or a [`ScenarioBuilder`]), its keys varied in code:
    /// every combination is `base` with the varied keys set on a copy and validated again
    /// (the keys of [`Scenario::keys`] except `command.profile` and `feedback.scheme`).
    ///
    /// ```
    /// use flexarm::scenario::Scenario;
    /// use flexarm::sweep::{DesignModelRule, Shard, Sweep};
    /// let sweep = Sweep::over(Scenario::paper_default())
    ///     .vary("arm.mass_kg", [0.4, 0.6, 0.9])
    ///     .vary("feedforward.correction", ["none", "simple"])
    ///     .build()?;
    /// assert_eq!(sweep.spec.len(), 6);
    /// assert_eq!(sweep.spec.design_model, DesignModelRule::Nominal);
    /// let s = sweep.scenario(4)?; // 0.9 kg, no correction
    /// assert_eq!((s.plant().arm.mass_kg(), s.design_model().arm.mass_kg()), (0.9, 0.6));
    /// let rows = sweep.run(Shard::WHOLE)?;
    /// assert!(rows.iter().all(|r| r.metrics.is_some()));
    /// # Ok::<(), flexarm::Error>(())
    /// ```
    pub fn over(base: impl SweepBase) -> SweepBuilder {
        SweepBuilder {
            base: base.into_base(),
            lines: Vec::new(),
            combine: Combine::Grid,
            rule: DesignModelRule::Nominal,
        }
    }
}

impl SweepBuilder {
    /// Varies `key` (a dotted scenario key, in its unit) over `values`.
    pub fn vary<V: Into<SweepValue>>(
        mut self,
        key: &str,
        values: impl IntoIterator<Item = V>,
    ) -> Self {
        let items: Vec<String> = values.into_iter().map(|v| toml_value(&v.into())).collect();
        self.lines.push(format!(
            "{} = [{}]",
            toml::Value::String(key.into()),
            items.join(", ")
        ));
        self
    }

    /// Varies `key` over `steps` values from `from` to `to`, log-spaced when `log`.
    pub fn vary_range(mut self, key: &str, from: f64, to: f64, steps: usize, log: bool) -> Self {
        self.lines.push(format!(
            "{} = {{ from = {}, to = {}, steps = {steps}{} }}",
            toml::Value::String(key.into()),
            toml::Value::Float(from),
            toml::Value::Float(to),
            if log { ", scale = \"log\"" } else { "" }
        ));
        self
    }

    /// Grid (the default) or zip.
    pub fn combine(mut self, combine: Combine) -> Self {
        self.combine = combine;
        self
    }

    /// Whether the design model follows the plant (default: nominal, pinned).
    pub fn design_model(mut self, rule: DesignModelRule) -> Self {
        self.rule = rule;
        self
    }

    /// The sweep, validated as a sweep file: the lists, the number of combinations, and that
    /// every key has a typed setter. Errors are located in the sweep's text as a file would
    /// write it ([`SweepSpec::text`]).
    ///
    /// # Errors
    /// The base's validation error, or [`Error::Scenario`] at the key or value at fault.
    pub fn build(self) -> Result<Sweep, Error> {
        let base = self.base?;
        let combine = match self.combine {
            Combine::Grid => "grid",
            Combine::Zip => "zip",
        };
        let text = format!(
            "base = {}\ncombine = \"{combine}\"\ndesign_model = \"{}\"\n[vary]\n{}\n",
            toml::Value::String(base.name().to_string()),
            self.rule.name(),
            self.lines.join("\n")
        );
        let spec = SweepSpec::from_toml_str(&text, "<sweep>")?;
        let typed = Typed::for_scenario(&base, &spec.axes, spec.design_model).map_err(|a| {
            let axis = &spec.axes[a];
            let typed: Vec<&str> = keys::KEYS
                .iter()
                .filter(|d| !matches!(d.field, Field::Profile | Field::Scheme))
                .map(|d| d.key)
                .collect();
            spec.key_error(
                a,
                format!(
                    "`{}` cannot be varied on a scenario in code: the keys with typed setters \
                     are {}",
                    axis.key,
                    typed.join(", ")
                ),
                "no typed setter",
                Some("vary it in a sweep file over a scenario file".into()),
            )
        })?;
        Ok(Sweep::from_parts(spec, base, Some(typed), None))
    }
}
