//! The appendix's equations as data: a small text language, its checker and an f64
//! interpreter that serves as the oracle for the generated code.
//!
//! The pipeline of this crate is `source text → tokens → syntax tree → checked Spec`;
//! every stage reports all problems it finds, each with file:line:col, the equation's name
//! and printed label, the offending source line and a caret (see [`Diagnostic`]).

mod check;
mod diagnostic;
mod eval;
mod inputs;
mod key;
mod lexer;
mod limits;
mod model;
mod parser;
pub mod physical;
pub mod suggest;
mod syntax;

pub use check::{
    Annotated, Definition, Erratum, Expr, Group, Local, MatrixDecl, OcrNote, Output, Spec,
};
pub use diagnostic::{Diagnostic, Diagnostics};
pub use eval::{Evaluator, Number, Printed};
pub use inputs::{
    GEOMETRY, INPUTS, InputDef, InputId, InputKind, MAX_DECLARED, MAX_GRAVITY_PARAMS, MAX_HOISTED,
    MAX_LANE_CONSTANTS, TENSOR_ENTRIES, input_by_name,
};
pub use key::Key;
pub use model::{Axis, Body, Inertia, Joint, JointAngle, Model, Rotation};

use std::path::Path;

/// One source file of the spec, held in memory.
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The name shown in diagnostics (a path relative to the workspace, or a test name).
    pub name: String,
    /// The whole text of the file.
    pub text: String,
}

/// Parses and checks a set of source files into a [`Spec`].
///
/// All problems of all files are reported together.
pub fn load_sources(files: &[SourceFile]) -> Result<Spec, Diagnostics> {
    let mut diags = Vec::new();
    let mut parsed = Vec::new();
    let mut notes = Vec::new();
    for (file_idx, file) in files.iter().enumerate() {
        let (tokens, lex_errors, file_notes) = lexer::lex(file_idx, &file.text);
        diags.extend(lex_errors);
        notes.push(file_notes);
        if let Some(too_big) = limits::check(&tokens) {
            // Parsing it could overflow the stack: report it and read nothing of the file.
            diags.push(too_big);
            parsed.push(Vec::new());
            continue;
        }
        let (items, parse_errors) = parser::parse(&tokens);
        diags.extend(parse_errors);
        parsed.push(items);
    }
    let names: Vec<String> = files.iter().map(|f| f.name.clone()).collect();
    let texts: Vec<String> = files.iter().map(|f| f.text.clone()).collect();
    let spec = check::check_items(&parsed, &notes, &names, &texts, &mut diags);
    if diags.is_empty() {
        Ok(spec)
    } else {
        Err(Diagnostics::new(diags, files))
    }
}

/// Reads every `*.eqs` file of a folder, in file-name order, and checks them together.
///
/// `display_prefix` is put before each file name in diagnostics (for example
/// `dynamics-spec/spec/`), so that messages name a path the user can open.
pub fn load_dir(dir: &Path, display_prefix: &str) -> Result<Spec, Diagnostics> {
    let mut names = Vec::new();
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Diagnostics::io(format!("cannot read spec folder {}: {e}", dir.display())))?;
    for entry in entries {
        let entry = entry.map_err(|e| Diagnostics::io(format!("{}: {e}", dir.display())))?;
        let path = entry.path();
        if path.extension().is_some_and(|ext| ext == "eqs") {
            names.push(path);
        }
    }
    names.sort();
    let mut files = Vec::new();
    for path in names {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Diagnostics::io(format!("cannot read {}: {e}", path.display())))?;
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        files.push(SourceFile {
            name: format!("{display_prefix}{file_name}"),
            text: text.replace("\r\n", "\n"),
        });
    }
    if files.is_empty() {
        return Err(Diagnostics::io(format!(
            "no .eqs files in {}",
            dir.display()
        )));
    }
    let spec = load_sources(&files)?;
    let missing = spec.completeness();
    if missing.is_empty() {
        Ok(spec)
    } else {
        Err(Diagnostics::new(missing, &files))
    }
}

/// The folder of the appendix's transcription inside this crate.
pub fn spec_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("spec")
}

/// Loads the checked-in transcription of the appendix.
pub fn load_appendix() -> Result<Spec, Diagnostics> {
    load_dir(&spec_dir(), "dynamics-spec/spec/")
}

/// Loads the model file of another robot, `robots/<name>.eqs` of this crate: a spec of
/// `body` items alone (no equation), shown in diagnostics as `dynamics-spec/robots/…`.
pub fn load_robot(name: &str) -> Result<Spec, Diagnostics> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(format!("{name}.eqs"));
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Diagnostics::io(format!("cannot read {}: {e}", path.display())))?;
    load_sources(&[SourceFile {
        name: format!("dynamics-spec/robots/{name}.eqs"),
        text: text.replace("\r\n", "\n"),
    }])
}
