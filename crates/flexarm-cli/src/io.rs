//! Writing results: temporary files that never outlive the run, output directories locked for
//! one writer and committed all together, and CSV/JSON formatting. Shared by every subcommand
//! that writes files.
//!
//! The pieces, and how they fit (docs/reliability.md has the contract):
//! - [`TempFile`]: a hidden `.name.tmp-PID-N` file beside its target (unique per process and
//!   per call), registered *before* it is created so that a signal can always remove it, and
//!   removed on drop unless committed.
//! - [`DirLock`]: an exclusive lock (`DIR/.flexarm.lock`, `flock` through `File::try_lock`)
//!   held for the whole run; a second writer to the same directory is refused at once. On drop
//!   it removes the lock file, and the directories it created if nothing was committed there.
//! - [`Outputs`]: the set of files one run produces. [`Outputs::commit`] stages every file as
//!   a temporary file, then — holding the registry, so a signal waits — removes the set's stale
//!   members and renames the new ones into place.
//! - [`abandon_all`]: what a signal does before the process exits.

use anyhow::{anyhow, bail, Context};
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// The lock file inside an output directory while a run writes there (removed at the end).
pub const LOCK_FILE: &str = ".flexarm.lock";

/// Everything on disk that this process made and has not committed yet.
#[derive(Debug)]
pub struct Registry {
    /// Temporary files (each registered before it is created).
    temps: Vec<PathBuf>,
    /// Locked output directories.
    dirs: Vec<HeldDir>,
    /// Directories into which something was committed (they stay, whatever happens later).
    committed: Vec<PathBuf>,
}

#[derive(Debug)]
struct HeldDir {
    dir: PathBuf,
    lock_path: PathBuf,
    /// The open lock file: closing it releases the lock.
    _file: File,
    /// Directories created for this one, deepest first (removed again if nothing was committed).
    created: Vec<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    temps: Vec::new(),
    dirs: Vec::new(),
    committed: Vec::new(),
});

fn registry() -> MutexGuard<'static, Registry> {
    // A panic while holding it cannot leave it inconsistent (every update is one push/remove).
    REGISTRY.lock().unwrap_or_else(|p| p.into_inner())
}

/// Removes every temporary file, lock file and uncommitted directory of this process, for a
/// signal handler about to exit. Waits for a commit in its rename phase; the returned guard
/// keeps every other thread from staging or committing anything afterwards.
pub fn abandon_all() -> (MutexGuard<'static, Registry>, Abandoned) {
    let mut reg = registry();
    let mut removed = 0;
    for t in reg.temps.drain(..) {
        if fs::remove_file(t).is_ok() {
            removed += 1;
        }
    }
    let committed = reg.committed.clone();
    for d in reg.dirs.drain(..) {
        release_held(d, &committed);
    }
    (reg, Abandoned { removed, committed })
}

/// What [`abandon_all`] found: how many unfinished (temporary) files it removed, and the
/// directories that already hold this run's committed outputs (complete sets: a commit's
/// renames finish before the clean-up starts).
#[derive(Debug)]
pub struct Abandoned {
    /// Temporary files removed.
    pub removed: usize,
    /// Directories into which this run committed outputs.
    pub committed: Vec<PathBuf>,
}

impl Abandoned {
    /// The line a signal prints: what is on disk, in words.
    pub fn message(&self) -> String {
        let dirs = self
            .committed
            .iter()
            .map(|d| format!("`{}`", d.display()))
            .collect::<Vec<_>>()
            .join(", ");
        match (self.committed.is_empty(), self.removed) {
            (true, 0) => "flexarm: interrupted; nothing was written".into(),
            (true, _) => {
                "flexarm: interrupted; unfinished outputs removed, nothing was written".into()
            }
            (false, 0) => format!(
                "flexarm: interrupted after the outputs were written: {dirs} holds the complete \
                 new set"
            ),
            (false, _) => format!(
                "flexarm: interrupted; the outputs committed to {dirs} are complete and stay, \
                 unfinished ones were removed"
            ),
        }
    }
}

/// The directories into which this process committed outputs.
pub fn committed_dirs() -> Vec<PathBuf> {
    registry().committed.clone()
}

fn release_held(d: HeldDir, committed: &[PathBuf]) {
    // Unlinked while still locked; whoever opened it meanwhile sees a replaced file and retries.
    let _ = fs::remove_file(&d.lock_path);
    if !committed.contains(&d.dir) {
        remove_created(&d.created);
    }
}

