//! Writing results: atomic file writes, output directories that appear only when complete, and
//! CSV formatting. Shared by every subcommand that writes files.

use anyhow::{bail, Context};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed and
/// synced, then renamed over `path`. A reader sees the old file or the new one, never a part.
///
/// # Errors
/// Any I/O error, with the path; the temporary file is removed.
#[allow(dead_code)] // the shared helper for subcommands that write single files
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write `{}`", path.display()))
}

/// `dir/.name.tmp-<pid>`: hidden, in the target's directory (so the rename stays on one file
/// system), unique per process.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// A set of files to be written together into one directory. Nothing touches the disk until
/// [`Outputs::commit`]; everything must have been computed and validated before.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(String, Vec<u8>)>,
}

impl Outputs {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file `name` (relative to the directory) with its contents.
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), bytes.into()));
    }

    /// The file names, in the order added.
    pub fn names(&self) -> Vec<&str> {
        self.files.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Creates `dir` if needed and writes every file atomically. All files are staged as
    /// temporary files first and renamed only when all were written, so a failure leaves
    /// nothing behind (and removes `dir` again if this call created it).
    ///
    /// # Errors
    /// `dir` exists and is not a directory, or any I/O error.
    pub fn commit(&self, dir: &Path) -> anyhow::Result<()> {
        if dir.exists() && !dir.is_dir() {
            bail!("`{}` exists and is not a directory", dir.display());
        }
        let created = !dir.exists();
        fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory `{}`", dir.display()))?;
        let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
        let stage = (|| -> anyhow::Result<()> {
            for (name, bytes) in &self.files {
                let target = dir.join(name);
                let tmp = temp_path(&target);
                let mut f = fs::File::create(&tmp)
                    .with_context(|| format!("cannot write `{}`", target.display()))?;
                staged.push((tmp.clone(), target.clone()));
                f.write_all(bytes)
                    .and_then(|()| f.sync_all())
                    .with_context(|| format!("cannot write `{}`", target.display()))?;
            }
            for (tmp, target) in &staged {
                fs::rename(tmp, target)
                    .with_context(|| format!("cannot write `{}`", target.display()))?;
            }
            Ok(())
        })();
        if stage.is_err() {
            for (tmp, _) in &staged {
                let _ = fs::remove_file(tmp);
            }
            if created {
                let _ = fs::remove_dir(dir);
            }
        }
        stage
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

/// Writes one line to stdout. A closed pipe (`flexarm analyze … --json | head`) ends the output
/// quietly instead of panicking as `println!` does; any other write error is returned.
///
/// # Errors
/// A write error other than a broken pipe.
pub fn print_line(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}

/// `println!` through [`print_line`], for functions returning `anyhow::Result`.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::io::print_line("")?
    };
    ($($t:tt)*) => {
        $crate::io::print_line(&format!($($t)*))?
    };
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
