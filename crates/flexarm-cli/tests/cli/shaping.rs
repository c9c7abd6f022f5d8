//! Issue 16: `flexarm shaper` (the sensitivity of a shaper and of the corrections) and
//! several `[[shaper]]` tables.

use super::{example, flexarm, stderr};
use std::fs;

fn shaper_json(name: &str, dir: &std::path::Path) -> serde_json::Value {
    let o = flexarm(&["shaper", &example(name), "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(dir.join("shaper.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn width(v: &serde_json::Value, key: &str) -> f64 {
    let b = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no {key} in {v}"));
    b[1].as_f64().unwrap() - b[0].as_f64().unwrap()
}

#[test]
fn issue_16_shaper_writes_the_sensitivity_and_zv_is_narrower_than_zvd() {
    let tmp = tempfile::tempdir().unwrap();
    let (zv_dir, zvd_dir) = (tmp.path().join("zv"), tmp.path().join("zvd"));
    let zv = shaper_json("shaping/quintic-zv.toml", &zv_dir);
    let zvd = shaper_json("shaping/quintic-zvd.toml", &zvd_dir);
    for dir in [&zv_dir, &zvd_dir] {
        for f in [
            "sensitivity.csv",
            "sensitivity.svg",
            "sensitivity.png",
            "shaper.json",
        ] {
            assert!(fs::metadata(dir.join(f)).unwrap().len() > 0, "{f}");
        }
    }
    for v in [&zv, &zvd] {
        let sum: f64 = v["impulses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[1].as_f64().unwrap())
            .sum();
        assert!((sum - 1.0).abs() < 1e-12, "{sum}");
        assert!(v["duration_s"].as_f64().unwrap() > 0.0);
    }
    // ζ = 0.01 (the paper's arm): ZV's 5 % band is a few per cent of ω wide, ZVD's several
    // times wider (Singer & Seering 1990: ZV 0.06, ZVD 0.29 at ζ = 0 in the impulse model).
    let (w_zv, w_zvd) = (width(&zv, "band_5pct"), width(&zvd, "band_5pct"));
    assert!(w_zv < w_zvd, "ZV {w_zv} vs ZVD {w_zvd}");
    assert!(width(&zv, "band_10pct") < width(&zvd, "band_10pct"));
}

#[test]
fn issue_16_an_invalid_shaper_scenario_is_located_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    fs::write(&bad, "[shaper]\ntype = \"zv\"\nfrequency_hz = -1.0\n").unwrap();
    let out = tmp.path().join("out");
    let o = flexarm(&[
        "shaper",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("shaper.frequency_hz") && e.contains("bad.toml:3"),
        "{e}"
    );
    assert!(!out.exists() || fs::read_dir(&out).unwrap().next().is_none());
}

/// Issue 16: on an arm-tip feedback loop `flexarm shaper` adds `loop_modes` — the residual each
/// design leaves of the loop's own pair — and the P-D/P-D² loop, unstable with a much softer
/// arm, is a gap in the sensitivity curve instead of an error. The servo-position scenario has
/// no `loop_modes`.
#[test]
fn issue_16_shaper_on_a_tip_feedback_loop_writes_loop_modes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fig13");
    let v = shaper_json("shaping/fig13-pd-forward-zv.toml", &dir);
    for f in ["loop_modes.csv", "loop_modes.svg", "loop_modes.png"] {
        assert!(fs::metadata(dir.join(f)).unwrap().len() > 0, "{f}");
    }
    let lm = &v["loop_modes"];
    let pair = &lm["pairs"][0];
    assert!(
        (pair["omega_n_rad_s"].as_f64().unwrap() - 5.92).abs() < 0.01,
        "{pair}"
    );
    let pct: Vec<f64> = pair["residual_pct"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(pct[2] < 1e-6 && (pct[1] - 36.03).abs() < 0.01, "{pct:?}");
    let csv = fs::read_to_string(dir.join("sensitivity.csv")).unwrap();
    assert!(
        csv.lines()
            .any(|l| l.starts_with("ratio,0.5,") && l.ends_with(',')),
        "the unstable ratio 0.5 is an empty field:\n{}",
        &csv[..300]
    );
    let servo = shaper_json("shaping/quintic-zv.toml", &tmp.path().join("zv"));
    assert!(servo.get("loop_modes").is_none());
}

/// Issue 23: a custom shaper's huge amplitudes cancel to a sum of 1 in floating point
/// (`[1e300, -1e300, 1]`, `[1.7e308, -1.7e308, 1]`) and used to give responses of 1e301 deg or
/// an unlocated overflow; they are refused at the key, with its line and column.
#[test]
fn issue_23_custom_shaper_amplitudes_have_a_range() {
    let tmp = tempfile::tempdir().unwrap();
    for a in ["1e300", "1.7e308"] {
        let bad = tmp.path().join("bad.toml");
        fs::write(
            &bad,
            format!(
                "[shaper]\ntype = \"custom\"\nallow_negative = true\ntimes_s = [0.0, 0.1, 0.2]\namplitudes = [{a}, -{a}, 1.0]\n"
            ),
        )
        .unwrap();
        let out = tmp.path().join("out");
        let o = flexarm(&[
            "simulate",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(
            e.contains("`amplitudes`")
                && e.contains("bad.toml:5:14")
                && e.contains(&format!("= {a} is outside [-100, 100]")),
            "{e}"
        );
        assert!(!out.exists() || fs::read_dir(&out).unwrap().next().is_none());
    }
}

/// Issue 23 §4: `flexarm shaper` on a tip-feedback loop scans the loop gain over 0.5–1.5 × G.
/// At the smallest G the model accepts (1e-6 1/s) the lower half of that scan is below the
/// servo's range; it used to fail the whole command with "gain_per_s must be at least 1e-6
/// (got 5e-7)", a value the user never wrote. Those scan points are now left out.
#[test]
fn issue_23_shaper_at_the_smallest_gain_speaks_of_no_value_the_user_never_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let s = tmp.path().join("g.toml");
    fs::write(
        &s,
        "[servo]\ngain_per_s = 1e-6\n[feedback]\nscheme = \"double_lead\"\n[shaper]\ntype = \"zvd\"\n[simulation]\nduration_s = 5.0\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = flexarm(&[
        "shaper",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(!e.contains("5e-7"), "{e}");
    let csv = fs::read_to_string(out.join("loop_modes.csv")).unwrap();
    assert!(csv.lines().count() > 50, "{csv}");
    assert!(!csv.contains("NaN") && !csv.contains("inf"), "{csv}");
}
