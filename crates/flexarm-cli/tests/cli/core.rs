//! Issue 10, "one core": every subcommand runs what the scenario says, through the library's
//! run layer — a `[hardware]` scenario is analysed and swept as the sampled loop it is, and the
//! hardware study uses the scenario's own compensator.

use super::{example, flexarm, json, stderr, stdout};
use std::fs;

/// `analyze --json` on a `[hardware]` scenario: the continuous design and, beside it, the
/// sampled loop (50 Hz, one-tick delay) with its own margins — a lower phase margin than the
/// continuous 46.8 deg, and a critical gain equal to G times its gain margin.
#[test]
fn analyze_reports_the_sampled_loop_of_a_hardware_scenario() {
    let v = json(&flexarm(&[
        "analyze",
        &example("hw-double-lead-board.toml"),
        "--json",
    ]));
    let pm = v["phase_margins_deg"][0].as_f64().unwrap();
    assert!((pm - 46.83).abs() < 0.01, "{pm}");
    let d = &v["sampled"];
    for key in [
        "sample_rate_hz",
        "spectral_radius",
        "stable",
        "lowest_stable_sample_rate_hz",
        "gain_margins",
        "phase_margins_deg",
    ] {
        assert!(!d[key].is_null(), "no `{key}` in {d}");
    }
    assert_eq!(d["sample_rate_hz"].as_f64(), Some(50.0));
    assert_eq!(d["stable"].as_bool(), Some(true));
    assert!(d["spectral_radius"].as_f64().unwrap() < 1.0);
    let dpm = d["phase_margins_deg"][0].as_f64().unwrap();
    assert!(dpm > 0.0 && dpm < pm - 10.0, "{dpm}");
    let gm = d["gain_margins"][0].as_f64().unwrap();
    let gc = d["critical_gain_per_s"].as_f64().unwrap();
    assert!((3.4 * gm - gc).abs() < 1e-3 * gc);
    assert!(d["lowest_stable_sample_rate_hz"].as_f64().unwrap() < 50.0);
    // The text report labels both.
    let t = stdout(&flexarm(&[
        "analyze",
        &example("hw-double-lead-board.toml"),
    ]));
    assert!(t.contains("Continuous design"), "{t}");
    assert!(
        t.contains("Sampled loop ([hardware]: 50 Hz, one-tick computation delay"),
        "{t}"
    );
    // Without [hardware] there is no `sampled` object.
    let v = json(&flexarm(&[
        "analyze",
        &example("fig11-double-lead.toml"),
        "--json",
    ]));
    assert!(v.get("sampled").is_none());
}

