//! The reliability contract of docs/reliability.md: the console, exit statuses, the output
//! directory lock, atomic output sets, signals and input caps. Every child process is waited
//! for with a deadline and killed if it passes it (a regression fails, it does not hang).

use super::{example, stderr};
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Generous: a debug binary on a shared 2-core machine. Only reached when something is wrong.
const DEADLINE: Duration = Duration::from_secs(120);
/// How often a condition is polled.
const POLL: Duration = Duration::from_millis(10);

const EXIT_FAILURE: i32 = 1;
const EXIT_REPORT_FAILED: i32 = 3;
const EXIT_INTERRUPTED: i32 = 130;

/// A child process that is killed if the test ends (or panics) before it exited.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Running {
    fn spawn(args: &[&str], envs: &[(&str, &str)]) -> Self {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_flexarm"));
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        for (k, v) in envs {
            cmd.env(k, v);
        }
        Self(cmd.spawn().expect("the binary runs"))
    }

    fn signal(&self, name: &str) {
        let ok = Command::new("kill")
            .args(["-s", name, &self.0.id().to_string()])
            .status()
            .expect("kill runs")
            .success();
        assert!(ok, "kill -s {name} failed");
    }

    fn running(&mut self) -> bool {
        self.0.try_wait().expect("try_wait").is_none()
    }

    fn wait(&mut self, limit: Duration) -> ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(s) = self.0.try_wait().expect("try_wait") {
                return s;
            }
            assert!(start.elapsed() < limit, "no exit within {limit:?}");
            std::thread::sleep(POLL);
        }
    }
}

/// The outcome of a bounded run.
struct Outcome {
    status: ExitStatus,
    stderr: String,
}

/// Runs the binary with `stdout` as given, stderr captured, within [`DEADLINE`].
fn run_to(args: &[&str], stdout: Stdio) -> Outcome {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let mut running = Running(child);
    let status = running.wait(DEADLINE);
    Outcome {
        status,
        stderr: reader.join().unwrap(),
    }
}

fn run(args: &[&str]) -> Outcome {
    run_to(args, Stdio::null())
}

/// A pipe whose reading end is already closed: every write to it fails with EPIPE.
fn closed_pipe() -> Stdio {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    writer.into()
}

fn dev_full() -> Stdio {
    fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full")
        .into()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[track_caller]
fn assert_clean(dir: &Path) {
    for n in names(dir) {
        assert!(
            !n.contains(".tmp-") && n != ".flexarm.lock",
            "{n} left in {}",
            dir.display()
        );
    }
}

fn wait_until(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < DEADLINE, "timed out waiting for {what}");
        std::thread::sleep(POLL);
    }
}

fn has_temp(dir: &Path, prefix: &str) -> bool {
    fs::read_dir(dir).is_ok_and(|rd| {
        rd.filter_map(Result::ok)
            .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
    })
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A sweep directory: the base scenario and a sweep of `steps` payloads (with a plot).
fn sweep_files(dir: &Path, steps: usize) -> PathBuf {
    fs::copy(example("fig06-spline-simple.toml"), dir.join("base.toml")).unwrap();
    let sweep = dir.join(format!("s{steps}.toml"));
    fs::write(
        &sweep,
        format!(
            "base = \"base.toml\"\n[vary]\n\"arm.mass_kg\" = {{ from = 0.3, to = 1.2, steps = {steps} }}\n[plot]\nmetric = \"overshoot_deg\"\nx = \"arm.mass_kg\"\n"
        ),
    )
    .unwrap();
    sweep
}

/// The CSV is well formed: the header, then `rows` rows of the header's width, all numbers or
/// booleans. Returns the number of rows.
#[track_caller]
fn valid_sweep_csv(path: &Path) -> usize {
    let text = fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "a cut row in {}", path.display());
    let mut lines = text.lines();
    let header = lines.next().expect("a header");
    assert!(
        header.starts_with("arm.mass_kg,velocity_lag_deg,"),
        "{header}"
    );
    let width = header.split(',').count();
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), width, "malformed row `{line}`");
        assert!(cells[0].parse::<f64>().is_ok(), "malformed row `{line}`");
        rows += 1;
    }
    rows
}

