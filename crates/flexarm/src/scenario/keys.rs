//! The scenario's typed keys: one table of the scalar keys a scenario file sets (key, unit,
//! one-line doc), read back from a [`Scenario`] by [`Scenario::keys`] and set on a copy of a
//! validated scenario by a [`Draft`] (what a typed sweep does per combination, with no TOML
//! text). Keys outside the table (the servo's internal parameters, `[arm.beam]`, `[hardware]`,
//! `[shaper]`, custom compensators, `name`) are read and set by the file parser only.

use super::builder::ScenarioBuilder;
use super::Scenario;
use crate::feedback::FeedbackScheme;
use crate::feedforward::Correction;
use crate::plant::{Arm, Servo};
use crate::{paper, Error, RAD_PER_DEG};
use flexarm_rt::{Profile, ProfileKind};

/// A key's value, in the key's unit (degrees where the key says `_deg`).
#[derive(Clone, Debug, PartialEq)]
pub enum KeyValue {
    /// A number.
    Number(f64),
    /// A name (a profile, a correction, a scheme).
    Text(String),
}

impl std::fmt::Display for KeyValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KeyValue::Number(x) => write!(f, "{}", crate::error::Number(*x)),
            KeyValue::Text(s) => f.write_str(s),
        }
    }
}

/// Whether a key holds the value a file that omits it gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// The default: the paper's value, or (for `design_model.*`) the plant's.
    Default,
    /// A value other than the default.
    Set,
}

/// One key of a scenario ([`Scenario::keys`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    /// The dotted key as a scenario file writes it (`arm.mass_kg`).
    pub key: &'static str,
    /// Its value in this scenario.
    pub value: KeyValue,
    /// Its unit (`kg`, `deg`, `1/s`; empty for a name or a ratio).
    pub unit: &'static str,
    /// Whether the value is the default.
    pub origin: Origin,
    /// What it is, in one line.
    pub doc: &'static str,
}

/// The field a key of the table sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Field {
    ServoTau,
    ServoGain,
    ArmMass,
    ArmStiffness,
    ArmDamping,
    DmServoTau,
    DmServoGain,
    DmArmMass,
    DmArmStiffness,
    DmArmDamping,
    Profile,
    DistanceDeg,
    CommandDurationS,
    AccelerationDegS2,
    Correction,
    Scheme,
    LeadS,
    PdS,
    Pd2S2,
    SimDurationS,
    StepS,
    SettlingBandDeg,
}

/// One row of the table.
#[derive(Debug)]
pub(crate) struct KeyDef {
    pub(crate) key: &'static str,
    pub(crate) field: Field,
    pub(crate) unit: &'static str,
    pub(crate) doc: &'static str,
}

const fn def(key: &'static str, field: Field, unit: &'static str, doc: &'static str) -> KeyDef {
    KeyDef {
        key,
        field,
        unit,
        doc,
    }
}

/// The table, in `docs/scenario.md`'s order.
pub(crate) const KEYS: &[KeyDef] = &[
    def(
        "servo.time_constant_s",
        Field::ServoTau,
        "s",
        "servo time constant τ_d (Eq. 2)",
    ),
    def(
        "servo.gain_per_s",
        Field::ServoGain,
        "1/s",
        "servo position-loop gain G_L",
    ),
    def("arm.mass_kg", Field::ArmMass, "kg", "arm tip mass m"),
    def(
        "arm.stiffness_n_per_m",
        Field::ArmStiffness,
        "N/m",
        "arm stiffness k",
    ),
    def(
        "arm.damping_ratio",
        Field::ArmDamping,
        "",
        "arm damping ratio ζ_a",
    ),
    def(
        "design_model.servo.time_constant_s",
        Field::DmServoTau,
        "s",
        "τ_d the correction is designed for",
    ),
    def(
        "design_model.servo.gain_per_s",
        Field::DmServoGain,
        "1/s",
        "G_L the correction is designed for",
    ),
    def(
        "design_model.arm.mass_kg",
        Field::DmArmMass,
        "kg",
        "m the correction is designed for",
    ),
    def(
        "design_model.arm.stiffness_n_per_m",
        Field::DmArmStiffness,
        "N/m",
        "k the correction is designed for",
    ),
    def(
        "design_model.arm.damping_ratio",
        Field::DmArmDamping,
        "",
        "ζ_a the correction is designed for",
    ),
    def(
        "command.profile",
        Field::Profile,
        "",
        "the desired motion's profile",
    ),
    def(
        "command.distance_deg",
        Field::DistanceDeg,
        "deg",
        "distance of the motion",
    ),
    def(
        "command.duration_s",
        Field::CommandDurationS,
        "s",
        "duration of the motion",
    ),
    def(
        "command.acceleration_deg_s2",
        Field::AccelerationDegS2,
        "deg/s^2",
        "the spline's acceleration",
    ),
    def(
        "feedforward.correction",
        Field::Correction,
        "",
        "conditioning of the command (none, simple, full)",
    ),
    def(
        "feedback.scheme",
        Field::Scheme,
        "",
        "arm-tip feedback scheme (absent: servo-position feedback)",
    ),
    def(
        "feedback.lead_s",
        Field::LeadS,
        "s",
        "double-lead time constant (Eq. 18)",
    ),
    def(
        "feedback.pd_s",
        Field::PdS,
        "s",
        "PD-forward first-order term (Eq. 20)",
    ),
    def(
        "feedback.pd2_s2",
        Field::Pd2S2,
        "s^2",
        "PD-forward second-order term (Eq. 20)",
    ),
    def(
        "simulation.duration_s",
        Field::SimDurationS,
        "s",
        "simulated time",
    ),
    def("simulation.step_s", Field::StepS, "s", "sample period"),
    def(
        "metrics.settling_band_deg",
        Field::SettlingBandDeg,
        "deg",
        "half-width of the settling band",
    ),
];

