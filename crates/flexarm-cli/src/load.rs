//! Reading input files (the library never touches the file system). Every file the tool
//! reads goes through [`read_capped`]: only regular files, and no more than a named limit, so
//! `base = "/dev/zero"`, a FIFO or a directory is one clear error instead of a hang or an
//! unbounded read.

use anyhow::{anyhow, bail, Context};
use flexarm::scenario::Scenario;
use std::fs::{self, File};
use std::io::Read;
use std::path::Path;

/// The largest TOML file read (scenario, sweep file, sweep base): 16 MiB. The shipped
/// scenarios are a few kB; a file this large is a mistake.
pub const MAX_TOML_BYTES: u64 = 16 * 1024 * 1024;

/// The largest table read (CSV logs, command tables): 256 MiB, about ten million rows of a
/// few columns.
pub const MAX_TABLE_BYTES: u64 = 256 * 1024 * 1024;

/// Reads and validates the scenario at `path`; without a path, the paper's default.
///
/// # Errors
/// An unreadable file (with its path), or the scenario's diagnostic.
pub fn scenario(path: Option<&Path>) -> anyhow::Result<Scenario> {
    let Some(path) = path else {
        return Ok(Scenario::paper_default());
    };
    let text = toml_text(path, "scenario file")?;
    scenario_text(&text, path)
}

/// Validates the scenario `text` read from `path`: the files it names (`[command] file`) are
/// read relative to `path`'s directory through [`read_capped`] (regular files only, at most
/// [`MAX_TABLE_BYTES`]).
///
/// # Errors
/// The scenario's diagnostic (a file it names that cannot be read is located at its key).
pub fn scenario_text(text: &str, path: &Path) -> anyhow::Result<Scenario> {
    let read = relative_reader(path);
    Ok(Scenario::from_toml_str_with_files(
        text,
        &path.display().to_string(),
        &read,
    )?)
}

/// The reader of the files a scenario (or sweep base) at `path` names: relative paths from
/// its directory, absolute ones as they are; each through [`read_capped`]
/// ([`MAX_TABLE_BYTES`]). It returns the path shown in errors and the text.
pub fn relative_reader(path: &Path) -> impl Fn(&str) -> Result<(String, String), String> {
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    move |name: &str| {
        let p = dir.join(name);
        let shown = p.display().to_string();
        read_capped(&p, "command table", MAX_TABLE_BYTES, "tables")
            .map(|text| (shown, text))
            .map_err(|e| {
                // The cause without the path repeated (the diagnostic names it).
                e.chain()
                    .last()
                    .map_or_else(|| e.to_string(), |c| c.to_string())
            })
    }
}

/// A TOML file's text, at most [`MAX_TOML_BYTES`]; `what` names it in errors
/// ("scenario file", "sweep file", "base scenario").
///
/// # Errors
/// As [`read_capped`].
pub fn toml_text(path: &Path, what: &str) -> anyhow::Result<String> {
    read_capped(path, what, MAX_TOML_BYTES, "TOML files")
}

/// A table's text (a CSV log, a command table), at most [`MAX_TABLE_BYTES`].
///
/// # Errors
/// As [`read_capped`].
pub fn table_text(path: &Path, what: &str) -> anyhow::Result<String> {
    read_capped(path, what, MAX_TABLE_BYTES, "tables")
}

/// Reads the UTF-8 text of the regular file at `path`, refusing anything else (a directory, a
/// FIFO, a device such as `/dev/zero`, a socket) before opening it, and refusing more than
/// `cap` bytes (`input` names the kind of file in that message; checked from the size, and again while reading, for files that grow or do not
/// report a size). Symbolic links are followed.
///
/// # Errors
/// The file is missing or unreadable, not a regular file, larger than `cap` or not UTF-8; the
/// message names `what` and `path`.
pub fn read_capped(path: &Path, what: &str, cap: u64, input: &str) -> anyhow::Result<String> {
    let ctx = || format!("cannot read {what} `{}`", path.display());
    let too_large = |size: &str| {
        anyhow!(
            "{}: it has {size}, more than the {} limit on {input}",
            ctx(),
            human_bytes(cap)
        )
    };
    let meta = fs::metadata(path).with_context(ctx)?;
    if !meta.is_file() {
        bail!("{}: {}, not a regular file", ctx(), kind(&meta.file_type()));
    }
    if meta.len() > cap {
        return Err(too_large(&format!("{} bytes", meta.len())));
    }
    let file = File::open(path).with_context(ctx)?;
    // The path may have been replaced between the check and the open.
    let meta = file.metadata().with_context(ctx)?;
    if !meta.is_file() {
        bail!("{}: {}, not a regular file", ctx(), kind(&meta.file_type()));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(cap) as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .with_context(ctx)?;
    if bytes.len() as u64 > cap {
        return Err(too_large(&format!("{} bytes or more", cap + 1)));
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            ctx(),
            e.utf8_error().valid_up_to()
        )
    })
}

fn kind(t: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "it is a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "it is a character device";
        }
        if t.is_block_device() {
            return "it is a block device";
        }
        if t.is_socket() {
            return "it is a socket";
        }
    }
    if t.is_dir() {
        "it is a directory"
    } else {
        "it is a special file"
    }
}

fn human_bytes(n: u64) -> String {
    if n >= 1 << 20 && n.is_multiple_of(1 << 20) {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_and_kinds_are_refused_with_the_path() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("t.csv");
        fs::write(&f, "a,b\n1,2\n").unwrap();
        assert_eq!(table_text(&f, "log").unwrap(), "a,b\n1,2\n");
        let e = format!("{:#}", read_capped(&f, "log", 4, "tests").unwrap_err());
        assert!(e.contains("t.csv") && e.contains("4 bytes"), "{e}");
        let e = format!("{:#}", table_text(tmp.path(), "log").unwrap_err());
        assert!(e.contains("a directory"), "{e}");
        fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(format!("{:#}", table_text(&f, "log").unwrap_err()).contains("UTF-8"));
        assert_eq!(human_bytes(MAX_TOML_BYTES), "16 MiB");
    }
}