/// Issue: `params`, `params --json`, `analyze` and `reproduce` panicked (exit 101) on a closed
/// pipe. A reader that stops reading ends the run quietly, status 0.
#[test]
fn closed_stdout_is_a_quiet_exit() {
    let tmp = tempfile::tempdir().unwrap();
    let fb = example("fig11-double-lead.toml");
    let (sim, rep) = (tmp.path().join("sim"), tmp.path().join("rep"));
    for args in [
        vec!["params"],
        vec!["params", "--json"],
        vec!["analyze", &fb],
        vec!["analyze", &fb, "--json"],
        vec!["simulate", &fb, "-o", s(&sim)],
        vec!["reproduce", "-o", s(&rep)],
    ] {
        let o = run_to(&args, closed_pipe());
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", o.stderr);
        assert!(o.stderr.is_empty(), "{args:?}: {}", o.stderr);
    }
    assert!(sim.join("metrics.json").is_file() && rep.join("claims.md").is_file());
    assert_clean(&sim);
    assert_clean(&rep);
}

/// A write error on stdout (`> /dev/full`) is one message on stderr and status 1 when the
/// report is all the run produces — never a panic.
#[test]
fn full_stdout_is_one_error() {
    let fb = example("fig11-double-lead.toml");
    for args in [
        vec!["params"],
        vec!["params", "--json"],
        vec!["analyze", &fb],
        vec!["analyze", &fb, "--json"],
    ] {
        let o = run_to(&args, dev_full());
        assert_eq!(
            o.status.code(),
            Some(EXIT_FAILURE),
            "{args:?}: {}",
            o.stderr
        );
        assert_eq!(o.stderr.lines().count(), 1, "{args:?}: {}", o.stderr);
        assert!(
            o.stderr
                .starts_with("error: cannot write to standard output"),
            "{args:?}: {}",
            o.stderr
        );
    }
}