/// The table's row for `key`.
pub(crate) fn lookup(key: &str) -> Option<&'static KeyDef> {
    KEYS.iter().find(|d| d.key == key)
}

fn num(x: f64) -> Option<KeyValue> {
    Some(KeyValue::Number(x))
}

fn text(s: &str) -> Option<KeyValue> {
    Some(KeyValue::Text(s.to_string()))
}

/// The value of `field` in `s`; `None` where the key does not apply (a spline's acceleration
/// for a quintic, a scheme's gain for another scheme, the command keys of a table).
fn value_of(field: Field, s: &Scenario) -> Option<KeyValue> {
    let p = &s.plant;
    let d = &s.design_model;
    let c = &s.command;
    let closed_form = s.table.is_none();
    let fb = s.feedback.as_ref();
    match field {
        Field::ServoTau => num(p.servo.time_constant_s()),
        Field::ServoGain => num(p.servo.gain_per_s()),
        Field::ArmMass => num(p.arm.mass_kg()),
        Field::ArmStiffness => num(p.arm.stiffness_n_per_m()),
        Field::ArmDamping => num(p.arm.damping_ratio()),
        Field::DmServoTau => num(d.servo.time_constant_s()),
        Field::DmServoGain => num(d.servo.gain_per_s()),
        Field::DmArmMass => num(d.arm.mass_kg()),
        Field::DmArmStiffness => num(d.arm.stiffness_n_per_m()),
        Field::DmArmDamping => num(d.arm.damping_ratio()),
        Field::Profile if !closed_form => text("table"),
        Field::Profile => text(c.kind().name()),
        Field::DistanceDeg => closed_form.then(|| KeyValue::Number(c.distance_rad() / RAD_PER_DEG)),
        Field::CommandDurationS => {
            (closed_form && c.kind() != ProfileKind::Step).then(|| KeyValue::Number(c.duration_s()))
        }
        Field::AccelerationDegS2 => (closed_form && c.kind() == ProfileKind::QuadraticSpline)
            .then(|| KeyValue::Number(c.acceleration_rad_s2() / RAD_PER_DEG)),
        Field::Correction => text(s.correction.name()),
        Field::Scheme => fb.map(|f| KeyValue::Text(scheme_name(f).to_string())),
        Field::LeadS => match fb {
            Some(FeedbackScheme::DoubleLead { lead_s }) => num(*lead_s),
            _ => None,
        },
        Field::PdS | Field::Pd2S2 => match fb {
            Some(FeedbackScheme::PdForward { pd_s, pd2_s2 }) => {
                num(if field == Field::PdS { *pd_s } else { *pd2_s2 })
            }
            _ => None,
        },
        Field::SimDurationS => num(s.simulation.duration_s),
        Field::StepS => num(s.simulation.step_s),
        Field::SettlingBandDeg => num(s.metrics.settling_band_rad / RAD_PER_DEG),
    }
}

/// The value a file that omits the key gets (the design model's is the plant's).
fn default_of(field: Field, s: &Scenario) -> Option<KeyValue> {
    let paper = Scenario::paper_default();
    match field {
        Field::DmServoTau => value_of(Field::ServoTau, s),
        Field::DmServoGain => value_of(Field::ServoGain, s),
        Field::DmArmMass => value_of(Field::ArmMass, s),
        Field::DmArmStiffness => value_of(Field::ArmStiffness, s),
        Field::DmArmDamping => value_of(Field::ArmDamping, s),
        Field::Scheme => None,
        Field::LeadS => num(paper::LEAD_S),
        Field::PdS => num(paper::PD_S),
        Field::Pd2S2 => num(paper::PD2_S2),
        _ => value_of(field, &paper),
    }
}

