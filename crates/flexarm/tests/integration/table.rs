//! Issue 17: `[command] profile = "table"` — a command table through the scenario parser, every
//! correction and shaper, the exact engine, the analysis and the sweep.

use flexarm::command::Profile;
use flexarm::feedforward::Correction;
use flexarm::run;
use flexarm::scenario::Scenario;
use flexarm::shaper::{ShaperKind, ShaperSpec};
use flexarm::sweep::{Sweep, SweepSpec};
use flexarm::table::CommandTable;
use std::path::PathBuf;

const DEG: f64 = flexarm::RAD_PER_DEG;

fn table_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/table")
}

/// The reader the CLI uses, in miniature: paths relative to `dir`.
fn reader(dir: PathBuf) -> impl Fn(&str) -> Result<(String, String), String> {
    move |p: &str| {
        let path = dir.join(p);
        std::fs::read_to_string(&path)
            .map(|t| (path.display().to_string(), t))
            .map_err(|e| e.to_string())
    }
}

fn parse(text: &str, files: &[(&str, &str)]) -> Result<Scenario, flexarm::Error> {
    let files: Vec<(String, String)> = files
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    let read = move |p: &str| -> Result<(String, String), String> {
        files
            .iter()
            .find(|(n, _)| n == p)
            .map(|(n, t)| (n.clone(), t.clone()))
            .ok_or_else(|| "No such file or directory (os error 2)".to_string())
    };
    Scenario::from_toml_str_with_files(text, "s.toml", &read)
}