fn remove_created(created: &[PathBuf]) {
    // Deepest first; `remove_dir` only removes empty directories, so nothing else is lost.
    for c in created {
        if fs::remove_dir(c).is_err() {
            break;
        }
    }
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// `dir/.name.tmp-<pid>-<n>`: hidden, beside the target (so the rename stays on one file
/// system), unique per process and per call.
fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// A temporary file that becomes `target` only through [`Outputs::commit`] or
/// [`write_atomic`]; removed when dropped otherwise.
#[derive(Debug)]
pub struct TempFile {
    path: PathBuf,
    target: PathBuf,
    file: File,
    persisted: bool,
}

impl TempFile {
    /// Creates the temporary file for `target` (new, exclusive).
    ///
    /// # Errors
    /// The file cannot be created; the message names `target`.
    pub fn create(target: &Path) -> anyhow::Result<Self> {
        let path = temp_path(target);
        let mut reg = registry();
        reg.temps.push(path.clone());
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(file) => Ok(Self {
                path,
                target: target.to_path_buf(),
                file,
                persisted: false,
            }),
            Err(e) => {
                reg.temps.retain(|p| p != &path);
                Err(anyhow::Error::from(e).context(format!("cannot write `{}`", target.display())))
            }
        }
    }

    /// The file it will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes the contents to the disk.
    ///
    /// # Errors
    /// An I/O error, naming the target.
    pub fn sync(&self) -> anyhow::Result<()> {
        self.file
            .sync_all()
            .with_context(|| format!("cannot write `{}`", self.target.display()))
    }

    /// Renames it over its target; the caller holds the registry (so a signal waits).
    fn persist(&mut self, reg: &mut Registry) -> anyhow::Result<()> {
        fs::rename(&self.path, &self.target)
            .with_context(|| format!("cannot write `{}`", self.target.display()))?;
        self.persisted = true;
        reg.temps.retain(|p| p != &self.path);
        Ok(())
    }
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.persisted {
            let _ = fs::remove_file(&self.path);
            registry().temps.retain(|p| p != &self.path);
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed and
/// synced, then renamed over `path`. A reader sees the old file or the new one, never a part.
///
/// # Errors
/// Any I/O error, with the path; the temporary file is removed.
#[allow(dead_code)] // the shared helper for subcommands that write single files
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let mut tmp = TempFile::create(path)?;
    tmp.write_all(bytes)
        .with_context(|| format!("cannot write `{}`", path.display()))?;
    tmp.sync()?;
    tmp.persist(&mut registry())
}

/// The exclusive right to write into one output directory, held for a run.
///
/// `main` takes it for the `--out` of every subcommand before anything else, so a second run
/// writing to the same directory is refused at once; [`Outputs::commit`] takes it itself when
/// the caller does not hold it.
#[derive(Debug)]
pub struct DirLock {
    dir: PathBuf,
}

impl DirLock {
    /// Creates `dir` (and missing parents) if needed and locks it.
    ///
    /// # Errors
    /// `dir` is not a directory or cannot be created, the lock file cannot be created, or
    /// another run holds the lock (the message names the directory and that run's process id).
    pub fn acquire(dir: &Path) -> anyhow::Result<Self> {
        // Held throughout, so a signal sees the directories and the lock file either not yet
        // made or registered.
        let mut reg = registry();
        if let Ok(m) = fs::metadata(dir) {
            if !m.is_dir() {
                bail!("`{}` exists and is not a directory", dir.display());
            }
        }
        if reg.dirs.iter().any(|d| d.dir == dir) {
            bail!("internal: `{}` is locked twice", dir.display());
        }
        let created = create_dirs(dir)?;
        let lock_path = dir.join(LOCK_FILE);
        match lock_file(&lock_path, dir) {
            Ok(file) => {
                reg.dirs.push(HeldDir {
                    dir: dir.to_path_buf(),
                    lock_path,
                    _file: file,
                    created,
                });
                Ok(Self {
                    dir: dir.to_path_buf(),
                })
            }
            Err(e) => {
                remove_created(&created);
                Err(e)
            }
        }
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let mut reg = registry();
        if let Some(i) = reg.dirs.iter().position(|d| d.dir == self.dir) {
            let d = reg.dirs.remove(i);
            let committed = reg.committed.clone();
            release_held(d, &committed);
        }
    }
}

fn holds_lock(dir: &Path) -> bool {
    registry().dirs.iter().any(|d| d.dir == dir)
}

/// Creates `dir` and its missing parents; returns those it created, deepest first.
fn create_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let missing: Vec<&Path> = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && fs::symlink_metadata(a).is_err())
        .collect();
    let mut created = Vec::new();
    for d in missing.iter().rev() {
        match fs::create_dir(d) {
            Ok(()) => created.insert(0, d.to_path_buf()),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(e) => {
                remove_created(&created);
                return Err(anyhow::Error::from(e)
                    .context(format!("cannot create directory `{}`", d.display())));
            }
        }
    }
    Ok(created)
}

