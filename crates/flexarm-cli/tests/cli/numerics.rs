//! Issue 11, the numerics behind valid-looking files, run as a user runs them: no hang on an
//! extreme compensator, one stability verdict for `analyze` and `simulate`, sweep failures as
//! located errors that write nothing, and sweep-file mistakes that say what to write. Every
//! child has a deadline (a hang detector: these take well under a second).

use super::example;
use std::fs;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Generous (a debug binary on a shared machine); only reached when something hangs.
const HANG: Duration = Duration::from_secs(60);

/// Runs the binary, killing it if it has not exited within [`HANG`]: (status, stdout, stderr).
fn bounded(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            let _ = child.wait();
            panic!("flexarm {args:?} did not exit within {HANG:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    (status.code(), out.join().unwrap(), err.join().unwrap())
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const RAMP: &str = "[command]\nprofile = \"ramp\"\ndistance_deg = 45.0\nduration_s = 1.5\n";

/// `analyze`, `bode` and `nyquist` ran for minutes at full CPU on these; now each is one
/// located error naming the key, at once, and nothing is written.
#[test]
fn issue11_extreme_compensators_are_located_errors_not_hangs() {
    let dir = tempfile::tempdir().unwrap();
    for (kv, key) in [
        ("forward_den = [1e-300, 1]", "forward_den"),
        ("forward_den = [1e-250, 1]", "forward_den"),
        ("forward_num = [1e300, 1e300]", "forward_num"),
    ] {
        let file = dir.path().join("c.toml");
        fs::write(
            &file,
            format!("{RAMP}[feedback]\nscheme = \"custom\"\n{kv}\n"),
        )
        .unwrap();
        let out = dir.path().join("out");
        for cmd in [
            vec!["analyze", s(&file)],
            vec!["analyze", s(&file), "--json"],
            vec!["bode", s(&file), "--out", s(&out)],
            vec!["nyquist", s(&file), "--out", s(&out)],
        ] {
            let (code, _, err) = bounded(&cmd);
            assert_eq!(code, Some(1), "{cmd:?}: {err}");
            assert!(
                err.contains(&format!("feedback.{key}")) && err.contains("c.toml:7:"),
                "{cmd:?}: {err}"
            );
            assert!(!out.exists(), "{cmd:?} wrote {}", out.display());
        }
    }
}

/// At the exact critical gain `analyze` said not stable and `simulate` ran. Now both judge
/// once: marginal, not simulated. (The issue's other case, `pd_s = pd2_s2 = 1e6`, is now
/// refused at its key by the input ranges.)
#[test]
fn issue11_analyze_and_simulate_judge_a_marginal_loop_alike() {
    let dir = tempfile::tempdir().unwrap();
    let (_, json, err) = bounded(&["analyze", &example("fig09-uncompensated.toml"), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|_| panic!("{err}"));
    let gc = v["critical_gain_per_s"].as_f64().unwrap();
    {
        let (name, text) = (
            "critical.toml",
            format!("[servo]\ngain_per_s = {gc:?}\n{RAMP}[feedback]\nscheme = \"none\"\n"),
        );
        let file = dir.path().join(name);
        fs::write(&file, text).unwrap();
        let (code, json, err) = bounded(&["analyze", s(&file), "--json"]);
        assert_eq!(code, Some(0), "{name}: {err}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["verdict"], "marginal", "{name}");
        assert_eq!(v["stable"], false, "{name}");
        let out = dir.path().join("out");
        let (code, _, err) = bounded(&["simulate", s(&file), "--out", s(&out)]);
        assert_eq!(code, Some(1), "{name}: {err}");
        assert!(
            err.contains("imaginary axis") && !err.contains("right half-plane"),
            "{name}: {err}"
        );
        assert!(!out.exists(), "{name}");
    }
}

fn sweep_in(dir: &Path, base: &str, text: &str) -> std::path::PathBuf {
    fs::copy(example(base), dir.join("base.toml")).unwrap();
    let sweep = dir.join("s.toml");
    fs::write(&sweep, text).unwrap();
    sweep
}

/// A combination that fails to evaluate was a row `stable = false` (exit 0), or one row
/// written and exit 1: now an error located at its value in the sweep file, and nothing new in
/// the output directory — an earlier run's files stay as they were.
#[test]
fn issue11_a_sweep_failure_is_located_and_writes_nothing() {
    for (base, vary, line_col) in [
        (
            "fig11-double-lead.toml",
            "\"feedback.lead_s\" = [0.2, 1e308]",
            "s.toml:3:27",
        ),
        (
            "fig06-spline-simple.toml",
            "\"command.duration_s\" = [1.75, 1e308, 2.0]",
            "s.toml:3:31",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let sweep = sweep_in(
            dir.path(),
            base,
            &format!("base = \"base.toml\"\n[vary]\n{vary}\n"),
        );
        let out = dir.path().join("out");
        let (code, _, err) = bounded(&["sweep", s(&sweep), "--out", s(&out)]);
        assert_eq!(code, Some(1), "{vary}: {err}");
        assert!(err.contains(line_col), "{line_col} not in: {err}");
        assert!(!out.exists(), "{vary}: output written");
        // Into a directory with an earlier run: untouched.
        fs::create_dir(&out).unwrap();
        fs::write(out.join("sweep.csv"), "old\n").unwrap();
        let (code, _, _) = bounded(&["sweep", s(&sweep), "--out", s(&out)]);
        assert_eq!(code, Some(1));
        assert_eq!(fs::read_to_string(out.join("sweep.csv")).unwrap(), "old\n");
        let names: Vec<_> = fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["sweep.csv"], "{vary}");
    }
}

/// An unstable loop stays a verdict: a row with `stable = false` and its critical gain, exit 0.
#[test]
fn issue11_an_unstable_combination_is_still_a_row() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = sweep_in(
        dir.path(),
        "fig09-uncompensated.toml",
        "base = \"base.toml\"\n[vary]\n\"servo.gain_per_s\" = [0.1, 3.4]\n",
    );
    let out = dir.path().join("out");
    let (code, _, err) = bounded(&["sweep", s(&sweep), "--out", s(&out)]);
    assert_eq!(code, Some(0), "{err}");
    let csv = fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[1].contains(",true,"), "{csv}");
    assert!(rows[2].starts_with("3.4,,,,,,,,false,0.148"), "{csv}");
}

/// A base naming the sweep file itself, an unquoted dotted key, a heatmap over one key: each a
/// located message that says what happened and what to write, and nothing written.
#[test]
fn issue11_sweep_file_mistakes_say_what_to_write() {
    let dir = tempfile::tempdir().unwrap();
    for (text, needles) in [
        (
            "base = \"s.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3]\n",
            &["s.toml:1:8", "names this sweep file itself", "scenario file"][..],
        ),
        (
            "base = \"base.toml\"\n[vary]\narm.mass_kg = [0.3, 0.6]\n",
            &["s.toml:3:1", "read as a table `arm`", "\"arm.mass_kg\" = [...]"][..],
        ),
        (
            "base = \"base.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, 0.6]\n\"servo.gain_per_s\" = [2.0, 3.4]\n[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\ny = \"arm.mass_kg\"\n",
            &["s.toml:8:5", "same key as `plot.x`"][..],
        ),
    ] {
        let sweep = sweep_in(dir.path(), "fig06-spline-simple.toml", text);
        let out = dir.path().join("out");
        let (code, _, err) = bounded(&["sweep", s(&sweep), "--out", s(&out)]);
        assert_eq!(code, Some(1), "{text}: {err}");
        for n in needles {
            assert!(err.contains(n), "{n} not in: {err}");
        }
        assert!(!err.contains("did you mean"), "{err}");
        assert!(!out.exists());
    }
}