/// A sweep whose base has `[hardware]` runs the sampled-data simulation: its row for the
/// base's own value equals `flexarm simulate`'s metrics on the same file.
#[test]
fn a_sweep_on_a_hardware_base_is_the_sampled_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("hw-sweep.toml");
    fs::write(
        &sweep,
        format!(
            "base = \"{}\"\n[vary]\n\"feedback.lead_s\" = [0.2]\n",
            example("hw-double-lead-board.toml")
        ),
    )
    .unwrap();
    let out = dir.path().join("sweep");
    let o = flexarm(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cell = |k: &str| row[header.iter().position(|h| *h == k).unwrap()];
    let sim = dir.path().join("sim");
    let o = flexarm(&[
        "simulate",
        &example("hw-double-lead-board.toml"),
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(sim.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "overshoot_deg",
        "residual_vibration_deg",
        "peak_command_deg",
        "max_tracking_error_deg",
    ] {
        let a: f64 = cell(key).parse().unwrap();
        let b = m[key].as_f64().unwrap();
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{key}: sweep {a}, simulate {b}"
        );
    }
    // The sampled loop overshoots (3.7 deg), the continuous one does not.
    assert!(cell("overshoot_deg").parse::<f64>().unwrap() > 1.0);
    assert_eq!(cell("stable"), "true");
}

/// `flexarm hardware` studies the scenario's own compensator (a = 0.05 s, not the paper's
/// 0.2 s), names it in summary.json and in the figures, and writes no NaN into a CSV (a value
/// that does not exist is an empty cell, with its reason).
#[test]
fn the_hardware_study_uses_the_scenarios_own_compensator() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("lead.toml");
    fs::write(
        &scenario,
        "name = \"double lead a = 0.05 s\"\n[command]\nprofile = \"ramp\"\ndistance_deg = 45.0\nduration_s = 1.5\n[feedback]\nscheme = \"double_lead\"\nlead_s = 0.05\n[simulation]\nduration_s = 3.0\nstep_s = 0.01\n",
    )
    .unwrap();
    let out = dir.path().join("hw");
    let o = flexarm(&[
        "hardware",
        scenario.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let names: Vec<&str> = summary["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["scheme"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"double lead a = 0.05 s"), "{names:?}");
    assert!(!names.iter().any(|n| n.contains("a = 0.2 s")), "{names:?}");
    let svg = fs::read_to_string(out.join("stability.svg")).unwrap();
    assert!(svg.contains("double lead a = 0.05 s"));
    let heat = fs::read_to_string(out.join("resolution-double-lead.svg")).unwrap();
    assert!(heat.contains("double lead a = 0.05 s"));
    for f in fs::read_dir(&out).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "csv") {
            let text = fs::read_to_string(&p).unwrap();
            assert!(
                !text.to_lowercase().contains("nan"),
                "{} has NaN",
                p.display()
            );
            assert!(!text.contains("inf"), "{} has inf", p.display());
        }
    }
    // a = 0.05 s does not stabilise the paper's loop at 1 kHz: the tracking rows say why.
    let tracking = fs::read_to_string(out.join("tracking.csv")).unwrap();
    assert!(tracking
        .lines()
        .any(|l| l.starts_with("2,") && l.ends_with(",unstable")));
}

/// Issue 13: `analyze --json` carries the robustness keys, with the P-D² loop's numbers
/// (python-control agrees, `tests/data/analysis`), and the text report shows them.
#[test]
fn issue13_analyze_reports_robustness() {
    let v = json(&flexarm(&[
        "analyze",
        &example("fig13-pd-forward.toml"),
        "--json",
    ]));
    for key in [
        "delay_margins_s",
        "min_delay_margin_s",
        "sensitivity_peak",
        "sensitivity_peak_rad_s",
        "complementary_sensitivity_peak",
        "complementary_sensitivity_peak_rad_s",
        "disk_gain_margin",
        "disk_phase_margin_deg",
        "bandwidth_rad_s",
        "resonant_peak_db",
    ] {
        assert!(!v[key].is_null(), "no `{key}` in {v}");
    }
    assert_eq!(v["delay_margins_s"].as_array().unwrap().len(), 3);
    let dm = v["min_delay_margin_s"].as_f64().unwrap();
    assert!((dm - 7.5289e-3).abs() < 1e-6, "{dm}");
    let ms = v["sensitivity_peak"].as_f64().unwrap();
    assert!((ms - 1.4398528).abs() < 1e-6, "{ms}");
    let g = &v["disk_gain_margin"];
    assert!((g[0].as_f64().unwrap() - ms / (ms + 1.0)).abs() < 1e-12);
    assert!((g[1].as_f64().unwrap() - ms / (ms - 1.0)).abs() < 1e-12);
    let bw = v["bandwidth_rad_s"].as_f64().unwrap();
    assert!((bw - 2.22272).abs() < 1e-4, "{bw}");
    // L and T as ascending coefficients: T = N/(D + N).
    let c = |o: &serde_json::Value| -> Vec<f64> {
        o.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (n, d) = (c(&v["open_loop"]["num"]), c(&v["open_loop"]["den"]));
    let (tn, td) = (c(&v["closed_loop"]["num"]), c(&v["closed_loop"]["den"]));
    assert_eq!(n, tn);
    assert_eq!(td.len(), d.len());
    for (i, t) in td.iter().enumerate() {
        let sum = d[i] + n.get(i).copied().unwrap_or(0.0);
        assert!((t - sum).abs() <= 1e-15 * sum.abs(), "{t} vs {sum}");
    }
    // The uncompensated loop's Ms is the limit at ∞: null frequency, still a value.
    let v = json(&flexarm(&[
        "analyze",
        &example("fig09-uncompensated.toml"),
        "--json",
    ]));
    assert_eq!(v["sensitivity_peak"].as_f64(), Some(1.0));
    assert!(v["sensitivity_peak_rad_s"].is_null());
    let t = stdout(&flexarm(&["analyze", &example("fig13-pd-forward.toml")]));
    assert!(t.contains("sensitivity peak Ms = 1.439853"), "{t}");
    assert!(t.contains("smallest delay margin 7.528891 ms"), "{t}");
}

/// Issue 13: `rootlocus` writes the CSV and both figures; the uncompensated loop's crossing at
/// the critical gain G_L ≈ 0.1484 1/s is a row with a pole on the axis at ±7.415j, the design
/// gain a row of its own, and every branch moves continuously.
#[test]
fn issue13_rootlocus_writes_the_locus() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rl");
    let o = flexarm(&[
        "rootlocus",
        &example("fig09-uncompensated.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "rootlocus.svg",
        "rootlocus.png",
        "rootlocus_full.svg",
        "rootlocus_full.png",
    ] {
        assert!(fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let csv = fs::read_to_string(out.join("rootlocus.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "gain_per_s,mark,re_1,im_1,re_2,im_2,re_3,im_3,re_4,im_4"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let f = |r: &[String], i: usize| r[i].parse::<f64>().unwrap();
    let crossing = rows.iter().find(|r| r[1] == "crossing").unwrap();
    assert!((f(crossing, 0) - 0.1484).abs() < 1e-3);
    assert!((2..10)
        .step_by(2)
        .any(|i| f(crossing, i).abs() < 1e-9 && (f(crossing, i + 1).abs() - 7.4149).abs() < 1e-3));
    let design = rows.iter().find(|r| r[1] == "design").unwrap();
    assert_eq!(f(design, 0), 3.4);
    for w in rows.windows(2) {
        for i in (2..10).step_by(2) {
            let (a, b) = (
                (f(&w[0], i), f(&w[0], i + 1)),
                (f(&w[1], i), f(&w[1], i + 1)),
            );
            let step = (a.0 - b.0).hypot(a.1 - b.1);
            let size = a.0.hypot(a.1);
            assert!(
                step <= 0.011 * size + 0.1,
                "branch {} jumps: {a:?} → {b:?}",
                i / 2
            );
        }
    }
}

/// Issue 13: the sampled loop's delay margin in ticks, `PM/(ω_c T)`, at the board's 50 Hz.
#[test]
fn issue13_sampled_delay_margin_in_ticks() {
    let v = json(&flexarm(&[
        "analyze",
        &example("hw-double-lead-board.toml"),
        "--json",
    ]));
    let d = &v["sampled"];
    let pm = d["phase_margins_deg"][0].as_f64().unwrap();
    let w = d["gain_crossovers_rad_s"][0].as_f64().unwrap();
    let ticks = d["delay_margins_ticks"][0].as_f64().unwrap();
    assert!(pm > 0.0);
    assert!(
        (ticks - pm.to_radians() / (w / 50.0)).abs() < 1e-12 * ticks,
        "{ticks}"
    );
}

/// Issue 13: `analyze` on a servo-position scenario analyses the position loop and the command
/// to tip (it used to refuse); tip-feedback scenarios say which loop they are; the sampled loop
/// has Ms, bandwidth and delay margins in seconds; `nichols` and `bode` write their figures.
#[test]
fn issue13_servo_position_analysis_nichols_and_sampled_sensitivity() {
    let v = json(&flexarm(&[
        "analyze",
        &example("fig07-quintic-simple.toml"),
        "--json",
    ]));
    assert_eq!(v["loop"], "servo_position");
    let w = v["gain_crossovers_rad_s"][0].as_f64().unwrap();
    assert!((w - 3.399509).abs() < 1e-6, "{w}");
    assert!((v["min_delay_margin_s"].as_f64().unwrap() - 0.457066).abs() < 1e-6);
    assert!((v["bandwidth_rad_s"].as_f64().unwrap() - 3.450581).abs() < 1e-6);
    assert_eq!(v["apparatus_poles"].as_array().unwrap().len(), 4);
    let c = &v["command_to_tip"];
    assert_eq!(c["correction"], "simple");
    // Eq. 13's correction has zeros at ±jω_a.
    assert!(c["magnitude_at_omega_a"].as_f64().unwrap() < 1e-9, "{c}");
    let u = c["uncorrected_magnitude_at_omega_a"].as_f64().unwrap();
    assert!((u - 21.128248).abs() < 1e-5, "{u}");
    let t = stdout(&flexarm(&["analyze", &example("shaping/quintic-zv.toml")]));
    assert!(
        t.contains("servo-position loop") && t.contains("shaper of 2 impulses"),
        "{t}"
    );
    let v = json(&flexarm(&[
        "analyze",
        &example("fig11-double-lead.toml"),
        "--json",
    ]));
    assert_eq!(v["loop"], "tip_feedback");
    let v = json(&flexarm(&[
        "analyze",
        &example("hw-double-lead-board.toml"),
        "--json",
    ]));
    let d = &v["sampled"];
    let ticks = d["delay_margins_ticks"][0].as_f64().unwrap();
    let secs = d["delay_margins_s"][0].as_f64().unwrap();
    assert!((secs - ticks / 50.0).abs() < 1e-12, "{secs} {ticks}");
    let ms = d["sensitivity_peak"].as_f64().unwrap();
    let ms_continuous = v["sensitivity_peak"].as_f64().unwrap();
    assert!(ms > ms_continuous && ms < 3.0, "{ms} vs {ms_continuous}");
    assert!(d["bandwidth_rad_s"].as_f64().unwrap() > 0.0);
    let dir = tempfile::tempdir().unwrap();
    for (cmd, file, names) in [
        (
            "nichols",
            "fig13-pd-forward.toml",
            &["nichols.csv", "nichols.svg", "nichols.png"][..],
        ),
        ("nichols", "fig07-quintic-none.toml", &["nichols.csv"][..]),
        (
            "bode",
            "shaping/quintic-zv.toml",
            &["bode.csv", "bode.json", "bode.png"][..],
        ),
    ] {
        let out = dir.path().join(format!("{cmd}-{}", file.replace('/', "-")));
        stdout(&flexarm(&[
            cmd,
            &example(file),
            "--out",
            out.to_str().unwrap(),
        ]));
        for n in names {
            assert!(out.join(n).exists(), "{cmd} {file}: no {n}");
        }
    }
    let csv = fs::read_to_string(
        dir.path()
            .join("bode-shaping-quintic-zv.toml")
            .join("bode.csv"),
    )
    .unwrap();
    assert!(
        csv.starts_with("omega_rad_s,uncorrected_magnitude"),
        "{}",
        &csv[..80]
    );
}

/// Issue 22: `params --keys` lists the scenario's keys from the library's key table, with
/// their values in the file's units and whether each is the default.
#[test]
fn params_keys_lists_the_scenarios_keys() {
    let v = json(&flexarm(&[
        "params",
        &example("fig08-quintic-full.toml"),
        "--keys",
        "--json",
    ]));
    let rows = v.as_array().expect("an array");
    let get = |key: &str| {
        rows.iter()
            .find(|r| r["key"] == key)
            .unwrap_or_else(|| panic!("no `{key}`"))
    };
    assert_eq!(get("command.profile")["value"], "quintic");
    assert_eq!(get("feedforward.correction")["value"], "full");
    assert_eq!(get("feedforward.correction")["origin"], "set");
    assert_eq!(get("arm.mass_kg")["unit"], "kg");
    assert!((get("command.distance_deg")["value"].as_f64().unwrap() - 45.0).abs() < 1e-12);
    // A quintic has no acceleration key.
    assert!(rows
        .iter()
        .all(|r| r["key"] != "command.acceleration_deg_s2"));
    let text = stdout(&flexarm(&["params", "--keys"]));
    assert!(text.contains("servo.gain_per_s"), "{text}");
    assert!(text.contains("default"), "{text}");
}