/// Opens and locks `lock_path` without waiting, and writes this process's id into it.
fn lock_file(lock_path: &Path, dir: &Path) -> anyhow::Result<File> {
    let cannot = || format!("cannot create the lock file `{}`", lock_path.display());
    // The previous holder unlinks the file as it ends; if it did so between our open and our
    // lock, we hold a lock on a removed file: open again.
    for _ in 0..16 {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(lock_path)
            .with_context(cannot)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let holder = fs::read_to_string(lock_path)
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok())
                    .map_or(String::new(), |pid| format!(" (process {pid})"));
                bail!(
                    "output directory `{}` is in use by another flexarm run{holder}: \
                     wait for it to finish or choose another --out (lock file `{}`)",
                    dir.display(),
                    lock_path.display()
                );
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(anyhow::Error::from(e)
                    .context(format!("cannot lock `{}`", lock_path.display())))
            }
        }
        if !same_file(&file, lock_path) {
            continue;
        }
        file.set_len(0)
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .with_context(cannot)?;
        return Ok(file);
    }
    Err(anyhow!(
        "cannot lock `{}`: it keeps being replaced",
        lock_path.display()
    ))
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

#[derive(Debug)]
enum Content {
    Bytes(Vec<u8>),
    Staged(TempFile),
    Taken,
}

/// The set of files one run writes into one directory. Nothing touches the disk until
/// [`Outputs::commit`]; everything must have been computed and validated before.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(String, Content)>,
    stale: Vec<String>,
}

impl Outputs {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file `name` (relative to the directory) with its contents.
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), Content::Bytes(bytes.into())));
    }

    /// Adds a file already written as a temporary file (a streamed CSV); its target must be
    /// `name` in the directory given to [`Outputs::commit`].
    pub fn add_staged(&mut self, name: impl Into<String>, file: TempFile) {
        self.files.push((name.into(), Content::Staged(file)));
    }

    /// Names a member of this run's output set that this run does not produce (a plot of an
    /// interrupted sweep): an old file of that name is removed by the commit, so the directory
    /// never mixes two runs' outputs.
    pub fn remove_stale(&mut self, name: impl Into<String>) {
        self.stale.push(name.into());
    }

    /// The file names, in the order added.
    pub fn names(&self) -> Vec<&str> {
        self.files.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Writes the set into `dir`: every file is staged as a temporary file first; only when
    /// all were written are stale members removed and the new files renamed into place (the
    /// rename phase holds the registry, so a signal waits for it). Any failure before that
    /// leaves nothing behind (and `dir` is removed again if this run created it).
    ///
    /// # Errors
    /// `dir` exists and is not a directory, another run holds it, a target is a directory,
    /// or any I/O error (naming the file).
    pub fn commit(&mut self, dir: &Path) -> anyhow::Result<()> {
        let _own_lock = if holds_lock(dir) {
            None
        } else {
            Some(DirLock::acquire(dir)?)
        };
        let mut staged: Vec<TempFile> = Vec::with_capacity(self.files.len());
        for (name, content) in &mut self.files {
            let target = dir.join(name.as_str());
            if fs::symlink_metadata(&target).is_ok_and(|m| m.is_dir()) {
                bail!(
                    "cannot write `{}`: a directory is in the way",
                    target.display()
                );
            }
            match std::mem::replace(content, Content::Taken) {
                Content::Bytes(bytes) => {
                    let mut t = TempFile::create(&target)?;
                    t.write_all(&bytes)
                        .with_context(|| format!("cannot write `{}`", target.display()))?;
                    t.sync()?;
                    staged.push(t);
                }
                Content::Staged(t) => {
                    if t.target() != target {
                        bail!(
                            "internal: `{}` staged for `{}`",
                            t.target().display(),
                            target.display()
                        );
                    }
                    staged.push(t);
                }
                Content::Taken => bail!("internal: `{}` committed twice", target.display()),
            }
            test_hooks::after_staging();
        }
        let result = {
            let mut reg = registry();
            let mut changed = false;
            let r = (|| -> anyhow::Result<()> {
                for name in &self.stale {
                    let p = dir.join(name);
                    match fs::remove_file(&p) {
                        Ok(()) => changed = true,
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => {
                            return Err(anyhow::Error::from(e)
                                .context(format!("cannot remove the stale `{}`", p.display())))
                        }
                    }
                }
                for t in &mut staged {
                    t.persist(&mut reg)?;
                    changed = true;
                }
                Ok(())
            })();
            // From the first change on, the directory holds this run's outputs and stays.
            if changed && !reg.committed.iter().any(|c| c == dir) {
                reg.committed.push(dir.to_path_buf());
            }
            r
        };
        // Make the renames durable (best effort: not every file system syncs directories).
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        test_hooks::after_commit();
        // `staged` drops here: files not renamed (after a failed rename) are removed.
        result
    }
}