fn scheme_name(f: &FeedbackScheme) -> &'static str {
    match f {
        FeedbackScheme::None => "none",
        FeedbackScheme::DoubleLead { .. } => "double_lead",
        FeedbackScheme::PdForward { .. } => "pd_forward",
        FeedbackScheme::Custom { .. } => "custom",
    }
}

impl Scenario {
    /// The scenario's keys that apply to it, from the one key table ([`KeyDef`] rows): key,
    /// value (in the key's unit: degrees for `_deg`), unit, whether it is the default, and a
    /// one-line doc. Setting each in a file reproduces these values (a test checks it).
    ///
    /// ```
    /// use flexarm::scenario::{Origin, Scenario};
    /// let s = Scenario::from_toml_str("[arm]\nmass_kg = 0.9\n", "heavy.toml")?;
    /// let keys = s.keys();
    /// let mass = keys.iter().find(|k| k.key == "arm.mass_kg").unwrap();
    /// assert_eq!((mass.value.to_string(), mass.unit, mass.origin), ("0.9".into(), "kg", Origin::Set));
    /// let dm = keys.iter().find(|k| k.key == "design_model.arm.mass_kg").unwrap();
    /// assert_eq!(dm.origin, Origin::Default); // follows the plant
    /// # Ok::<(), flexarm::Error>(())
    /// ```
    pub fn keys(&self) -> Vec<Key> {
        KEYS.iter()
            .filter_map(|d| {
                let value = value_of(d.field, self)?;
                // Within 1e-12 relative: degrees converted to radians and back (45 deg, π/4).
                let same = match (default_of(d.field, self), &value) {
                    (Some(KeyValue::Number(a)), KeyValue::Number(b)) => {
                        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
                    }
                    (a, b) => a.as_ref() == Some(b),
                };
                let origin = if same { Origin::Default } else { Origin::Set };
                Some(Key {
                    key: d.key,
                    value,
                    unit: d.unit,
                    origin,
                    doc: d.doc,
                })
            })
            .collect()
    }
}

/// The closed-form command's parameters, its radians computed from the degrees as written (as
/// the parser computes them), so that a combination's command is the parser's, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CommandAsWritten {
    pub(crate) kind: ProfileKind,
    /// The distance in radians, as the parser computes it from degrees.
    pub(crate) distance_rad: f64,
    pub(crate) duration_s: f64,
    pub(crate) acceleration_rad_s2: f64,
}

impl CommandAsWritten {
    /// The paper's defaults for the keys not written.
    pub(crate) fn new(kind: ProfileKind) -> Self {
        Self {
            kind,
            distance_rad: 45.0 * RAD_PER_DEG,
            duration_s: 1.75,
            acceleration_rad_s2: 120.0 * RAD_PER_DEG,
        }
    }
}

/// A copy of a validated scenario with some keys set, validated again by
/// [`ScenarioBuilder::build`] (the parser's checks): one combination of a typed sweep.
#[derive(Clone, Debug)]
pub(crate) struct Draft {
    builder: ScenarioBuilder,
    servo: [f64; 2],
    arm: [f64; 3],
    dm_servo: [f64; 2],
    dm_arm: [f64; 3],
    /// Per design-model field (τ, G, m, k, ζ): whether it takes the plant's value.
    follows: [bool; 5],
    command: Option<CommandAsWritten>,
    command_set: bool,
    band_deg: Option<f64>,
}

fn positive(key: &str, x: f64) -> Result<f64, Error> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::invalid(
            key,
            format!("must be positive and finite, found {x}"),
        ))
    }
}

fn non_negative(key: &str, x: f64) -> Result<f64, Error> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(Error::invalid(
            key,
            format!("must be non-negative and finite, found {x}"),
        ))
    }
}