fn scenario_error(r: Result<Scenario, flexarm::Error>) -> flexarm::diagnostic::ScenarioError {
    match r {
        Err(flexarm::Error::Scenario(e)) => e,
        Err(e) => panic!("not a located error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

const TABLE: &str = "[command]\nprofile = \"table\"\nfile = \"cmd.csv\"\n";
const CSV: &str = "t_s,command_deg\n0,0\n0.5,10\n1.0,30\n1.5,45\n";

#[test]
fn the_examples_run_with_every_correction_and_shaper() {
    for name in ["table-full.toml", "table-simple-zv.toml"] {
        let path = table_dir().join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let read = reader(table_dir());
        let base = Scenario::from_toml_str_with_files(&text, &path.display().to_string(), &read)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(base.table().unwrap().len(), 9);
        for c in [Correction::None, Correction::Simple, Correction::Full] {
            for shaper in [None, Some(ShaperSpec::new(ShaperKind::Zv))] {
                let s = base
                    .to_builder()
                    .correction(c)
                    .shaper(shaper)
                    .build()
                    .unwrap();
                let r = run::simulate(&s).unwrap().into_response();
                assert!(r.arm_rad().iter().all(|v| v.is_finite()));
                // The servo ends at 45 deg (the arm may still ring without a correction).
                let end = *r.servo_rad().last().unwrap();
                assert!((end - 45.0 * DEG).abs() < 0.5 * DEG, "{name} {c:?}: {end}");
                let m = run::metrics(&r, &s).unwrap();
                assert!(m.residual_vibration_deg.is_finite());
                if c == Correction::Full && shaper.is_none() {
                    // Design model = plant: the arm follows the table (knots 0.25 s apart).
                    assert!(m.residual_vibration_deg < 1e-3, "{name}: {m:?}");
                    assert!(m.max_tracking_error_deg < 1e-3, "{name}: {m:?}");
                }
                // The servo-position analysis (frequency response with the correction).
                run::analyze_servo_position(&s).unwrap();
            }
        }
    }
}

/// A table of the quintic sampled every 12.5 ms (141 knots, on the 1 ms grid) reproduces
/// the quintic's run. What differs: (1) the spline is within 1e-7 rad of the quintic (C⁶
/// inside; at each end a boundary layer of a few knots, where the spline is at rest but the
/// quintic's jerk is not); (2) the engine holds the corrected command's polynomial part
/// linearly between samples (its one approximation, second order in the step, as for every
/// profile), and the full correction's polynomial part — the command's derivatives up to
/// order 7 — is stiff in the spline's boundary layer. Measured at 1 ms: none 4.2e-9 rad,
/// simple 5.0e-8 rad, full 1.5e-5 rad (9e-4 deg); the bounds are about twice these. Dense
/// knots make (2) worse for the full correction: knots every 1 ms give 2.0e-2 rad at a 1 ms
/// step and 1.3e-3 rad at 0.25 ms — 16 times less for 4 times smaller steps, the hold's
/// second order — which is why docs/scenario.md asks for knots at least ~10 steps apart
/// with the full correction.
#[test]
fn a_table_of_the_quintic_reproduces_the_quintic_run() {
    let q = Profile::quintic(45.0 * DEG, 1.75).unwrap();
    let worst = |knot_s: f64, step_s: f64, c: Correction| {
        let n = (1.75 / knot_s).round() as usize;
        let ts: Vec<f64> = (0..=n).map(|k| k as f64 * knot_s).collect();
        let ys: Vec<f64> = ts.iter().map(|&t| q.eval(t).position).collect();
        let table = CommandTable::new(&ts, &ys).unwrap();
        let b = Scenario::builder()
            .duration_s(3.0)
            .step_s(step_s)
            .correction(c);
        let a = run::simulate(&b.clone().command(q).build().unwrap())
            .unwrap()
            .into_response();
        let t = run::simulate(&b.table(table).build().unwrap())
            .unwrap()
            .into_response();
        a.arm_rad()
            .iter()
            .zip(t.arm_rad())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    for (c, tol) in [
        (Correction::None, 1e-8),
        (Correction::Simple, 1e-7),
        (Correction::Full, 3e-5),
    ] {
        let w = worst(0.0125, 1e-3, c);
        assert!(w < tol, "{c:?}: {w}");
    }
    let (coarse, fine) = (
        worst(1e-3, 1e-3, Correction::Full),
        worst(1e-3, 2.5e-4, Correction::Full),
    );
    assert!(
        coarse / fine > 12.0 && coarse / fine < 20.0,
        "{coarse} {fine}"
    );
}

/// The engine splits every step a knot falls inside (knots at 0.1234 s spacing, off every
/// grid): halving the step shrinks the difference from a fine run by ~4 (the second-order
/// hold of the polynomial part, the only approximation), which a knot mishandled at the step
/// level (first order) would not.
#[test]
fn the_table_run_converges_at_second_order_with_knots_inside_steps() {
    let ts: Vec<f64> = (0..=12).map(|k| k as f64 * 0.1234).collect();
    let ys: Vec<f64> = (0..=12)
        .map(|k| (k as f64 / 12.0).powi(2) * 40.0 * DEG)
        .collect();
    let table = CommandTable::new(&ts, &ys).unwrap();
    let at_1s = |h: f64, c: Correction| {
        let s = Scenario::builder()
            .table(table.clone())
            .correction(c)
            .duration_s(2.0)
            .step_s(h)
            .build()
            .unwrap();
        let r = run::simulate(&s).unwrap().into_response();
        let k = (1.0 / h).round() as usize;
        (r.arm_rad()[k], r.servo_rad()[k])
    };
    for c in [Correction::None, Correction::Full] {
        let fine = at_1s(1.25e-4, c);
        let e = |h| {
            let v = at_1s(h, c);
            (v.0 - fine.0).abs() + (v.1 - fine.1).abs()
        };
        let (e1, e2) = (e(2e-3), e(1e-3));
        assert!(e1 < 1e-5 && e2 < e1 / 3.0, "{c:?}: {e1} {e2}");
    }
}

#[test]
fn the_file_is_read_relative_and_its_errors_are_located() {
    let s = parse(TABLE, &[("cmd.csv", CSV)]).unwrap();
    assert_eq!(s.table().unwrap().len(), 4);
    assert!((s.command().distance_rad() - 45.0 * DEG).abs() < 1e-15);
    // A missing file: at the key's line and column in the TOML.
    let e = scenario_error(parse(TABLE, &[]));
    assert_eq!((e.key(), e.line(), e.column()), ("command.file", 3, 1));
    assert!(e.message().contains("No such file"), "{}", e.message());
    // Scenario text with no directory (Python, the page, the fuzzers): located, no panic.
    let e = scenario_error(Scenario::from_toml_str(TABLE, "s.toml"));
    assert_eq!((e.key(), e.line()), ("command.file", 3));
    assert!(e.message().contains("no directory"), "{}", e.message());
    // A bad row: located in the table, its line the row; the message names row and column.
    let e = scenario_error(parse(
        TABLE,
        &[("cmd.csv", "t_s,command_deg\n0,0\n0.5,x\n")],
    ));
    assert_eq!((e.file(), e.line(), e.column()), ("cmd.csv", 3, 5));
    assert!(
        e.message().contains("row 3, column 2 (`command_deg`)"),
        "{}",
        e.message()
    );
    assert!(e.rendered().contains("0.5,x"), "{}", e.rendered());
}

#[test]
fn keys_that_do_not_fit_a_table_are_refused_at_the_key() {
    let cases = [
        (
            format!("{TABLE}distance_deg = 3.0\n"),
            "command.distance_deg",
            4,
        ),
        (
            "[command]\nprofile = \"table\"\n".to_string(),
            "command.profile",
            2,
        ),
        (
            "[command]\nprofile = \"quintic\"\nfile = \"cmd.csv\"\n".to_string(),
            "command.file",
            3,
        ),
        (
            format!("{TABLE}[hardware]\nsample_rate_hz = 1000.0\n"),
            "hardware",
            4,
        ),
    ];
    for (text, key, line) in cases {
        let e = scenario_error(parse(&text, &[("cmd.csv", CSV)]));
        assert_eq!((e.key(), e.line()), (key, line), "{text}: {}", e.message());
    }
    let hw = scenario_error(parse(
        &format!("{TABLE}[hardware]\nsample_rate_hz = 1000.0\n"),
        &[("cmd.csv", CSV)],
    ));
    assert!(
        hw.message().contains("no_std controller"),
        "{}",
        hw.message()
    );
}

/// A table read from `corrected_command_deg` (a log of what the servo received) is never
/// corrected or shaped again.
#[test]
fn an_already_corrected_table_is_not_corrected_twice() {
    let log = "t_s,corrected_command_deg,servo_deg\n0,0,0\n0.5,10,1\n1,20,5\n";
    let ok = parse(TABLE, &[("cmd.csv", log)]).unwrap();
    assert!(ok.table().unwrap().is_corrected());
    let e = scenario_error(parse(
        &format!("{TABLE}[feedforward]\ncorrection = \"full\"\n"),
        &[("cmd.csv", log)],
    ));
    assert_eq!(e.key(), "feedforward.correction");
    assert!(e.message().contains("twice"), "{}", e.message());
    let e = scenario_error(parse(
        &format!("{TABLE}[shaper]\ntype = \"zv\"\n"),
        &[("cmd.csv", log)],
    ));
    assert_eq!(e.key(), "command.file");
    // With `command_deg` too, the desired motion is read and corrected as any profile.
    let both = "t_s,command_deg,corrected_command_deg\n0,0,0\n0.5,10,12\n1,20,20\n";
    let s = parse(
        &format!("{TABLE}[feedforward]\ncorrection = \"full\"\n"),
        &[("cmd.csv", both)],
    )
    .unwrap();
    assert!(!s.table().unwrap().is_corrected());
}

#[test]
fn a_sweep_over_a_table_runs_and_refuses_to_vary_the_file() {
    let base = format!("{TABLE}[feedforward]\ncorrection = \"simple\"\n");
    let files = move |p: &str| -> Result<(String, String), String> {
        (p == "cmd.csv")
            .then(|| ("cmd.csv".to_string(), CSV.to_string()))
            .ok_or_else(|| "missing".to_string())
    };
    let spec = SweepSpec::from_toml_str(
        "base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.5, 0.6]\n",
        "sw.toml",
    )
    .unwrap();
    let sw = Sweep::with_files(spec, &base, "b.toml", &files).unwrap();
    for i in 0..2 {
        let s = sw.scenario(i).unwrap();
        assert_eq!(s.table().unwrap().len(), 4);
    }
    let spec = SweepSpec::from_toml_str(
        "base = \"b.toml\"\n[vary]\n\"command.file\" = [\"cmd.csv\", \"other.csv\"]\n",
        "sw.toml",
    )
    .unwrap();
    let sw = Sweep::with_files(spec, &base, "b.toml", &files).unwrap();
    sw.scenario(0).unwrap();
    let e = sw.scenario(1).unwrap_err();
    let flexarm::Error::Scenario(e) = e else {
        panic!("{e}")
    };
    assert_eq!(e.file(), "sw.toml", "{}", e.rendered());
    assert!(e.message().contains("cannot be varied"), "{}", e.message());
    // Without a reader (Python's text API) the base with a table is a located error.
    let spec = SweepSpec::from_toml_str(
        "base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.5]\n",
        "sw.toml",
    )
    .unwrap();
    assert!(matches!(
        Sweep::new(spec, &base, "b.toml"),
        Err(flexarm::Error::Scenario(_))
    ));
}
