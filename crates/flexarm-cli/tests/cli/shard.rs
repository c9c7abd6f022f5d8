//! `flexarm sweep --shard K/N` (issue 14): each shard writes combinations K, K+N, … with their
//! index, and the shards' rows together are the whole sweep's rows, byte for byte.

use super::{example, flexarm, stderr, stdout};
use std::fs;

/// The rows (without the header) of `DIR/sweep.csv`, and the header.
fn rows(dir: &std::path::Path) -> (String, Vec<String>) {
    let csv = fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines().map(str::to_string);
    let header = lines.next().expect("a header");
    (header, lines.collect())
}

fn index(row: &str) -> usize {
    row.rsplit(',').next().unwrap().parse().unwrap()
}

#[test]
fn issue14_shards_together_are_the_whole_sweep() {
    let dir = tempfile::tempdir().unwrap();
    fs::copy(
        example("fig08-quintic-full.toml"),
        dir.path().join("base.toml"),
    )
    .unwrap();
    let sweep = dir.path().join("s.toml");
    // 4 × 3 = 12 combinations in 5 shards: shard 4 has 2 rows, the others 3 or 2.
    fs::write(
        &sweep,
        "base = \"base.toml\"\n[vary]\n\"arm.mass_kg\" = { from = 0.4, to = 1.0, steps = 4 }\n\
         \"feedforward.correction\" = [\"none\", \"simple\", \"full\"]\n[plot]\n\
         metric = \"residual_vibration_deg\"\nx = \"arm.mass_kg\"\nseries = \"feedforward.correction\"\n",
    )
    .unwrap();
    let run = |out: &std::path::Path, shard: Option<&str>| {
        let mut args = vec![
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = flexarm(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let whole_dir = dir.path().join("whole");
    run(&whole_dir, None);
    let (header, whole) = rows(&whole_dir);
    assert!(
        header.ends_with(",critical_gain_per_s,combination"),
        "{header}"
    );
    assert_eq!(whole.len(), 12);
    assert!(whole.iter().enumerate().all(|(i, r)| index(r) == i));
    assert!(whole_dir.join("sweep.png").is_file());

    let mut union = Vec::new();
    for k in 0..5 {
        let out = dir.path().join(format!("shard{k}"));
        let o = run(&out, Some(&format!("{k}/5")));
        assert!(
            stdout(&o).contains(&format!("shard {k}/5:")),
            "{}",
            stdout(&o)
        );
        let (h, r) = rows(&out);
        assert_eq!(h, header);
        let idx: Vec<usize> = r.iter().map(|r| index(r)).collect();
        assert_eq!(idx, (k..12).step_by(5).collect::<Vec<_>>());
        assert!(!out.join("sweep.png").exists(), "a shard draws no plot");
        union.extend(r);
    }
    union.sort_by_key(|r| index(r));
    assert_eq!(union, whole);
}

#[test]
fn issue14_a_bad_shard_is_an_argument_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for bad in ["5/5", "1/0", "x", "-1/3", "1/2/3"] {
        let o = flexarm(&[
            "sweep",
            &example("sweeps/payload-robustness.toml"),
            "--out",
            out.to_str().unwrap(),
            &format!("--shard={bad}"),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("invalid value") && err.contains("--shard"),
            "{bad}: {err}"
        );
        assert!(!out.exists(), "nothing written for {bad}");
    }
}