impl Draft {
    /// A draft of `base`; `command` is its closed-form command as written (`None` for a
    /// table); `follows` says which design-model fields take the plant's value.
    pub(crate) fn new(
        base: &Scenario,
        command: Option<CommandAsWritten>,
        follows: [bool; 5],
    ) -> Self {
        let (p, d) = (base.plant, base.design_model);
        let mut builder = ScenarioBuilder::from_scenario(base);
        builder.design_model = Some(d);
        Self {
            builder,
            servo: [p.servo.time_constant_s(), p.servo.gain_per_s()],
            arm: [
                p.arm.mass_kg(),
                p.arm.stiffness_n_per_m(),
                p.arm.damping_ratio(),
            ],
            dm_servo: [d.servo.time_constant_s(), d.servo.gain_per_s()],
            dm_arm: [
                d.arm.mass_kg(),
                d.arm.stiffness_n_per_m(),
                d.arm.damping_ratio(),
            ],
            follows,
            command,
            command_set: false,
            band_deg: None,
        }
    }

    /// Sets `key` (a row of [`KEYS`]) to `value`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `key` for a value of the wrong kind, out of its
    /// sign, or a key that does not apply to the base (a spline's acceleration on a quintic).
    pub(crate) fn set(&mut self, def: &KeyDef, value: &KeyValue) -> Result<(), Error> {
        let key = def.key;
        let name = |v: &KeyValue| match v {
            KeyValue::Text(s) => Ok(s.clone()),
            KeyValue::Number(_) => Err(Error::invalid(key, "must be a name (a string)")),
        };
        if let Field::Correction = def.field {
            self.builder.correction = match name(value)?.as_str() {
                "none" => Correction::None,
                "simple" => Correction::Simple,
                "full" => Correction::Full,
                other => return Err(Error::invalid(key, format!("unknown correction `{other}`"))),
            };
            return Ok(());
        }
        let KeyValue::Number(x) = *value else {
            return Err(Error::invalid(key, "must be a number"));
        };
        match def.field {
            Field::ServoTau => self.servo[0] = positive(key, x)?,
            Field::ServoGain => self.servo[1] = positive(key, x)?,
            Field::ArmMass => self.arm[0] = positive(key, x)?,
            Field::ArmStiffness => self.arm[1] = positive(key, x)?,
            Field::ArmDamping => self.arm[2] = non_negative(key, x)?,
            Field::DmServoTau => self.dm(0, positive(key, x)?),
            Field::DmServoGain => self.dm(1, positive(key, x)?),
            Field::DmArmMass => self.dm(2, positive(key, x)?),
            Field::DmArmStiffness => self.dm(3, positive(key, x)?),
            Field::DmArmDamping => self.dm(4, non_negative(key, x)?),
            Field::DistanceDeg | Field::CommandDurationS | Field::AccelerationDegS2 => {
                self.set_command(def, x)?
            }
            Field::LeadS | Field::PdS | Field::Pd2S2 => {
                self.set_gain(def, non_negative(key, x)?)?
            }
            Field::SimDurationS => self.builder.simulation.duration_s = positive(key, x)?,
            Field::StepS => self.builder.simulation.step_s = positive(key, x)?,
            Field::SettlingBandDeg => {
                let v = positive(key, x)?;
                super::checks::in_range(
                    "metrics",
                    "settling_band_deg",
                    v,
                    crate::limits::SETTLING_BAND_DEG,
                )
                .map_err(super::checks::Violation::into_error)?;
                self.band_deg = Some(v);
            }
            Field::Correction | Field::Profile | Field::Scheme => {
                return Err(Error::invalid(
                    key,
                    "is set through a scenario file, not a typed setter",
                ))
            }
        }
        Ok(())
    }

    fn dm(&mut self, i: usize, x: f64) {
        self.follows[i] = false;
        if i < 2 {
            self.dm_servo[i] = x;
        } else {
            self.dm_arm[i - 2] = x;
        }
    }

    fn set_command(&mut self, def: &KeyDef, x: f64) -> Result<(), Error> {
        use crate::limits::{ACCELERATION_DEG_S2, ANGLE_DEG, DURATION_S};
        let not_here = || Error::invalid(def.key, "does not apply to the base scenario's profile");
        let c = self.command.as_mut().ok_or_else(not_here)?;
        let range = |k, v, r| {
            super::checks::in_range("command", k, v, r)
                .map_err(super::checks::Violation::into_error)
        };
        match def.field {
            Field::DistanceDeg => {
                if !x.is_finite() {
                    return Err(Error::invalid(def.key, "must be finite"));
                }
                c.distance_rad = range("distance_deg", x, ANGLE_DEG).map(|()| x * RAD_PER_DEG)?;
            }
            Field::CommandDurationS if c.kind != ProfileKind::Step => {
                c.duration_s =
                    range("duration_s", positive(def.key, x)?, DURATION_S).map(|()| x)?;
            }
            Field::AccelerationDegS2 if c.kind == ProfileKind::QuadraticSpline => {
                let a = positive(def.key, x)?;
                c.acceleration_rad_s2 = range("acceleration_deg_s2", a, ACCELERATION_DEG_S2)
                    .map(|()| a * RAD_PER_DEG)?;
            }
            _ => return Err(not_here()),
        }
        self.command_set = true;
        Ok(())
    }

