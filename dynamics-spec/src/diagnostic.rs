//! Error messages that name the place: file:line:col, the equation, the line and a caret.

use crate::SourceFile;
use std::fmt;

/// A position in a source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Span {
    /// Index of the file in the list given to [`crate::load_sources`].
    pub file: usize,
    /// Byte offset of the first character.
    pub start: usize,
    /// Byte offset one past the last character.
    pub end: usize,
}

/// One problem found in the spec.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// Where the problem is; `None` for problems of the spec as a whole.
    pub span: Option<Span>,
    /// The equation the problem is in, as `name (label)`, when known.
    pub context: Option<String>,
    /// What is wrong, as one sentence.
    pub message: String,
}

impl Diagnostic {
    pub(crate) fn at(span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            span: Some(span),
            context: None,
            message: message.into(),
        }
    }
    pub(crate) fn global(message: impl Into<String>) -> Self {
        Diagnostic {
            span: None,
            context: None,
            message: message.into(),
        }
    }
    pub(crate) fn in_context(mut self, context: &str) -> Self {
        if self.context.is_none() && !context.is_empty() {
            self.context = Some(context.to_string());
        }
        self
    }
}

/// All problems found, rendered against their source text.
#[derive(Clone, Debug)]
pub struct Diagnostics {
    /// The problems, in the order of the files and positions they were found at.
    pub items: Vec<Diagnostic>,
    rendered: String,
}

impl Diagnostics {
    pub(crate) fn new(mut items: Vec<Diagnostic>, files: &[SourceFile]) -> Self {
        items.sort_by_key(|d| d.span.map(|s| (0, s.file, s.start)).unwrap_or((1, 0, 0)));
        let rendered = items
            .iter()
            .map(|d| render(d, files))
            .collect::<Vec<_>>()
            .join("\n");
        Diagnostics { items, rendered }
    }
    pub(crate) fn io(message: String) -> Self {
        Diagnostics {
            items: vec![Diagnostic::global(message.clone())],
            rendered: format!("error: {message}\n"),
        }
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.rendered)?;
        write!(
            f,
            "{} error{} in the spec",
            self.items.len(),
            if self.items.len() == 1 { "" } else { "s" }
        )
    }
}

impl std::error::Error for Diagnostics {}

/// Line (1-based), column (1-based, in characters) and the text of the line at `offset`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize, &str) {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[..line_start].matches('\n').count() + 1;
    let col = text[line_start..offset].chars().count() + 1;
    (line, col, &text[line_start..line_end])
}

fn render(d: &Diagnostic, files: &[SourceFile]) -> String {
    let mut out = format!("error: {}\n", d.message);
    let Some(span) = d.span else {
        return out;
    };
    let Some(file) = files.get(span.file) else {
        return out;
    };
    let (line, col, text) = line_col(&file.text, span.start);
    let context = d
        .context
        .as_deref()
        .map(|c| format!(" in {c}"))
        .unwrap_or_default();
    out.push_str(&format!("  --> {}:{line}:{col}{context}\n", file.name));
    let gutter = line.to_string().len();
    let width = file.text[span.start..span.end.max(span.start).min(file.text.len())]
        .chars()
        .take_while(|&c| c != '\n')
        .count()
        .max(1);
    out.push_str(&format!("{:gutter$} |\n", ""));
    out.push_str(&format!("{line} | {text}\n"));
    out.push_str(&format!(
        "{:gutter$} | {}{}\n",
        "",
        " ".repeat(col - 1),
        "^".repeat(width)
    ));
    out
}
