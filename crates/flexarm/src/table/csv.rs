//! The line and header handling of a command table's CSV text: the line ends a spreadsheet or
//! an editor writes (`\n`, `\r\n`, and the old Mac `\r`), a UTF-8 byte-order mark (Excel
//! writes one), and a first line that is not a header at all (a file given by mistake, whose
//! content an error must not echo).

/// The non-blank lines of `text` as (1-based row, byte offset, line without its end). A line
/// ends at `\r\n`, `\n` or a lone `\r`; a UTF-8 byte-order mark before the first line is
/// skipped (offsets stay those of `text`).
pub(super) fn lines(text: &str) -> Vec<(usize, usize, &str)> {
    let bytes = text.as_bytes();
    let bom = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut out = Vec::new();
    let (mut row, mut start, mut i) = (1, bom, bom);
    while i <= bytes.len() {
        let end = i == bytes.len();
        if end || bytes[i] == b'\n' || bytes[i] == b'\r' {
            let line = &text[start..i];
            if !line.trim().is_empty() {
                out.push((row, start, line));
            }
            if !end && bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n') {
                i += 1;
            }
            row += 1;
            i += 1;
            start = i;
        } else {
            i += 1;
        }
    }
    out
}

/// `text` with every lone `\r` turned into `\n` (same length, same byte offsets): the text a
/// diagnostic counts its lines in, so that a row of a CR-only file is shown at its line.
pub(crate) fn with_newlines(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    for (i, &c) in b.iter().enumerate() {
        out.push(if c == b'\r' && b.get(i + 1) != Some(&b'\n') {
            b'\n'
        } else {
            c
        });
    }
    // Only ASCII bytes were replaced by ASCII bytes: still UTF-8.
    String::from_utf8(out).unwrap_or_else(|_| text.to_string())
}

/// Whether `names` reads as a CSV header: at most 256 names, each of at most 64 characters
/// of letters, digits, `_`, `-`, `.`, `(`, `)`, `/` or spaces. Anything else is not a table
/// (a binary, a document): its first line is not repeated in an error.
pub(super) fn plausible_header(names: &[&str]) -> bool {
    names.len() <= 256
        && names.iter().all(|n| {
            n.chars().count() <= 64
                && n.chars()
                    .all(|c| c.is_alphanumeric() || " _-.()/".contains(c))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_end_and_a_bom_are_read() {
        for text in [
            "a\nb\n\nc",
            "a\r\nb\r\n\r\nc",
            "a\rb\r\rc",
            "\u{feff}a\nb\n\nc\n",
        ] {
            let rows: Vec<(usize, &str)> =
                lines(text).into_iter().map(|(r, _, l)| (r, l)).collect();
            assert_eq!(rows, [(1, "a"), (2, "b"), (4, "c")], "{text:?}");
            for (_, at, l) in lines(text) {
                assert_eq!(&text[at..at + l.len()], l);
            }
        }
        assert_eq!(with_newlines("a\rb\r\nc"), "a\nb\r\nc");
    }
}