/// Issue: `simulate … > /dev/full` wrote the directory and exited 1 as if it had failed. The
/// files are the result and are complete; the failed report is status 3 with a message naming
/// the directory and stdout.
#[test]
fn full_stdout_after_the_outputs_are_written_is_status_3() {
    let tmp = tempfile::tempdir().unwrap();
    let sim = tmp.path().join("sim");
    let o = run_to(
        &[
            "simulate",
            &example("fig04-spline-none.toml"),
            "-o",
            s(&sim),
        ],
        dev_full(),
    );
    assert_eq!(o.status.code(), Some(EXIT_REPORT_FAILED), "{}", o.stderr);
    assert_eq!(o.stderr.lines().count(), 1, "{}", o.stderr);
    assert!(
        o.stderr.contains(s(&sim)) && o.stderr.contains("standard output"),
        "{}",
        o.stderr
    );
    assert_eq!(
        names(&sim),
        [
            "metrics.json",
            "response.csv",
            "response.png",
            "response.svg"
        ]
    );
    let csv = fs::read_to_string(sim.join("response.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5001, "response.csv is complete");
    let bode = tmp.path().join("bode");
    let o = run_to(
        &["bode", &example("fig11-double-lead.toml"), "-o", s(&bode)],
        dev_full(),
    );
    assert_eq!(o.status.code(), Some(EXIT_REPORT_FAILED), "{}", o.stderr);
    assert!(bode.join("bode.png").is_file());
}

/// Issue: two sweeps into one `--out` shared `.sweep.csv.partial`, and one reported success
/// with malformed rows. The second writer is refused at once, naming the directory; SIGTERM
/// stops the first like Ctrl-C, keeping a valid CSV of what it finished.
#[test]
fn a_second_writer_is_refused_and_sigterm_keeps_a_valid_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_files(tmp.path(), 5000);
    let out = tmp.path().join("out");
    let mut first = Running::spawn(&["sweep", s(&sweep), "-o", s(&out), "--chunk", "20"], &[]);
    wait_until("the first sweep to stream", || {
        has_temp(&out, ".sweep.csv.tmp-")
    });
    let start = Instant::now();
    let second = run(&["sweep", s(&sweep), "-o", s(&out)]);
    assert_eq!(
        second.status.code(),
        Some(EXIT_FAILURE),
        "{}",
        second.stderr
    );
    assert!(
        second.stderr.contains("in use") && second.stderr.contains(&format!("`{}`", s(&out))),
        "{}",
        second.stderr
    );
    assert!(start.elapsed() < Duration::from_secs(30), "refused at once");
    assert!(first.running(), "the first sweep was disturbed");
    first.signal("TERM");
    assert_eq!(first.wait(DEADLINE).code(), Some(EXIT_INTERRUPTED));
    let rows = valid_sweep_csv(&out.join("sweep.csv"));
    assert!(rows < 5000, "{rows} rows: not interrupted?");
    assert_eq!(names(&out), ["sweep.csv"], "no plot of a partial sweep");
}

/// Issue: an interrupted sweep into a directory holding an earlier run left the new CSV next to
/// the old run's plots. A run's outputs are replaced together: the old plots are removed.
/// Also: SIGHUP is handled as Ctrl-C.
#[test]
fn an_interrupted_sweep_replaces_the_earlier_runs_outputs_together() {
    let tmp = tempfile::tempdir().unwrap();
    let small = sweep_files(tmp.path(), 3);
    let big = sweep_files(tmp.path(), 5000);
    let out = tmp.path().join("out");
    let o = run(&["sweep", s(&small), "-o", s(&out)]);
    assert!(o.status.success(), "{}", o.stderr);
    assert_eq!(names(&out), ["sweep.csv", "sweep.png", "sweep.svg"]);
    let mut child = Running::spawn(&["sweep", s(&big), "-o", s(&out), "--chunk", "20"], &[]);
    wait_until("the sweep to stream", || has_temp(&out, ".sweep.csv.tmp-"));
    child.signal("HUP");
    assert_eq!(child.wait(DEADLINE).code(), Some(EXIT_INTERRUPTED));
    assert_eq!(names(&out), ["sweep.csv"]);
    let rows = valid_sweep_csv(&out.join("sweep.csv"));
    assert!(rows != 3 && rows < 5000, "{rows} rows");
}

/// A second Ctrl-C stops at once (without waiting for the chunk in progress) and leaves no
/// temporary file and no new directory.
#[test]
fn a_second_interrupt_stops_at_once_and_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_files(tmp.path(), 5000);
    let out = tmp.path().join("out");
    // One chunk of every combination: the first Ctrl-C is only seen when it is done.
    let mut child = Running::spawn(
        &["sweep", s(&sweep), "-o", s(&out), "--chunk", "1000000"],
        &[],
    );
    wait_until("the sweep to stream", || has_temp(&out, ".sweep.csv.tmp-"));
    child.signal("INT");
    std::thread::sleep(Duration::from_millis(200));
    assert!(child.running(), "the first Ctrl-C waits for the chunk");
    child.signal("INT");
    assert_eq!(
        child.wait(Duration::from_secs(20)).code(),
        Some(EXIT_INTERRUPTED)
    );
    assert!(!out.exists(), "left {:?}", names(&out));
}

/// Ctrl-C, SIGTERM and SIGHUP while `simulate` stages its files: no temporary file, no new
/// directory, and an earlier run's files untouched. (A debug-build hook slows the staging.)
#[test]
fn signals_during_a_commit_leave_nothing_half_made() {
    if !cfg!(debug_assertions) {
        return; // the staging delay hook exists in debug builds only
    }
    let tmp = tempfile::tempdir().unwrap();
    let scenario = example("fig04-spline-none.toml");
    let slow = [("FLEXARM_TEST_STAGE_DELAY_MS", "400")];
    for sig in ["INT", "TERM", "HUP"] {
        let out = tmp.path().join(format!("new-{sig}"));
        let mut child = Running::spawn(&["simulate", &scenario, "-o", s(&out)], &slow);
        wait_until("staging", || has_temp(&out, ".response.csv.tmp-"));
        child.signal(sig);
        assert_eq!(child.wait(DEADLINE).code(), Some(EXIT_INTERRUPTED), "{sig}");
        assert!(!out.exists(), "{sig}: left {:?}", names(&out));
    }
    // Into a directory with an earlier run (and a file of the user's).
    let out = tmp.path().join("old");
    fs::create_dir(&out).unwrap();
    for f in ["response.csv", "metrics.json", "notes.txt"] {
        fs::write(out.join(f), "OLD").unwrap();
    }
    let mut child = Running::spawn(&["simulate", &scenario, "-o", s(&out)], &slow);
    wait_until("staging", || has_temp(&out, ".response.csv.tmp-"));
    child.signal("TERM");
    assert_eq!(child.wait(DEADLINE).code(), Some(EXIT_INTERRUPTED));
    assert_eq!(names(&out), ["metrics.json", "notes.txt", "response.csv"]);
    for f in ["response.csv", "metrics.json"] {
        assert_eq!(fs::read_to_string(out.join(f)).unwrap(), "OLD");
    }
}

