//! [`ScenarioError`]: one problem in a scenario file, located by file, line, column and key path,
//! with a rendered multi-line diagnostic that shows the offending line with a caret.

use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};
use std::fmt;
use std::ops::Range;

/// One error in a scenario text: where it is and what is wrong.
///
/// [`Display`](fmt::Display) gives one line, `file:line:column: key: message`;
/// [`ScenarioError::rendered`] gives the full diagnostic with the source line and a caret:
///
/// ```text
/// error: `arm.mass_kg` must be positive (got -0.6)
///  --> bad.toml:4:11
///   |
/// 4 | mass_kg = -0.6
///   |           ^^^^ not positive
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError(Box<Inner>);

/// The fields, boxed so that a `Result<_, ScenarioError>` stays one pointer wide.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Inner {
    file: String,
    line: usize,
    column: usize,
    key: String,
    message: String,
    help: Option<String>,
    rendered: String,
}

impl ScenarioError {
    /// Builds the error for the byte range `span` of `source` and renders the diagnostic.
    ///
    /// `key` is the dotted key path (`"arm.mass_kg"`; empty for a TOML syntax error), `message`
    /// the full sentence, `label` the short text under the caret, `help` an optional hint.
    pub(crate) fn new(
        source: &str,
        file: &str,
        span: Range<usize>,
        key: &str,
        message: String,
        label: &str,
        help: Option<String>,
    ) -> Self {
        let loc = Location::of(source, span);
        let file = if file.is_empty() {
            "<scenario>".to_string()
        } else {
            file.to_string()
        };
        let rendered = render(&file, &loc, &message, label, help.as_deref());
        Self(Box::new(Inner {
            file,
            line: loc.line,
            column: loc.column,
            key: key.to_string(),
            message,
            help,
            rendered,
        }))
    }

    /// The file name the text came from, as handed to the parser.
    pub fn file(&self) -> &str {
        &self.0.file
    }

    /// 1-based line of the offending text.
    pub fn line(&self) -> usize {
        self.0.line
    }

    /// 1-based column (in characters) of the offending text.
    pub fn column(&self) -> usize {
        self.0.column
    }

    /// The dotted key path at fault (`"command.acceleration_deg_s2"`); empty for a TOML syntax
    /// error that belongs to no key.
    pub fn key(&self) -> &str {
        &self.0.key
    }

    /// What is wrong, as one sentence.
    pub fn message(&self) -> &str {
        &self.0.message
    }

    /// A hint (`did you mean …?`, the valid names), if there is one.
    pub fn help(&self) -> Option<&str> {
        self.0.help.as_deref()
    }

    /// The multi-line diagnostic: the message, `--> file:line:column`, the source line with a
    /// caret under the offending text, and the hint.
    pub fn rendered(&self) -> &str {
        &self.0.rendered
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.0;
        write!(f, "{}:{}:{}: {}", e.file, e.line, e.column, e.message)?;
        if let Some(h) = &e.help {
            write!(f, " ({h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

/// The line holding a span, and the span within it.
struct Location<'s> {
    /// 1-based line number.
    line: usize,
    /// 1-based column in characters.
    column: usize,
    /// The text of the line, without its line break.
    text: &'s str,
    /// The span relative to `text`, clamped to it, on character boundaries.
    local: Range<usize>,
}

impl<'s> Location<'s> {
    fn of(source: &'s str, span: Range<usize>) -> Self {
        let start = floor_char_boundary(source, span.start.min(source.len()));
        let end = floor_char_boundary(source, span.end.clamp(start, source.len()));
        let line_start = source[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = source[start..]
            .find('\n')
            .map_or(source.len(), |i| start + i);
        let mut text = &source[line_start..line_end];
        if let Some(t) = text.strip_suffix('\r') {
            text = t;
        }
        let line = source[..start].matches('\n').count() + 1;
        let column = source[line_start..start].chars().count() + 1;
        let lo = (start - line_start).min(text.len());
        let mut hi = (end.min(line_start + text.len()))
            .saturating_sub(line_start)
            .max(lo);
        if hi == lo {
            // An empty span: point at the character there, if any.
            hi = text[lo..].chars().next().map_or(lo, |c| lo + c.len_utf8());
        }
        Self {
            line,
            column,
            text,
            local: lo..hi,
        }
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn render(
    file: &str,
    loc: &Location<'_>,
    message: &str,
    label: &str,
    help: Option<&str>,
) -> String {
    // Only the offending line is handed to the renderer (with its line number), so the cost does
    // not grow with the file and the renderer never sees a span that is not on a character
    // boundary of its source.
    let snippet = Snippet::source(loc.text)
        .line_start(loc.line)
        .path(file)
        .annotation(AnnotationKind::Primary.span(loc.local.clone()).label(label));
    let main = Level::ERROR.primary_title(message).element(snippet);
    let text = match help {
        Some(h) => {
            Renderer::plain().render(&[main, Group::with_title(Level::HELP.secondary_title(h))])
        }
        None => Renderer::plain().render(&[main]),
    };
    // The renderer puts the column of the span's first character after the path; make sure it
    // is ours (1-based, in characters) even if its conventions change.
    let expected = format!("{file}:{}:{}", loc.line, loc.column);
    if text.contains(&expected) {
        text
    } else {
        format!("{text}\n  at {expected}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_counts_lines_and_characters() {
        let src = "a = 1\n# ü comment\nbé = -2\n";
        let at = src.find("-2").unwrap();
        let l = Location::of(src, at..at + 2);
        assert_eq!((l.line, l.column), (3, 6));
        assert_eq!(l.text, "bé = -2");
        assert_eq!(&l.text[l.local.clone()], "-2");
    }

    #[test]
    fn location_survives_odd_spans() {
        let src = "x = \"é\"\r\n";
        #[allow(clippy::reversed_empty_ranges)] // a reversed span must not panic either
        let spans = [0..0, 5..6, 6..100, 100..200, 9..9, 3..1];
        for span in spans {
            let l = Location::of(src, span);
            assert!(l.local.end <= l.text.len());
        }
        let l = Location::of("", 0..0);
        assert_eq!((l.line, l.column), (1, 1));
    }

    #[test]
    fn rendered_shows_line_and_caret() {
        let src = "[arm]\nmass_kg = -0.6\n";
        let at = src.find("-0.6").unwrap();
        let e = ScenarioError::new(
            src,
            "bad.toml",
            at..at + 4,
            "arm.mass_kg",
            "`arm.mass_kg` must be positive (got -0.6)".into(),
            "not positive",
            Some("a hint".into()),
        );
        assert_eq!((e.line(), e.column()), (2, 11));
        let r = e.rendered();
        assert!(r.contains("bad.toml:2:11"), "{r}");
        assert!(r.contains("mass_kg = -0.6"), "{r}");
        assert!(r.contains("^^^^ not positive"), "{r}");
        assert!(r.contains("help: a hint"), "{r}");
        assert_eq!(
            e.to_string(),
            "bad.toml:2:11: `arm.mass_kg` must be positive (got -0.6) (a hint)"
        );
    }
}