    fn set_gain(&mut self, def: &KeyDef, x: f64) -> Result<(), Error> {
        match (&mut self.builder.feedback, def.field) {
            (Some(FeedbackScheme::DoubleLead { lead_s }), Field::LeadS) => *lead_s = x,
            (Some(FeedbackScheme::PdForward { pd_s, .. }), Field::PdS) => *pd_s = x,
            (Some(FeedbackScheme::PdForward { pd2_s2, .. }), Field::Pd2S2) => *pd2_s2 = x,
            _ => {
                return Err(Error::invalid(
                    def.key,
                    "does not apply to the base scenario's feedback scheme",
                ))
            }
        }
        Ok(())
    }

    /// The scenario: the parts made from the set values, validated together.
    ///
    /// # Errors
    /// The builder's ([`ScenarioBuilder::build`]) and the parts' own checks.
    pub(crate) fn finish(mut self) -> Result<Scenario, Error> {
        let b = &mut self.builder;
        b.plant.servo = Servo::new(self.servo[0], self.servo[1])?;
        // With a beam the arm's mass and stiffness come from it (`build` derives them).
        b.plant.arm = Arm::new(self.arm[0], self.arm[1], self.arm[2])?;
        let plant = [
            self.servo[0],
            self.servo[1],
            self.arm[0],
            self.arm[1],
            self.arm[2],
        ];
        let mut dm = [
            self.dm_servo[0],
            self.dm_servo[1],
            self.dm_arm[0],
            self.dm_arm[1],
            self.dm_arm[2],
        ];
        for i in 0..5 {
            if self.follows[i] {
                dm[i] = plant[i];
            }
        }
        b.design_model = Some(crate::plant::Apparatus {
            servo: Servo::new(dm[0], dm[1])?,
            arm: Arm::new(dm[2], dm[3], dm[4])?,
        });
        if let (Some(c), true) = (self.command, self.command_set) {
            let d = c.distance_rad;
            b.command = match c.kind {
                ProfileKind::Step => Profile::step(d),
                ProfileKind::Ramp => Profile::ramp(d, c.duration_s),
                ProfileKind::Quintic => Profile::quintic(d, c.duration_s),
                ProfileKind::Septic => Profile::septic(d, c.duration_s),
                ProfileKind::QuadraticSpline => {
                    Profile::quadratic_spline(d, c.duration_s, c.acceleration_rad_s2)
                }
                other => {
                    return Err(Error::invalid(
                        "command.profile",
                        format!("`{}` has no typed setter", other.name()),
                    ))
                }
            }?;
        }
        if let Some(band) = self.band_deg {
            b.metrics.settling_band_rad = band * RAD_PER_DEG;
        }
        self.builder.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writing every key `keys()` lists, with its value, into a file gives the same values back
    /// (so the table's keys are the parser's, in its units); every key of the table is one the
    /// parser accepts.
    #[test]
    fn keys_round_trip_through_a_scenario_file() {
        let files = [
            "[arm]\nmass_kg = 0.9\n[command]\nprofile = \"quintic\"\nduration_s = 2.0\n[feedforward]\ncorrection = \"full\"\n",
            "[feedback]\nscheme = \"double_lead\"\nlead_s = 0.1\n[metrics]\nsettling_band_deg = 1.0\n",
            "[feedback]\nscheme = \"pd_forward\"\n[design_model.arm]\nmass_kg = 0.5\n[simulation]\nstep_s = 0.002\n",
        ];
        for f in files {
            let s = Scenario::from_toml_str(f, "k.toml").unwrap();
            let mut table = toml::Table::new();
            for k in s.keys() {
                let v = match &k.value {
                    KeyValue::Number(x) => toml::Value::Float(*x),
                    KeyValue::Text(t) => toml::Value::String(t.clone()),
                };
                crate::sweep::set_path_for_tests(&mut table, k.key, v);
            }
            let text = toml::to_string(&table).unwrap();
            let back = Scenario::from_toml_str(&text, "k.toml")
                .unwrap_or_else(|e| panic!("{f}\n{text}\n{e}"));
            assert_eq!(back.keys(), s.keys(), "{text}");
        }
        let paper = Scenario::paper_default();
        assert!(paper.keys().iter().all(|k| k.origin == Origin::Default));
        assert_eq!(KEYS.len(), 22);
    }
}
