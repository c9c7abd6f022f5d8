//! Issue 17: `[command] profile = "table"` from the command line — the example runs, every
//! bad row is located and nothing is written, and `--compare` with the log as the table.

use super::{example, flexarm, stderr};
use std::fs;

fn metrics(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap()
}

#[test]
fn issue_17_the_table_example_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = flexarm(&[
        "simulate",
        &example("table/table-full.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Knots 0.25 s apart: no note about the hold.
    assert!(!super::stdout(&o).contains("note: the command table"));
    let m = metrics(&out);
    // The full correction on the exact model: the arm follows the table.
    assert!(m["residual_vibration_deg"].as_f64().unwrap() < 1e-3, "{m}");
    let csv = fs::read_to_string(out.join("response.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4002); // header + 0 ..= 4000 ms
    let o = flexarm(&[
        "simulate",
        &example("table/table-simple-zv.toml"),
        "--out",
        tmp.path().join("zv").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The servo-position analysis takes a table too.
    let o = flexarm(&["analyze", &example("table/table-full.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn issue_17_a_bad_table_is_located_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sub");
    fs::create_dir(&dir).unwrap();
    let scenario = dir.join("s.toml");
    fs::write(
        &scenario,
        "[command]\nprofile = \"table\"\nfile = \"cmd.csv\"\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let run = || {
        flexarm(&[
            "simulate",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    // No file: at the key, in the scenario.
    let o = run();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("s.toml:3:1"), "{e}");
    assert!(e.contains("cannot read the command table"), "{e}");
    assert!(!out.exists());
    // A device or a directory is refused before it is opened (no hang on /dev/zero).
    for target in ["/dev/zero", "."] {
        fs::write(
            &scenario,
            format!("[command]\nprofile = \"table\"\nfile = \"{target}\"\n"),
        )
        .unwrap();
        let o = run();
        assert!(!o.status.success(), "{target}");
        let e = stderr(&o);
        assert!(
            e.contains("s.toml:3:1") && e.contains("not a regular file"),
            "{target}: {e}"
        );
        assert!(!out.exists());
    }
    fs::write(
        &scenario,
        "[command]\nprofile = \"table\"\nfile = \"cmd.csv\"\n",
    )
    .unwrap();
    // A bad row: in the table (relative to the scenario's directory, not the working one).
    for (csv, at, words) in [
        (
            "t_s,command_deg\n0,0\n0.5,oops\n",
            "cmd.csv:3:5",
            "row 3, column 2 (`command_deg`)",
        ),
        (
            "t_s,command_deg\n0,0\n0.5,1\n0.5,2\n",
            "cmd.csv:4:1",
            "row 4, column 1 (`t_s`)",
        ),
        ("t_s,command_deg\n0,0\n", "cmd.csv:3:", "at least 2"),
        ("t_s,deg\n0,0\n1,1\n", "cmd.csv:1:1", "no command column"),
        (
            "t_s,command_deg\n0,0\n1,NaN\n",
            "cmd.csv:3:3",
            "not a finite number",
        ),
    ] {
        fs::write(dir.join("cmd.csv"), csv).unwrap();
        let o = run();
        assert!(!o.status.success(), "{csv}");
        let e = stderr(&o);
        assert!(e.contains(at), "{csv}: {e}");
        assert!(e.contains(words), "{csv}: {e}");
        assert!(!out.exists(), "{csv}: something was written");
    }
}

/// The log drives the run when the table names it: `response.csv` of a quintic run with the
/// simple correction, replayed as a table with the same correction (the table reads
/// `command_deg`, the desired motion, and corrects it again — once). Knots every 1 ms: the
/// difference is the spline's (≤ 1e-7 rad), far below 1e-4 deg.
#[test]
fn issue_17_compare_with_the_log_as_the_table() {
    let tmp = tempfile::tempdir().unwrap();
    let first = tmp.path().join("first");
    let o = flexarm(&[
        "simulate",
        &example("fig07-quintic-simple.toml"),
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let replay = tmp.path().join("replay.toml");
    fs::write(
        &replay,
        "[command]\nprofile = \"table\"\nfile = \"first/response.csv\"\n\
         [feedforward]\ncorrection = \"simple\"\n[simulation]\nduration_s = 5.0\nstep_s = 0.001\n",
    )
    .unwrap();
    let out = tmp.path().join("cmp");
    let o = flexarm(&[
        "simulate",
        replay.to_str().unwrap(),
        "--compare",
        first.join("response.csv").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = metrics(&out);
    for ch in ["servo_deg", "arm_deg"] {
        let e = m["compare_max_error_deg"][ch].as_f64().unwrap();
        assert!(e < 1e-4, "{ch}: {e}");
    }
}

/// Knots closer than 10 steps with the full correction: the run says the hold costs accuracy.
#[test]
fn issue_17_dense_knots_with_the_full_correction_get_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let mut csv = String::from("t_s,command_deg\n");
    for k in 0..=200 {
        let s = k as f64 / 200.0;
        csv.push_str(&format!(
            "{},{}\n",
            k as f64 * 0.002,
            10.0 * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        ));
    }
    fs::write(tmp.path().join("cmd.csv"), csv).unwrap();
    let scenario = tmp.path().join("s.toml");
    fs::write(
        &scenario,
        "[command]\nprofile = \"table\"\nfile = \"cmd.csv\"\n[feedforward]\ncorrection = \"full\"\n\
         [simulation]\nduration_s = 1.0\n",
    )
    .unwrap();
    let o = flexarm(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        tmp.path().join("out").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = super::stdout(&o);
    assert!(
        out.contains("knots are as close as 2.000 ms, under 10 steps of 1.000 ms"),
        "{out}"
    );
}