/// An unwritable target names the path and leaves nothing behind; so does a directory in the
/// way of one output file (checked before anything is renamed: the old files stay).
#[test]
fn write_errors_name_the_path_and_leave_nothing() {
    let scenario = example("fig04-spline-none.toml");
    #[cfg(target_os = "linux")]
    for (out, named) in [
        ("/sys", "/sys/.flexarm.lock"),
        ("/sys/flexarm-test-out/x", "/sys/flexarm-test-out"),
    ] {
        let o = run(&["simulate", &scenario, "-o", out]);
        assert_eq!(o.status.code(), Some(EXIT_FAILURE), "{}", o.stderr);
        assert!(o.stderr.contains(&format!("`{named}`")), "{}", o.stderr);
    }
    let tmp = tempfile::tempdir().unwrap();
    #[cfg(unix)]
    if !is_root() {
        use std::os::unix::fs::PermissionsExt;
        let ro = tmp.path().join("ro");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        let o = run(&["simulate", &scenario, "-o", s(&ro)]);
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
        assert_eq!(o.status.code(), Some(EXIT_FAILURE), "{}", o.stderr);
        assert!(o.stderr.contains(s(&ro)), "{}", o.stderr);
        assert!(names(&ro).is_empty());
    }
    let out = tmp.path().join("old");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("response.csv"), "OLD").unwrap();
    fs::create_dir(out.join("metrics.json")).unwrap();
    let o = run(&["simulate", &scenario, "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(EXIT_FAILURE), "{}", o.stderr);
    assert!(o.stderr.contains("metrics.json"), "{}", o.stderr);
    assert_eq!(names(&out), ["metrics.json", "response.csv"]);
    assert_eq!(fs::read_to_string(out.join("response.csv")).unwrap(), "OLD");
}

#[cfg(unix)]
fn is_root() -> bool {
    use std::os::unix::fs::MetadataExt;
    fs::metadata("/proc/self").is_ok_and(|m| m.uid() == 0)
}

/// Issue: a sweep with `base = "/dev/zero"` grew to 11 GB. Every input file must be a regular
/// file under the size limit; the error names the path, and nothing is written.
#[test]
fn inputs_must_be_regular_files_under_the_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let big = tmp.path().join("big.toml");
    fs::File::create(&big)
        .unwrap()
        .set_len(16 * 1024 * 1024 + 1)
        .unwrap();
    let mut cases = vec![
        ("/dev/zero".to_string(), "character device"),
        (s(tmp.path()).to_string(), "a directory"),
        (s(&big).to_string(), "16 MiB"),
    ];
    let fifo = tmp.path().join("fifo");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        cases.push((s(&fifo).to_string(), "FIFO"));
    }
    for (input, why) in &cases {
        for args in [
            vec!["simulate", input.as_str(), "-o", s(&out)],
            vec!["params", input.as_str()],
        ] {
            let o = run(&args);
            assert_eq!(o.status.code(), Some(EXIT_FAILURE), "{args:?}");
            assert!(
                o.stderr.contains(&format!("`{input}`")) && o.stderr.contains(why),
                "{args:?}: {}",
                o.stderr
            );
            assert!(!out.exists());
        }
    }
    // As a sweep's base: a located error at `base`.
    let sweep = tmp.path().join("z.toml");
    fs::write(
        &sweep,
        "base = \"/dev/zero\"\n[vary]\n\"arm.mass_kg\" = [0.4]\n",
    )
    .unwrap();
    let o = run(&["sweep", s(&sweep), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(EXIT_FAILURE));
    assert!(
        o.stderr.contains("`/dev/zero`")
            && o.stderr.contains("character device")
            && o.stderr.contains("z.toml:1:8"),
        "{}",
        o.stderr
    );
    assert!(!out.exists());
    // And as the sweep file itself.
    let o = run(&["sweep", "/dev/zero", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(EXIT_FAILURE));
    assert!(o.stderr.contains("`/dev/zero`"), "{}", o.stderr);
}

/// `sweep` takes `-o` like every other subcommand.
#[test]
fn sweep_takes_the_short_out_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_files(tmp.path(), 2);
    let out = tmp.path().join("out");
    let o = run(&["sweep", s(&sweep), "-o", s(&out)]);
    assert!(o.status.success(), "{}", o.stderr);
    assert_eq!(valid_sweep_csv(&out.join("sweep.csv")), 2);
}

