//! `flexarm identify` (issue 17): the round trip from files, and one located error per bad log
//! kind with nothing written.

use super::{example, flexarm, stderr};

/// simulate → response.csv → identify → identified.toml (the modal `[arm]`, the same ω_a) →
/// simulate.
#[test]
fn identify_round_trip_from_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("A"),
        tmp.path().join("B"),
        tmp.path().join("C"),
    );
    let o = flexarm(&[
        "simulate",
        &example("fig06-spline-simple.toml"),
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = a.join("response.csv");
    let o = flexarm(&[
        "identify",
        log.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "identification.json",
        "identified.toml",
        "fit.svg",
        "fit.png",
    ] {
        assert!(b.join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("identification.json")).unwrap()).unwrap();
    let rel = |k: &str, truth: f64| (j[k].as_f64().unwrap() / truth - 1.0).abs();
    assert!(rel("time_constant_s", 0.005) < 1e-4, "{j}");
    assert!(rel("gain_per_s", 3.4) < 1e-4);
    assert!(
        rel(
            "natural_frequency_hz",
            (33.0f64 / 0.6).sqrt() / (2.0 * std::f64::consts::PI)
        ) < 1e-4
    );
    assert!(rel("damping_ratio", 0.01) < 1e-4);
    assert_eq!(j["samples"], 5001);
    assert!(j["damping_ratio_ci95"].as_array().unwrap().len() == 2);
    let toml = b.join("identified.toml");
    // identified.toml writes the arm in the modal form and reads back the same ω_a.
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("natural_frequency_hz"), "{text}");
    assert!(!text.contains("stiffness_n_per_m"), "{text}");
    let s = flexarm::scenario::Scenario::from_toml_str(&text, "identified.toml").unwrap();
    let f = j["natural_frequency_hz"].as_f64().unwrap();
    let w = s.plant().arm.omega_a_rad_s();
    assert!(
        (w / (2.0 * std::f64::consts::PI * f) - 1.0).abs() < 1e-12,
        "{w} {f}"
    );
    assert_eq!(s.plant().arm.mass_kg(), 0.6);
    let o = flexarm(&[
        "simulate",
        toml.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A log of the hub angle alone: the arm is undetermined (null), not invented.
#[test]
fn identify_servo_only_log_leaves_the_arm_undetermined() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("log.csv");
    let mut text = String::from("t_s,command_deg,servo_deg,operator\n");
    // The servo's response to a ramp (τ_d → 0 form is enough for a start; the fit does the rest).
    for k in 0..400 {
        let t = k as f64 * 0.005;
        let u = 20.0 * (t / 0.5).min(1.0);
        let g: f64 = 3.4;
        // First-order approximation of the loop's response to the ramp.
        let x = if t < 0.5 {
            40.0 * (t - (1.0 - (-g * t).exp()) / g)
        } else {
            let x05 = 40.0 * (0.5 - (1.0 - (-g * 0.5f64).exp()) / g);
            20.0 - (20.0 - x05) * (-g * (t - 0.5)).exp()
        };
        text.push_str(&format!("{t},{u},{x},bob\n"));
    }
    std::fs::write(&log, text).unwrap();
    let out = tmp.path().join("B");
    // The log is a first-order response (τ_d → 0): the fit runs τ_d to its bound, which issue
    // 23 refuses; --allow-poor-fit writes it marked.
    let args = [
        "identify",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = flexarm(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("time_constant_s = 1e-6 s lies at its bound"),
        "{}",
        stderr(&o)
    );
    let o = flexarm(&[&args[..], &["--allow-poor-fit"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("identification.json")).unwrap()).unwrap();
    assert!(
        j["natural_frequency_hz"].is_null() && j["damping_ratio"].is_null(),
        "{j}"
    );
    assert_eq!(j["time_constant_s_identified"], false, "{j}");
    assert!(j["gain_per_s"].as_f64().unwrap() > 0.0);
    let notes = j["notes"].to_string();
    assert!(
        notes.contains("operator") && notes.contains("undetermined"),
        "{notes}"
    );
}

/// Every bad log kind: one error naming the row and column, nothing written.
#[test]
fn identify_bad_logs_are_located_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let good: Vec<String> = (0..20)
        .map(|k| {
            format!(
                "{},{},{}",
                k as f64 * 0.01,
                k.min(10),
                0.5 * k.min(10) as f64
            )
        })
        .collect();
    let with = |row: usize, line: &str| {
        let mut rows = good.clone();
        rows[row - 2] = line.to_string();
        format!("t_s,command_deg,servo_deg\n{}\n", rows.join("\n"))
    };
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "missing column",
            format!("t_s,servo_deg\n{}\n", good.join("\n")),
            "row 1, column 3",
        ),
        ("non-number", with(5, "0.03,3,zz"), "row 5, column 3"),
        ("NaN", with(7, "0.05,NaN,2"), "row 7, column 2"),
        ("time backwards", with(9, "0.01,7,3"), "row 9, column 1"),
        (
            "too few samples",
            "t_s,command_deg,servo_deg\n0,0,0\n0.1,1,1\n".into(),
            "row 4",
        ),
        (
            "no motion",
            format!(
                "t_s,command_deg,servo_deg\n{}\n",
                (0..20)
                    .map(|k| format!("{},2,2", k as f64 * 0.1))
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
            "row 2, column 2",
        ),
    ];
    for (what, text, expect) in cases {
        let log = tmp.path().join("log.csv");
        std::fs::write(&log, text).unwrap();
        let out = tmp.path().join("out");
        let o = flexarm(&[
            "identify",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{what}");
        let e = stderr(&o);
        assert!(e.contains(expect), "{what}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{what}: one error: {e}");
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
            "{what}: something was written"
        );
    }
}

/// `simulate --compare` of a scenario with its own response: zero error on every channel,
/// read at the simulation's own samples (no interpolation).
#[test]
fn compare_with_own_response_gives_zero_error() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("A"), tmp.path().join("B"));
    let scenario = example("fig06-spline-simple.toml");
    let o = flexarm(&["simulate", &scenario, "--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The response with a deflection column added (what a strain gauge would log).
    let text = std::fs::read_to_string(a.join("response.csv")).unwrap();
    let mut lines = text.lines();
    let mut log = format!("{},deflection_deg\n", lines.next().unwrap());
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        log.push_str(&format!("{l},{}\n", f[4] - f[3]));
    }
    let log_path = tmp.path().join("log.csv");
    std::fs::write(&log_path, log).unwrap();
    let o = flexarm(&[
        "simulate",
        &scenario,
        "--compare",
        log_path.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "response.csv",
        "compare.csv",
        "response.svg",
        "response.png",
        "metrics.json",
    ] {
        assert!(b.join(f).is_file(), "{f}");
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["compare_interpolated"], false, "{m}");
    for ch in ["servo_deg", "arm_deg", "deflection_deg"] {
        let rms = m["compare_rms_error_deg"][ch].as_f64().unwrap();
        let max = m["compare_max_error_deg"][ch].as_f64().unwrap();
        // The CSV's printed digits are all the error there is.
        assert!(rms < 1e-9 && max < 1e-9, "{ch}: {rms} {max}");
    }
    let csv = std::fs::read_to_string(b.join("compare.csv")).unwrap();
    assert!(csv.starts_with(
        "t_s,servo_measured_deg,servo_simulated_deg,servo_error_deg,arm_measured_deg,"
    ));
    assert_eq!(csv.lines().count(), 5002);
}

/// A log from a different plant (a stiffer arm) compared with the paper's uncorrected
/// scenario: an error on the tip, none on the hub (with no correction the command does not
/// depend on the arm, and the hub does not see the arm in this model).
#[test]
fn compare_with_a_different_plant_gives_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("A"), tmp.path().join("B"));
    let base = std::fs::read_to_string(example("fig04-spline-none.toml")).unwrap();
    assert!(base.contains("stiffness_n_per_m = 33.0"));
    let other = tmp.path().join("other.toml");
    std::fs::write(
        &other,
        base.replace("stiffness_n_per_m = 33.0", "stiffness_n_per_m = 60.0"),
    )
    .unwrap();
    let o = flexarm(&[
        "simulate",
        other.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = flexarm(&[
        "simulate",
        &example("fig04-spline-none.toml"),
        "--compare",
        a.join("response.csv").to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("metrics.json")).unwrap()).unwrap();
    let arm = m["compare_max_error_deg"]["arm_deg"].as_f64().unwrap();
    let servo = m["compare_max_error_deg"]["servo_deg"].as_f64().unwrap();
    assert!(arm > 0.1, "{m}");
    assert!(
        servo < 1e-9,
        "uncorrected, the servo does not see the arm in this model: {servo}"
    );
}

/// A bad log for --compare: the identify module's located error, nothing written.
#[test]
fn compare_bad_log_is_located_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (text, expect) in [
        (
            "t_s,command_deg,arm_deg\n0,0,0\n0.1,1,zz\n0.2,2,0\n0.3,3,0\n0.4,3,0\n0.5,3,0\n0.6,3,0\n0.7,3,0\n",
            "row 3, column 3",
        ),
        (
            // Inside the log's rules, but past the simulation's 5 s.
            "t_s,command_deg,arm_deg\n0,0,0\n1,1,0\n2,2,0\n3,3,0\n4,3,0\n5,3,0\n6,3,0\n7,3,0\n",
            "row 8, column 1",
        ),
    ] {
        let log = tmp.path().join("log.csv");
        std::fs::write(&log, text).unwrap();
        let o = flexarm(&[
            "simulate",
            &example("fig04-spline-none.toml"),
            "--compare",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(expect), "{e}");
        assert_eq!(e.trim_end().lines().count(), 1, "one error: {e}");
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
            "something was written"
        );
    }
}

/// Issue 23: a log that does not identify the plant — here the hub and tip angles of the
/// paper's run replaced by noise — is refused: exit 1, the reason and what to record instead,
/// nothing written. With `--allow-poor-fit` the fit is written, every parameter marked
/// `"<key>_identified": false` with no interval (`null`, never `[0.0, null]`), and the console
/// says NOT identified; no output carries `inf`.
#[test]
fn identify_refuses_a_poor_fit_and_allow_poor_fit_marks_it() {
    let tmp = tempfile::tempdir().unwrap();
    let mut text = String::from("t_s,command_deg,servo_deg,arm_deg\n");
    let mut g = flexarm::sampled::GaussianNoise::new(3, 0.5);
    for k in 0..3001 {
        let t = k as f64 * 1e-3;
        let u = 45.0 * (t / 1.5).min(1.0);
        text.push_str(&format!("{t},{u},{},{}\n", g.sample(), g.sample()));
    }
    let log = tmp.path().join("noise.csv");
    std::fs::write(&log, text).unwrap();
    let out = tmp.path().join("out");
    let o = flexarm(&[
        "identify",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("does not identify") && e.contains("unexplained"),
        "{e}"
    );
    assert!(!out.exists());
    let o = flexarm(&[
        "identify",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--allow-poor-fit",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let console = super::stdout(&o);
    assert!(console.contains("NOT identified"), "{console}");
    let raw = std::fs::read_to_string(out.join("identification.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&raw).unwrap();
    assert_eq!(j["identified"], false);
    for k in [
        "time_constant_s",
        "gain_per_s",
        "natural_frequency_hz",
        "damping_ratio",
    ] {
        assert_eq!(j[format!("{k}_identified")], false, "{k}: {j}");
        assert!(j[format!("{k}_ci95")].is_null(), "{k}: {j}");
        assert!(j[k].as_f64().unwrap().is_finite());
    }
    for text in [raw, console] {
        assert!(!text.contains("inf") && !text.contains("NaN"), "{text}");
    }
}

/// Issue 23: a log whose time is in the wrong unit (t × 1e10: τ_d would be 5e7 s) is refused
/// with a message about the log's time scale — not "time_constant_s must be at most 1000 (got
/// 3e10)", a value the user never wrote.
#[test]
fn identify_names_the_logs_time_scale_not_an_internal_value() {
    let tmp = tempfile::tempdir().unwrap();
    let mut text = String::from("t_s,command_deg,servo_deg\n");
    for k in 0..2001 {
        let t = k as f64 * 1e-3;
        let u = 45.0 * (t / 1.0).min(1.0);
        text.push_str(&format!("{},{u},{}\n", t * 1e10, u * 0.99));
    }
    let log = tmp.path().join("ms.csv");
    std::fs::write(&log, text).unwrap();
    let out = tmp.path().join("out");
    let o = flexarm(&[
        "identify",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("t_s must be in seconds") && !e.contains("(got"),
        "{e}"
    );
    assert!(!out.exists());
}
