//! Limits on the size of one expression, checked on the tokens before parsing.
//!
//! The parser, the checker and the interpreter recurse over expressions, so an expression
//! nested thousands of brackets deep (or thousands of operators long) would overflow the
//! stack and abort the process, which no error message can follow. The fuzzer of
//! `cargo xtask fuzz` found it with 1,000 nested brackets. The limits are far above what
//! the appendix needs (its deepest nesting is 4, its longest expression has 1,515
//! operators) and low enough for a 2 MiB thread stack, the smallest a test thread has.

use crate::diagnostic::{Diagnostic, Span};
use crate::lexer::{Tok, Token};

/// The deepest nesting of `(` allowed (a function call's bracket counts).
pub(crate) const MAX_NESTING: usize = 64;
/// The most operators (`+ - * / ^`) allowed in one expression.
pub(crate) const MAX_OPERATORS: usize = 4096;

/// The first place in a file's tokens where an expression exceeds a limit, as an error.
/// An expression runs between the separators `=`, `;`, `{`, `}` and `,`.
pub(crate) fn check(tokens: &[Token]) -> Option<Diagnostic> {
    let mut depth = 0usize;
    let mut operators = 0usize;
    for t in tokens {
        match t.tok {
            Tok::LParen => depth += 1,
            Tok::RParen => depth = depth.saturating_sub(1),
            Tok::Plus | Tok::Minus | Tok::Star | Tok::Slash | Tok::Caret => operators += 1,
            Tok::Eq | Tok::Semi | Tok::LBrace | Tok::RBrace | Tok::Comma => {
                depth = 0;
                operators = 0;
            }
            _ => {}
        }
        if depth > MAX_NESTING {
            return Some(too_big(
                t.span,
                format!("brackets nested more than {MAX_NESTING} deep"),
            ));
        }
        if operators > MAX_OPERATORS {
            return Some(too_big(
                t.span,
                format!("more than {MAX_OPERATORS} operators in one expression"),
            ));
        }
    }
    None
}

fn too_big(span: Span, what: String) -> Diagnostic {
    Diagnostic::at(
        span,
        format!("{what}: split it into locals (`where`); the rest of this file is not read"),
    )
}