/// Issue: `bode.csv` began with a `#` line that plain CSV readers took as a row. It is plain
/// CSV now (header first, every row numbers); the labels are in `bode.json`.
#[test]
fn bode_csv_is_plain_csv_with_a_json_sidecar() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bode");
    let o = run(&["bode", &example("fig11-double-lead.toml"), "-o", s(&out)]);
    assert!(o.status.success(), "{}", o.stderr);
    let csv = fs::read_to_string(out.join("bode.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "omega_rad_s");
    assert_eq!(header.last(), Some(&"total_phase_deg"));
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        assert!(cells.iter().all(|c| c.parse::<f64>().is_ok()), "{line}");
    }
    let side: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("bode.json")).unwrap()).unwrap();
    let curves = side["curves"].as_array().unwrap();
    assert_eq!(curves.last().unwrap()["prefix"], "total");
    for c in curves {
        let p = c["prefix"].as_str().unwrap();
        assert!(header.contains(&format!("{p}_magnitude").as_str()), "{p}");
        assert!(!c["label"].as_str().unwrap().is_empty());
    }
    assert!(side["gain_per_s"].as_f64().unwrap() > 0.0);
}

/// A run releases its lock: the same directory can be written again at once, and no lock
/// file stays behind.
#[test]
fn a_locked_directory_is_released_after_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let args = ["bode", &example("fig11-double-lead.toml"), "-o", s(&out)];
    for _ in 0..2 {
        let o = super::flexarm(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_clean(&out);
}

/// Issue 11: values far beyond any rig (which put `inf` into response.csv, drew a NaN tick, or
/// were reported at the wrong key or none) are refused at parse time, located at the key the
/// file gave, the value shown as written; nothing is written.
#[test]
fn out_of_range_values_are_refused_at_their_key() {
    for (text, key, line, column) in [
        (
            "[hardware]\nhub_noise_deg = 1e308\n",
            "hardware.hub_noise_deg",
            2,
            17,
        ),
        (
            "[hardware]\naccel_noise_deg_s2 = 1e308\n",
            "hardware.accel_noise_deg_s2",
            2,
            22,
        ),
        (
            "[metrics]\nsettling_band_deg = 1e308\n",
            "metrics.settling_band_deg",
            2,
            21,
        ),
        (
            "[arm]\nstiffness_n_per_m = 1e308\n",
            "arm.stiffness_n_per_m",
            2,
            21,
        ),
        (
            "[arm.beam]\nlength_m = 1e-320\n",
            "arm.beam.length_m",
            2,
            12,
        ),
        (
            "[simulation]\nduration_s = 1e308\n",
            "simulation.duration_s",
            2,
            14,
        ),
        (
            "[feedback]\nscheme = \"double_lead\"\nlead_s = 1e308\n",
            "feedback.lead_s",
            3,
            10,
        ),
        ("name = \"a\\u001b[31mred\"\n", "name", 1, 8),
        ("[hardware]\nseed = -1\n", "hardware.seed", 2, 8),
    ] {
        super::assert_rejected(text, key, line, column);
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("bad.toml");
        fs::write(&file, text).unwrap();
        let o = super::flexarm(&["params", file.to_str().unwrap()]);
        let err = stderr(&o);
        assert!(
            !err.contains("0000000000"),
            "{key}: a long number in\n{err}"
        );
        assert!(
            !err.contains("NaN") && !err.contains("inf"),
            "{key}:\n{err}"
        );
    }
}