/// Hooks for the integration tests, compiled into debug builds only.
mod test_hooks {
    /// `FLEXARM_TEST_COMMIT_DELAY_MS=n` sleeps n ms after a commit's renames, so a test can
    /// send a signal once the complete new set is in place.
    pub fn after_commit() {
        #[cfg(debug_assertions)]
        if let Some(ms) = std::env::var("FLEXARM_TEST_COMMIT_DELAY_MS")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
        {
            std::thread::sleep(std::time::Duration::from_millis(ms));
        }
    }

    /// `FLEXARM_TEST_STAGE_DELAY_MS=n` sleeps n ms after each staged file, so a test can send
    /// a signal while a commit is in its staging phase.
    pub fn after_staging() {
        #[cfg(debug_assertions)]
        if let Some(ms) = std::env::var("FLEXARM_TEST_STAGE_DELAY_MS")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
        {
            std::thread::sleep(std::time::Duration::from_millis(ms));
        }
    }
}

/// Formats columns as CSV: the header line, then one row per sample. Every number is written
/// in the shortest form that reads back to the same `f64`, so nothing is lost.
///
/// # Errors
/// Columns of different lengths, or a header that does not match the number of columns.
pub fn csv_columns(header: &[&str], columns: &[&[f64]]) -> anyhow::Result<String> {
    if header.len() != columns.len() {
        bail!(
            "internal: {} CSV headers for {} columns",
            header.len(),
            columns.len()
        );
    }
    let n = columns.first().map_or(0, |c| c.len());
    if let Some(bad) = columns.iter().position(|c| c.len() != n) {
        bail!(
            "internal: CSV column `{}` has {} rows, expected {n}",
            header[bad],
            columns[bad].len()
        );
    }
    let mut out = String::with_capacity((n + 1) * 24 * columns.len().max(1));
    out.push_str(&header.join(","));
    out.push('\n');
    for i in 0..n {
        for (j, c) in columns.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            push_number(&mut out, c[i]);
        }
        out.push('\n');
    }
    Ok(out)
}

/// Appends a number in the shortest form that reads back to the same `f64`: plain decimals
/// for ordinary magnitudes, scientific notation for very small or large ones.
fn push_number(out: &mut String, x: f64) {
    use std::fmt::Write as _;
    let a = x.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// Pretty JSON with a final newline.
///
/// # Errors
/// Serialisation errors (non-finite numbers are written as `null` by `serde_json`).
pub fn json_pretty<T: serde::Serialize>(value: &T) -> anyhow::Result<Vec<u8>> {
    let mut s = serde_json::to_vec_pretty(value).context("cannot serialise JSON")?;
    s.push(b'\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_numbers() {
        let t = [0.0, 0.001, 1.0 / 3.0];
        let y = [-1e-300, 2.5, std::f64::consts::PI];
        let s = csv_columns(&["t_s", "y"], &[&t, &y]).unwrap();
        let mut lines = s.lines();
        assert_eq!(lines.next(), Some("t_s,y"));
        for (i, line) in lines.enumerate() {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v, vec![t[i], y[i]]);
        }
        assert!(csv_columns(&["a", "b"], &[&t, &y[..2]]).is_err());
    }

    #[test]
    fn outputs_appear_together_or_not_at_all() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let mut o = Outputs::new();
        o.add("a.txt", "A");
        o.add("b.txt", b"B".to_vec());
        o.commit(&dir).unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "A");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            2,
            "no temporary files left"
        );
        // A file in place of the directory: an error, and nothing else created.
        let file = tmp.path().join("file");
        fs::write(&file, "x").unwrap();
        assert!(o.commit(&file).is_err());
        // A name that cannot be written (a sub-directory that does not exist): the directory
        // this call created is removed again.
        let dir2 = tmp.path().join("out2");
        let mut bad = Outputs::new();
        bad.add("a.txt", "A");
        bad.add("missing/b.txt", "B");
        assert!(bad.commit(&dir2).is_err());
        assert!(!dir2.exists());
        // A set replaces the old set together: a stale member is removed.
        let mut again = Outputs::new();
        again.add("a.txt", "A2");
        again.remove_stale("b.txt");
        again.commit(&dir).unwrap();
        let mut names: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a.txt"]);
    }

    #[test]
    fn temp_names_are_unique_per_call() {
        let p = Path::new("/x/out/sweep.csv");
        let (a, b) = (temp_path(p), temp_path(p));
        assert_ne!(a, b);
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(&format!(".sweep.csv.tmp-{}-", std::process::id())),
            "{name}"
        );
    }

    #[test]
    fn a_dropped_temp_file_is_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let mut t = TempFile::create(&tmp.path().join("f.csv")).unwrap();
        t.write_all(b"x").unwrap();
        drop(t);
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn write_atomic_replaces() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("f.json");
        write_atomic(&p, b"1").unwrap();
        write_atomic(&p, b"2").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "2");
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
    }
}
